"""Figures of a Monte Carlo study (matplotlib; return Figure objects, saving is the caller's).

Labels and units come from :mod:`auvcli.report.names`; figures are bound to an Agg canvas
(no pyplot state).
"""

from __future__ import annotations

import numpy as np
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure
from matplotlib.patches import Patch
from matplotlib.ticker import MaxNLocator, NullFormatter

from auvcli.report.names import LEGEND_FONTSIZE as LFS
from auvcli.report.names import label

COLORS = {"sign": "#c0392b", "tanh": "#2471a3", "linear": "#7d8c2e"}
LABELS = {"sign": "SMC sign", "tanh": "SMC tanh", "linear": "linear -Kx + integrator"}
#: (metric key, quantity of :mod:`auvcli.report.names`, words after it, log-scale x, floor where 0 is shown)
HISTOGRAMS = (
    ("settling_time_s", "settling_time", " after the last course change, settled runs only", False, None),
    ("overshoot_deg", "overshoot", ", 0 shown at $10^{-3}$", True, 1e-3),
    ("rudder_total_variation_rad", "rudder_tv", "", True, 1e-6),
    ("control_energy", "control_energy", "", True, 1e-6),
)


def _subplots(nrows: int, ncols: int, size: tuple[float, float], **kw):
    fig = Figure(figsize=size, layout="constrained")
    FigureCanvasAgg(fig)
    return fig, fig.subplots(nrows, ncols, **kw)


def _bins(values: list[np.ndarray], log: bool, n: int = 40) -> np.ndarray:
    v = np.concatenate([x[np.isfinite(x)] for x in values]) if values else np.array([])
    if log:
        v = v[v > 0]
    if v.size == 0:
        return np.linspace(0.0, 1.0, n + 1)
    lo, hi = float(v.min()), float(v.max())
    if log:
        # at least one decade around the data (a narrow or one-valued set would get log ticks
        # like 1.002e-3, 1.004e-3 ... written over each other)
        mid = float(np.sqrt(lo * hi))
        lo, hi = min(lo, mid / np.sqrt(10.0)), max(hi, mid * np.sqrt(10.0))
        return np.geomspace(lo, hi, n + 1)
    if hi - lo < 1e-9 * max(1.0, abs(lo)):
        pad = max(0.5, 0.05 * abs(lo))  # one value: a readable span around it
        lo, hi = lo - pad, hi + pad
    return np.linspace(lo, hi, n + 1)


def histograms(metrics: dict, success: dict, laws: tuple[str, ...], title: str) -> Figure:
    """2 x 2 histograms of settling time, overshoot, rudder total variation and control energy.

    Parameters
    ----------
    metrics : dict
        ``metrics[law][key]`` -> (n,) arrays.
    success : dict
        ``success[law]`` -> bool (n,) (its rate goes into the legend).
    laws : tuple of str
    title : str
    """
    fig, axes = _subplots(2, 2, (12, 8.6))
    for ax, (key, quantity, suffix, log, floor) in zip(axes.ravel(), HISTOGRAMS, strict=True):
        vals = [np.asarray(metrics[law][key], float) for law in laws]
        if log and floor is not None:
            if key != "overshoot_deg" and any(np.any(v < floor) for v in vals):  # say where a 0 is drawn
                suffix = rf", values below $10^{{{np.log10(floor):.0f}}}$ (e.g. 0) shown there"
            vals = [np.maximum(v, floor) for v in vals]
        bins = _bins(vals, log)
        for law, v in zip(laws, vals, strict=True):
            fin = v[np.isfinite(v)]
            if fin.size:  # an empty set is not drawn (a step histogram of nothing is a flat line at 0)
                ax.hist(fin, bins=bins, histtype="step", lw=1.8, color=COLORS.get(law))
        _not_shown(ax, laws, vals)
        if log:
            ax.set_xscale("log")
            ax.xaxis.set_minor_formatter(NullFormatter())  # decades only: minor labels collide
        else:
            ax.xaxis.set_major_locator(MaxNLocator(nbins=8))
        ax.yaxis.set_major_locator(MaxNLocator(integer=True))  # counts
        ax.set_xlabel(label(quantity, suffix=suffix))
        ax.set_ylabel(label("samples", symbol=False, suffix=" per bin"))
        ax.grid(alpha=0.3)
    # one legend for the four panels, below them (never over a bar); each panel says what it leaves out
    h = [Patch(fill=False, edgecolor=COLORS.get(law), lw=1.8) for law in laws]
    lab = [f"{LABELS.get(law, law)} ({100 * np.mean(success[law]):.0f} % success)" for law in laws]
    fig.legend(h, lab, loc="outside lower center", ncols=len(laws), fontsize=LFS, frameon=False)
    fig.suptitle(title, fontsize=11)
    return fig


def _not_shown(ax, laws: tuple[str, ...], vals: list[np.ndarray]) -> None:
    """Above the panel, per law, the runs without a finite value (not in the histogram); over an empty panel,
    that it has nothing to show."""
    missing = [(law, int(np.sum(~np.isfinite(v))), v.size) for law, v in zip(laws, vals, strict=True)]
    if not any(m for _, m, _ in missing):
        return
    if all(m == n for _, m, n in missing):
        ax.text(0.5, 0.5, "no run has a finite value: nothing to show", transform=ax.transAxes, ha="center",
                va="center", fontsize=LFS, color="0.35")
    lines = ", ".join(f"{law} {m} of {n}" for law, m, n in missing if m)
    ax.set_title(f"not shown (no finite value): {lines}", loc="left", fontsize=LFS, color="0.35")


def failure_map(factors, metrics: dict, success: dict, laws: tuple[str, ...], tolerance_deg: float) -> Figure:
    """|final heading error| against the current's speed, per law (failures above the tolerance line)."""
    fig, axes = _subplots(1, len(laws), (4.2 * len(laws), 4.0), sharey=True)
    cs = np.asarray(factors["current_speed_mps"], float)
    for ax, law in zip(np.atleast_1d(axes), laws, strict=True):
        e = np.maximum(np.abs(np.asarray(metrics[law]["heading_error_final_deg"], float)), 1e-4)
        ok = np.asarray(success[law], bool)
        ax.scatter(cs[ok], e[ok], s=8, color=COLORS.get(law), label="success")
        ax.scatter(cs[~ok], e[~ok], s=10, marker="x", color="k", label="failure")
        ax.axhline(tolerance_deg, color="grey", ls="--", lw=1, label=f"tolerance {tolerance_deg:g} deg")
        ax.set_yscale("log")
        ax.yaxis.set_minor_formatter(NullFormatter())
        ax.set_xlabel(label("current_speed"))
        ax.xaxis.set_major_locator(MaxNLocator(nbins=5))
        ax.set_ylabel(label("abs_heading_error_final"))
        ax.set_title(LABELS.get(law, law), fontsize=10)
        ax.grid(alpha=0.3)
    ax0 = np.atleast_1d(axes)[0]
    lo, hi = ax0.get_ylim()
    lo, hi = min(lo, tolerance_deg / 10.0), max(hi, tolerance_deg * 10.0)  # >= 2 decades around the tolerance
    ax0.set_ylim(lo, hi)  # shared by the panels
    h, lab = ax0.get_legend_handles_labels()
    fig.legend(h, lab, loc="outside lower center", ncols=3, fontsize=LFS, frameon=False)
    return fig
