"""Figures of a speed sweep (matplotlib; return Figure objects, saving is the caller's).

Every plot is against the sweep speed; infeasible speeds are shaded, with the reason in the
legend (propeller limit, saturation, course not reached). Axis labels and units come from
:mod:`auvcli.report.names`; the figures are bound to an Agg canvas (no pyplot state).
"""

from __future__ import annotations

import dataclasses
import math
from typing import Any

import numpy as np
import pandas as pd
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure
from matplotlib.ticker import MaxNLocator

from auvcli.report.figures import figure_legend, limit_lines
from auvcli.report.names import LEGEND_FONTSIZE as LFS
from auvcli.report.names import label
from auvcli.simulate.metrics import bound_applies

SHADE = "#f4c7c3"
#: Units of the entries of K, S, A / u0 and b / u0^2 (legend entries carry them).
ENTRY_UNITS = {"K_v": "rad s/m", "K_r": "s", "K_psi": "rad/rad",
               "A_vv": "1/m", "A_vr": "1/rad", "A_rv": "rad/m²", "A_rr": "1/m",
               "b_v": "1/(m rad)", "b_r": "1/m²"}


def _subplots(nrows: int, ncols: int, size: tuple[float, float]):
    fig = Figure(figsize=size, layout="constrained")
    FigureCanvasAgg(fig)
    return fig, fig.subplots(nrows, ncols)


def _shade(ax, df: pd.DataFrame, label: bool) -> None:
    """Shade each infeasible speed over half the grid spacing on either side."""
    u = df.speed_mps.to_numpy()
    order = np.argsort(u)
    u = u[order]
    bad = ~df.feasible.to_numpy()[order]
    if not bad.any():
        return
    gaps = np.diff(u) if len(u) > 1 else np.array([0.1])
    half_lo = np.concatenate([[gaps[0]], gaps]) / 2
    half_hi = np.concatenate([gaps, [gaps[-1]]]) / 2
    first = True
    for i in np.flatnonzero(bad):
        ax.axvspan(u[i] - half_lo[i], u[i] + half_hi[i], color=SHADE, alpha=0.8, lw=0,
                   label="infeasible speed" if (label and first) else None, zorder=0)
        first = False


def _finish(fig: Figure, axes, df: pd.DataFrame, title: str) -> Figure:
    for k, ax in enumerate(np.ravel(axes)):
        _shade(ax, df, label=(k == 0))
        ax.grid(True, alpha=0.3)
        ax.set_xlabel(label("speed"))
        ax.xaxis.set_major_locator(MaxNLocator(nbins=7))
    fig.suptitle(title)
    return fig


def _plot(ax, df: pd.DataFrame, col: str, label: str | None = None, **kw) -> None:
    d = df.sort_values("speed_mps")
    ax.plot(d.speed_mps, d[col], marker="o", ms=3, label=label or col, **kw)


def _has(df: pd.DataFrame, col: str) -> bool:
    """Whether the column has a value (a vehicle without a closed-form model leaves the analytic ones empty)."""
    return col in df and bool(df[col].notna().any())


def _entry(c: str) -> str:
    return f"{c} ({ENTRY_UNITS[c]})" if c in ENTRY_UNITS else c


def gains_figure(df: pd.DataFrame) -> Figure:
    """K, S, the switching gain and the reaching rate eta against speed.

    Parameters
    ----------
    df : DataFrame
        ``sweep.csv`` contents.
    """
    fig, ax = _subplots(1, 3, (13, 4.2))
    for c in ("K_v", "K_r", "K_psi"):
        _plot(ax[0], df, c, _entry(c))
    ax[0].set_title("state feedback K")
    ax[0].set_ylabel(label("K"))
    for c in ("S_v", "S_r", "S_psi"):
        _plot(ax[1], df, c)
    ax[1].set_title("sliding-surface vector S")
    ax[1].set_ylabel(label("S"))
    _plot(ax[2], df, "switching_gain", label("switching_gain"))
    ax2 = ax[2].twinx()
    d = df.sort_values("speed_mps")
    ax2.plot(d.speed_mps, d.eta, "--", color="tab:gray", label=label("eta") + ", right axis")
    ax2.set_ylabel(label("eta"))
    if (d.switching_gain.dropna() > 0).all():  # a vehicle whose rudder turns the other way has g < 0: linear axis
        ax[2].set_yscale("log")
    ax[2].set_ylabel(label("switching_gain", symbol=False))
    ax[2].set_title("switching gain g and reaching rate η")
    h1, l1 = ax[2].get_legend_handles_labels()
    h2, l2 = ax2.get_legend_handles_labels()
    ax[2].legend(h1 + h2, l1 + l2, fontsize=LFS, loc="upper center")
    _finish(fig, ax, df, "Sliding-mode design across speed")
    ax[0].legend(fontsize=LFS)
    ax[1].legend(fontsize=LFS)
    return fig


def poles_figure(df: pd.DataFrame) -> Figure:
    """Open-loop yaw-plane poles (numeric and analytic models) against speed.

    Parameters
    ----------
    df : DataFrame
        ``sweep.csv`` contents.
    """
    fig, ax = _subplots(1, 2, (12, 4.2))
    analytic = _has(df, "ol_pole2_re_analytic")
    for c, m in (("tab:blue", "numeric"), ("tab:orange", "analytic"))[:2 if analytic else 1]:
        for p in (2, 3):
            _plot(ax[0], df, f"ol_pole{p}_re_{m}", f"pole {p} ({m})", color=c,
                  ls="-" if p == 2 else ":")
    ax[0].set_ylabel(label("pole_re"))
    ax[0].set_title("open-loop yaw poles (pole 1, the heading integrator, is at 0)")
    ax[0].legend(fontsize=LFS)
    d = df.sort_values("speed_mps")
    for p in (2, 3) if analytic else ():
        r = d[f"ol_pole{p}_re_numeric"] / d[f"ol_pole{p}_re_analytic"] - 1
        ax[1].plot(d.speed_mps, 100 * r, marker="o", ms=3, label=f"pole {p}: numeric / analytic − 1")
    ax[1].set_ylabel(label("pole_mismatch"))
    ax[1].set_title("numeric (full 6-DOF) vs analytic (eq. 9) poles")
    if analytic:
        ax[1].legend(fontsize=LFS)
    else:
        ax[1].text(0.5, 0.5, "this vehicle has no analytic (eq. 9) model", transform=ax[1].transAxes,
                   ha="center", va="center")
        ax[1].set_xticks([])
        ax[1].set_yticks([])
    return _finish(fig, ax, df, "Open-loop yaw dynamics across speed")


def model_figure(df: pd.DataFrame) -> Figure:
    """Yaw-plane A and b entries, numeric and analytic, scaled by u0 and u0^2.

    Parameters
    ----------
    df : DataFrame
        ``sweep.csv`` contents.
    """
    fig, ax = _subplots(1, 2, (12, 4.6))
    d = df.sort_values("speed_mps")
    u = d.speed_mps
    for c in ("A_vv", "A_vr", "A_rv", "A_rr"):
        line, = ax[0].plot(u, d[f"{c}_numeric"] / u, marker="o", ms=3, label=f"{_entry(c)} numeric")
        if _has(d, f"{c}_analytic"):
            ax[0].plot(u, d[f"{c}_analytic"] / u, ls="--", color=line.get_color(), label=f"{c} analytic")
    ax[0].set_title("A / u0 (constant if A scales with u0)")
    ax[0].set_ylabel("A entry / u0 (unit per entry, see legend)")
    ax[0].legend(fontsize=LFS, ncols=2, loc="center left")
    for c in ("b_v", "b_r"):
        line, = ax[1].plot(u, d[f"{c}_numeric"] / u**2, marker="o", ms=3, label=f"{_entry(c)} numeric")
        if _has(d, f"{c}_analytic"):
            ax[1].plot(u, d[f"{c}_analytic"] / u**2, ls="--", color=line.get_color(), label=f"{c} analytic")
    ax[1].set_title("b / u0² (constant if b scales with u0²)")
    ax[1].set_ylabel("b entry / u0² (unit per entry, see legend)")
    ax[1].legend(fontsize=LFS, loc="center left")
    return _finish(fig, ax, df, "Yaw-plane model entries across speed")


#: Panels of :func:`metrics_figure`: (sweep.csv column, quantity key of :mod:`auvcli.report.names`).
METRIC_PANELS = (("settling_time_s", "settling_time"), ("overshoot_deg", "overshoot"),
                 ("saturation_fraction", "saturation_fraction"), ("rudder_total_variation_rad", "rudder_tv"),
                 ("control_energy", "control_energy"), ("heading_error_final_deg", "heading_error_final"))


def metrics_figure(df: pd.DataFrame) -> Figure:
    """Closed-loop metrics of the manoeuvre against speed.

    Parameters
    ----------
    df : DataFrame
        ``sweep.csv`` contents.
    """
    fig, ax = _subplots(2, 3, (13, 7.4))
    for a, (c, q) in zip(np.ravel(ax), METRIC_PANELS, strict=True):
        _plot(a, df, c, label(q, with_unit=False))
        a.set_title(label(q, with_unit=False))
        a.set_ylabel(label(q))
    _plot(ax[0, 0], df, "reaching_time_s", label("reaching_time", with_unit=False))
    # the bound assumes the unsaturated control: drawn only at speeds whose rudder did not saturate
    ok = bound_applies(df["saturation_fraction"])
    _plot(ax[0, 0], df.assign(reaching_time_bound_s=df["reaching_time_bound_s"].where(ok)), "reaching_time_bound_s",
          label("reaching_bound", with_unit=False) + ("" if ok.all() else " (where the rudder did not saturate)"),
          ls="--")
    ax[0, 0].set_title("settling and reaching time")
    ax[0, 0].set_ylabel(label("t", symbol=False))
    fig = _finish(fig, ax, df, "Closed-loop nonlinear simulation across speed")
    figure_legend(fig, [ax[0, 0]], ncols=3, where="lower")  # below the panels: the curves fill the first one
    return fig


def schedule_figure(t: np.ndarray, course_deg: np.ndarray, runs: dict[str, dict[str, np.ndarray]],
                    fin_limit: float) -> Figure:
    """Heading, rudder, surge speed and switching gain of the scheduled and fixed runs.

    Parameters
    ----------
    t : ndarray (n,)
        Time, s.
    course_deg : ndarray (n,)
        Commanded course, deg.
    runs : dict
        label -> {"psi_deg", "rudder_deg", "u_mps", "gain"} arrays of length n.
    fin_limit : float
        Rudder (fin) saturation limit, rad (``VehicleParams.fin_limit``), drawn on the rudder axis.
    """
    fig, ax = _subplots(4, 1, (11, 11.5))
    ax = np.ravel(ax)
    ax[0].plot(t, course_deg, "k--", lw=1, label=label("psi_d", with_unit=False))
    for name, r in runs.items():
        ax[0].plot(t, r["psi_deg"], label=f"{label('psi', with_unit=False)}, {name}")
        ax[1].plot(t, r["rudder_deg"], label=name, lw=0.9)
        ax[2].plot(t, r["u_mps"], label=name)
        ax[3].plot(t, r["gain"], label=name)
    limit_lines(ax[1], math.degrees(float(fin_limit)))
    ax[0].set_ylabel(label("psi"))
    ax[1].set_ylabel(label("rudder"))
    ax[2].set_ylabel(label("surge"))
    ax[3].set_ylabel(label("switching_gain", symbol=False))
    for a in ax:
        a.set_xlabel(label("t"))
        a.set_xlim(t[0], t[-1])
        a.grid(True, alpha=0.3)
        a.xaxis.set_major_locator(MaxNLocator(nbins=10))
        a.legend(fontsize=LFS, loc="upper left", bbox_to_anchor=(1.01, 1.0), frameon=False, borderaxespad=0.0)
    fig.suptitle("Gain-scheduled vs fixed sliding-mode law on a speed change")
    return fig


#: Stems of the figures drawn from the sweep table alone (``<stem>_figure(df)``), in report order.
TABLE_FIGURES: tuple[str, ...] = ("gains", "poles", "model", "metrics")


@dataclasses.dataclass(frozen=True)
class SweepFigureInputs:
    """What the sweep's figures show (all :func:`figure_files` reads; picklable).

    Attributes
    ----------
    df : DataFrame
        ``sweep.csv`` contents (:meth:`auvcli.sweep.run.SweepResult.to_pandas`).
    schedule : tuple or None
        ``(t, course_deg, runs)`` of the gain-scheduling run
        (:meth:`auvcli.sweep.schedule.ScheduleResult.figure_data`); ``None``: no schedule figure.
    fin_limit : float
        Rudder (fin) limit, rad (schedule figure).
    vehicle : str
        The vehicle's title, named in each figure's title.
    """

    df: Any
    schedule: Any = None
    fin_limit: float = 0.0
    vehicle: str = ""


def figure_files(inputs: SweepFigureInputs, names: tuple[str, ...], formats: tuple[str, ...] = ("png",),
                 dpi: float | None = None) -> dict[str, list[tuple[str, bytes]]]:
    """Draw the sweep figures ``names`` and return their files' bytes (nothing written).

    The same bytes as :func:`auvcli.report.save.save_figure` writes.

    Parameters
    ----------
    inputs : SweepFigureInputs
        The data.
    names : tuple of str
        Stems of :data:`TABLE_FIGURES` and ``"schedule"`` (needs ``inputs.schedule``).
    formats : tuple of str
        File formats.
    dpi : float, optional
        Raster resolution (default 100, the sweep's).

    Returns
    -------
    dict
        stem -> [(file name, bytes), ...] in the order of ``formats``.
    """
    from auvcli.report.figures import close
    from auvcli.report.save import figure_bytes, name_vehicle

    out: dict[str, list[tuple[str, bytes]]] = {}
    for name in names:
        if name == "schedule":
            fig = schedule_figure(*inputs.schedule, fin_limit=inputs.fin_limit)
        elif name in TABLE_FIGURES:
            fig = globals()[f"{name}_figure"](inputs.df)
        else:
            raise ValueError(f"unknown sweep figure {name!r}: must be one of {', '.join((*TABLE_FIGURES, 'schedule'))}")
        name_vehicle(fig, inputs.vehicle)
        out[name] = [(f"{name}.{f}", figure_bytes(fig, f, dpi=100 if dpi is None else dpi)) for f in formats]
        close(fig)
    return out
