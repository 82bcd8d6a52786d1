"""Matplotlib figures of the paper report (Agg canvas, no pyplot global state).

- :func:`fig3_switching_functions` — the paper's Fig. 3: tanh(sigma/phi), phi in {0.1, 0.5, 1}, and sign;
- :func:`course_figure` — Figs. 4 and 5: course angle and rudder at one speed, sign and tanh overlaid,
  with the commanded course and a zoom of the rudder in the sliding phase;
- :func:`chattering_figure` — sign vs tanh: rudder total variation and control energy at both speeds.

Each function returns a :class:`matplotlib.figure.Figure` bound to an Agg canvas; save it
with :meth:`auvcli.output.OutputDir.save_figure`. Plotting only: the numbers come from the
simulation result and the chattering table.
"""

from __future__ import annotations

import math

import numpy as np
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure
from matplotlib.ticker import NullLocator

#: Resolution of the saved PNGs.
DPI = 110
#: Colours: sign, tanh, command.
C_SIGN, C_TANH, C_CMD = "#d62728", "#1f77b4", "#222222"
#: Phi values of the paper's Fig. 3.
FIG3_PHI = (0.1, 0.5, 1.0)


def _figure(w: float, h: float) -> Figure:
    fig = Figure(figsize=(w, h), layout="constrained")
    FigureCanvasAgg(fig)
    return fig


def close(fig: Figure) -> None:
    """Release a figure's memory (no pyplot registry is involved)."""
    fig.clear()


def fig3_switching_functions(phis=FIG3_PHI, sigma_max: float = 3.0) -> Figure:
    """Fig. 3: tanh(sigma/phi) for the paper's phi values, with sign(sigma)."""
    fig = _figure(6.4, 3.8)
    ax = fig.add_subplot()
    s = np.linspace(-sigma_max, sigma_max, 1201)
    ax.plot(s, np.sign(s), color=C_SIGN, lw=2.0, label="sign(σ)", drawstyle="steps-mid")
    styles = ("-", "--", ":")
    for phi, ls in zip(phis, styles, strict=False):
        ax.plot(s, np.tanh(s / phi), color=C_TANH, ls=ls, lw=1.6, label=f"tanh(σ/φ), φ = {phi:g}")
    ax.axhline(0, color="0.7", lw=0.6)
    ax.axvline(0, color="0.7", lw=0.6)
    ax.set_xlabel("σ")
    ax.set_ylabel("switching function")
    ax.set_title("Fig. 3: tanh(σ/φ) for φ ∈ {0.1, 0.5, 1}, and sign(σ)")
    ax.set_ylim(-1.2, 1.2)
    ax.grid(alpha=0.3)
    ax.legend(loc="lower right", fontsize=8.5)
    return fig


def _sliding_window(t: np.ndarray, reach: float, span: float = 10.0) -> tuple[float, float]:
    """A window of ``span`` s well inside the sliding phase (after ``reach``; else the middle of the run)."""
    if not math.isfinite(reach):
        reach = 0.5 * t[-1]
    t0 = min(reach + 20.0, t[-1] - span)
    return max(t0, t[0]), max(t0, t[0]) + span


def course_figure(sim, runs: dict[str, int], speed: float, number: int, reaching: dict[str, float]) -> Figure:
    """Figs. 4/5: course angle and rudder at ``speed`` for the sign and tanh laws.

    Parameters
    ----------
    sim : SimResult
        With a trace.
    runs : dict
        ``{"sign": i, "tanh": j}`` run indices.
    speed : float
        Operating speed, m/s (title).
    number : int
        Figure number (4 or 5).
    reaching : dict
        Reaching time per switching function, s (placing the zoom window).
    """
    tr = sim.trace
    t = tr.t
    ipsi = tr.state_names.index("psi")
    fig = _figure(7.6, 7.4)
    gs = fig.add_gridspec(3, 1, height_ratios=(1.15, 1.0, 0.85))
    ax1, ax2, ax3 = fig.add_subplot(gs[0]), fig.add_subplot(gs[1]), fig.add_subplot(gs[2])
    i0 = next(iter(runs.values()))
    ax1.plot(t, np.degrees(tr.heading_command[:, i0]), color=C_CMD, ls="--", lw=1.2, label="commanded course")
    for sw, col in (("sign", C_SIGN), ("tanh", C_TANH)):
        i = runs[sw]
        ax1.plot(t, np.degrees(tr.state[:, i, ipsi]), color=col, lw=1.3, label=f"heading ψ, {sw}")
        ax2.plot(t, np.degrees(tr.rudder_actual[:, i]), color=col, lw=0.7 if sw == "sign" else 1.4,
                 alpha=0.75 if sw == "sign" else 1.0, label=f"rudder, {sw}")
    # the controlled angle is the heading psi (the paper's "course angle"; equal without a current)
    ax1.set_ylabel("heading ψ (deg)")
    ax1.set_title(f"Fig. {number}: course angle and control input, u0 = {speed:g} m/s (6-DOF model)")
    ax1.legend(loc="lower right", fontsize=8)
    ax2.set_ylabel("rudder δr (deg)")
    ax2.legend(loc="lower right", bbox_to_anchor=(1.0, 1.0), ncols=2, fontsize=8, frameon=False, borderaxespad=0.2)
    reach = [v for v in reaching.values() if math.isfinite(v)]
    a, b = _sliding_window(t, max(reach) if reach else float("nan"))
    m = (t >= a) & (t <= b)
    for sw, col in (("sign", C_SIGN), ("tanh", C_TANH)):
        i = runs[sw]
        ax3.plot(t[m], np.degrees(tr.rudder_actual[m, i]), color=col, lw=0.9, label=f"rudder, {sw}",
                 drawstyle="steps-post")
    ax3.set_ylabel("rudder (deg)")
    ax3.set_xlabel("time t (s)")
    ax3.set_title(f"zoom on the sliding phase, t = {a:.0f}-{b:.0f} s (sign chatters, tanh does not)", fontsize=9,
                  loc="left")
    # legend above the axes (beside the title), so it never covers the chattering trace
    ax3.legend(loc="lower right", bbox_to_anchor=(1.0, 1.0), ncols=2, fontsize=8, frameon=False,
               borderaxespad=0.2)
    ax2.axvspan(a, b, color="0.85", zorder=0)
    for ax in (ax1, ax2, ax3):
        ax.grid(alpha=0.3)
    ax2.set_xlim(ax1.get_xlim())
    return fig


def chattering_figure(ch) -> Figure:
    """Sign vs tanh at both speeds: rudder total variation and control energy (log scale)."""
    fig = _figure(7.6, 3.6)
    axes = fig.subplots(1, 3)
    speeds = [f"{s:g} m/s" for s in ch.speed_mps]
    x = np.arange(len(speeds))
    w = 0.38
    panels = (("tv_{}_rad", "rudder total variation (rad)"), ("reversals_{}", "rudder-rate reversals"),
              ("energy_{}_rad2s", "control energy ∫δr² dt (rad² s)"))
    for ax, (key, label) in zip(axes, panels, strict=True):
        vs, vt = ch[key.format("sign")].to_numpy(float), ch[key.format("tanh")].to_numpy(float)
        ax.bar(x - w / 2, vs, w, color=C_SIGN, label="sign")
        ax.bar(x + w / 2, vt, w, color=C_TANH, label="tanh")
        ax.set_yscale("log")
        ax.yaxis.set_minor_locator(NullLocator())  # minor log ticks add nothing to a bar chart (and cost ~0.15 s)
        lo, hi = min(vs.min(), vt.min()), max(vs.max(), vt.max())
        if lo > 0:
            ax.set_ylim(lo / 2.0, hi * 4.0)
        ax.set_xticks(x, speeds)
        ax.set_title(label, fontsize=9)
        ax.grid(alpha=0.3, axis="y")
        for xi, a, b in zip(x, vs, vt, strict=True):
            ax.annotate(f"{a / b:.0f}x" if b > 0 else "", (xi, max(a, b)), ha="center", va="bottom", fontsize=8,
                        xytext=(0, 2), textcoords="offset points")
    h, lab = axes[0].get_legend_handles_labels()
    fig.legend(h, lab, loc="outside upper right", ncols=2, fontsize=8.5)
    fig.suptitle("Chattering: sign vs tanh at both speeds (ratio sign/tanh above the bars)", fontsize=10,
                 x=0.01, ha="left")
    return fig


def paper_figures(report, names=None) -> dict[str, Figure]:
    """The figures of a :class:`~auvcli.report.paper_report.PaperReport`, by file stem.

    Parameters
    ----------
    report : PaperReport
    names : iterable of str, optional
        Only these stems (of ``fig3``, ``fig4``, ``fig5``, ``chattering``); default all that
        the report has data for.
    """
    from auvcli.report.paper_report import PAPER_RUNS

    want = None if names is None else set(names)

    def wanted(n: str) -> bool:
        return want is None or n in want

    figs = {"fig3": fig3_switching_functions()} if wanted("fig3") else {}
    sim = report.sim
    if sim is None:
        return figs
    reach = sim.metrics["reaching_time_s"]
    for name, number in (("fig4", 4), ("fig5", 5)):
        if not wanted(name):
            continue
        runs = {sw: i for i, (f, _, sw) in enumerate(PAPER_RUNS) if f == name}
        speed = next(s for f, s, _ in PAPER_RUNS if f == name)
        figs[name] = course_figure(sim, runs, speed, number, {sw: float(reach[i]) for sw, i in runs.items()})
    if len(report.chattering) and wanted("chattering"):
        figs["chattering"] = chattering_figure(report.chattering)
    return figs
