"""Matplotlib figures of the paper report (Agg canvas, no pyplot global state).

- :func:`fig3_switching_functions` — the paper's Fig. 3: tanh(sigma/phi), phi in {0.1, 0.5, 1}, and sign;
- :func:`course_figure` — Figs. 4 and 5: heading and rudder at one speed, sign and tanh overlaid,
  with the commanded course, the rudder limits and a zoom of the rudder in the sliding phase;
- :func:`chattering_figure` — sign vs tanh: rudder total variation, rate reversals and control
  energy at both speeds (dot plot on log axes, ratio annotated).

Each function returns a :class:`matplotlib.figure.Figure` bound to an Agg canvas; save it
with :func:`auvcli.report.save.save_figure`. Plotting only: the numbers come from the
simulation result and the chattering table. Labels come from :mod:`auvcli.report.names`.
"""

from __future__ import annotations

import math

import numpy as np
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure
from matplotlib.ticker import LogLocator, MaxNLocator, NullLocator

from auvcli.report.names import LEGEND_FONTSIZE as LFS
from auvcli.report.names import label

#: Resolution of the saved PNGs.
DPI = 110
#: Colours: sign, tanh, command, limits.
C_SIGN, C_TANH, C_CMD, C_LIM = "#d62728", "#1f77b4", "#222222", "#7f4f00"
#: Phi values of the paper's Fig. 3.
FIG3_PHI = (0.1, 0.5, 1.0)


def _figure(w: float, h: float) -> Figure:
    """A ``w`` x ``h`` inch figure on an Agg canvas, without a layout engine (its axes are placed by :func:`place`)."""
    fig = Figure(figsize=(w, h))
    FigureCanvasAgg(fig)
    return fig


def place(fig: Figure, *rects: tuple[float, float, float, float]) -> Figure:
    """Put the axes of ``fig``, in order, at fixed rectangles ``(left, bottom, width, height)`` in inches.

    The paper figures have a fixed layout: the rectangles are the constrained layout's for the shipped
    paper config, with room for one more digit in the tick labels. A layout engine measures every
    text of a figure once more before it is drawn (~20 % of drawing the paper's four figures; issue
    26); these figures' texts (labels, titles, legends) do not change with the data but for the tick
    values, so the fixed rectangles fit them (``tests/unit/test_report_figures.py`` checks that no
    text leaves the figure or covers another axes).

    Parameters
    ----------
    fig : Figure
    *rects : 4-tuples of float
        One rectangle per axes of ``fig``, inches from the lower left corner.

    Returns
    -------
    Figure
        ``fig``.
    """
    W, H = fig.get_size_inches()
    for ax, (left, bottom, width, height) in zip(fig.axes, rects, strict=True):
        ax.set_position((left / W, bottom / H, width / W, height / H))
    return fig


def close(fig: Figure) -> None:
    """Release a figure's memory (no pyplot registry is involved): its axes and its Agg canvas (the
    raster buffer of the last draw) are let go, the rest goes with the last reference to ``fig``.

    Not ``fig.clear()``: that clears each axes first (``Axes.clear`` rebuilds its axes, ticks and
    spines, ~2-3 ms per axes: ~0.05 s of a sweep's five figures) only for them to be dropped.
    """
    from matplotlib.backend_bases import FigureCanvasBase

    for ax in list(fig.axes):
        fig.delaxes(ax)
    FigureCanvasBase(fig)  # replaces the Agg canvas and the renderer it holds


def figure_legend(fig: Figure, axes, *, ncols: int = 4, where: str = "upper") -> None:
    """One legend for the whole figure, outside the axes (above them, or below with ``where="lower"``), so it
    never covers data: every labelled artist of ``axes``, each label once, in drawing order.

    Parameters
    ----------
    fig : Figure
        A figure with the constrained layout (it makes room for the legend).
    axes : iterable of Axes
    ncols : int
        Columns of the legend (fewer when there are fewer entries).
    where : str
        ``"upper"`` or ``"lower"`` (a figure with a suptitle: ``"lower"``; above, the legend would cover it).
    """
    handles, labels = [], []
    for ax in np.ravel(axes):
        for h, lab in zip(*ax.get_legend_handles_labels(), strict=True):
            if lab not in labels:
                handles.append(h)
                labels.append(lab)
    if handles:
        fig.legend(handles, labels, loc=f"outside {where} center", ncols=min(ncols, len(handles)), fontsize=LFS)


def legend_outside(ax, **kw) -> None:
    """The axes' legend to the right of it, outside the data area (the constrained layout makes room).

    Parameters
    ----------
    ax : matplotlib.axes.Axes
    **kw
        More :meth:`~matplotlib.axes.Axes.legend` arguments.
    """
    ax.legend(fontsize=kw.pop("fontsize", LFS), loc="upper left", bbox_to_anchor=(1.01, 1.0), borderaxespad=0.0,
              **kw)


def limit_lines(ax, limit_deg: float) -> None:
    """Dashed lines at +-``limit_deg`` on a rudder axis (the fin saturation limit), in the legend.

    Parameters
    ----------
    ax : matplotlib.axes.Axes
        A rudder axis in degrees.
    limit_deg : float
        The fin limit, deg (from the vehicle parameters).
    """
    for sgn in (1.0, -1.0):
        ax.axhline(sgn * limit_deg, color=C_LIM, ls=(0, (5, 3)), lw=0.9, zorder=1.5,
                   label=f"fin limit ±{limit_deg:.3g} deg" if sgn > 0 else None, gid="fin-limit")
    lo, hi = ax.get_ylim()
    pad = 0.12 * limit_deg
    ax.set_ylim(min(lo, -limit_deg - pad), max(hi, limit_deg + pad))


def fig3_switching_functions(phis=FIG3_PHI, sigma_max: float = 3.0) -> Figure:
    """Fig. 3: tanh(sigma/phi) for the paper's phi values, with sign(sigma).

    Parameters
    ----------
    phis : sequence of float
        Boundary-layer widths phi (in the units of sigma).
    sigma_max : float
        Half-width of the sigma axis.
    """
    fig = _figure(6.4, 3.8)
    ax = fig.add_subplot()
    s = np.linspace(-sigma_max, sigma_max, 1201)
    ax.plot(s, np.sign(s), color=C_SIGN, lw=2.0, label="sign(σ)", drawstyle="steps-mid")
    styles = ("-", "--", ":")
    for phi, ls in zip(phis, styles, strict=False):
        ax.plot(s, np.tanh(s / phi), color=C_TANH, ls=ls, lw=1.6, label=f"tanh(σ/φ), φ = {phi:g}")
    ax.axhline(0, color="0.7", lw=0.6)
    ax.axvline(0, color="0.7", lw=0.6)
    ax.set_xlabel(label("sigma"))
    ax.set_ylabel(label("switching_function"))
    ax.set_title("Fig. 3: tanh(σ/φ) for φ ∈ {0.1, 0.5, 1}, and sign(σ)")
    ax.set_ylim(-1.2, 1.2)
    ax.grid(alpha=0.3)
    ax.legend(loc="lower right", fontsize=LFS)
    return place(fig, (0.72, 0.48, 5.64, 3.07))


def _sliding_window(t: np.ndarray, reach: float, span: float = 10.0) -> tuple[float, float]:
    """A window of ``span`` s well inside the sliding phase (after ``reach``; else the middle of the run)."""
    if not math.isfinite(reach):
        reach = 0.5 * t[-1]
    t0 = min(reach + 20.0, t[-1] - span)
    return max(t0, t[0]), max(t0, t[0]) + span


def course_figure(sim, runs: dict[str, int], speed: float, number: int, reaching: dict[str, float],
                  fin_limit: float) -> Figure:
    """Figs. 4/5: heading and rudder at ``speed`` for the sign and tanh laws.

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
    fin_limit : float
        Rudder (fin) saturation limit, rad (``VehicleParams.fin_limit``), drawn as limit lines.
    """
    tr = sim.trace
    t = tr.t
    ipsi = tr.state_names.index("psi")
    lim = math.degrees(float(fin_limit))
    fig = _figure(7.6, 7.8)
    gs = fig.add_gridspec(3, 1, height_ratios=(1.15, 1.0, 0.85))
    ax1, ax2, ax3 = fig.add_subplot(gs[0]), fig.add_subplot(gs[1]), fig.add_subplot(gs[2])
    i0 = next(iter(runs.values()))
    ax1.plot(t, np.degrees(tr.heading_command[:, i0]), color=C_CMD, ls="--", lw=1.2,
             label=label("psi_d", with_unit=False))
    psi_name = label("psi", with_unit=False)
    rud_name = label("rudder", with_unit=False)
    for sw, col in (("sign", C_SIGN), ("tanh", C_TANH)):
        i = runs[sw]
        ax1.plot(t, np.degrees(tr.state[:, i, ipsi]), color=col, lw=1.3, label=f"{psi_name}, {sw}")
        ax2.plot(t, np.degrees(tr.rudder_actual[:, i]), color=col, lw=0.7 if sw == "sign" else 1.4,
                 alpha=0.75 if sw == "sign" else 1.0, label=f"{rud_name}, {sw}")
    # the controlled angle is the heading psi (the paper's "course angle"; equal without a current)
    ax1.set_ylabel(label("psi"))
    ax1.set_xlabel(label("t"))
    ax1.set_title(f"Fig. {number}: heading and rudder, u0 = {speed:g} m/s (6-DOF model)")
    ax1.legend(loc="lower right", fontsize=LFS)
    limit_lines(ax2, lim)
    ax2.set_ylabel(label("rudder"))
    ax2.set_xlabel(label("t"))
    reach = [v for v in reaching.values() if math.isfinite(v)]
    a, b = _sliding_window(t, max(reach) if reach else float("nan"))
    m = (t >= a) & (t <= b)
    for sw, col in (("sign", C_SIGN), ("tanh", C_TANH)):
        i = runs[sw]
        ax3.plot(t[m], np.degrees(tr.rudder_actual[m, i]), color=col, lw=0.9, label=f"{rud_name}, {sw}",
                 drawstyle="steps-post")
    limit_lines(ax3, lim)
    ax3.set_ylabel(label("rudder"))
    ax3.set_xlabel(label("t"))
    ax3.set_title(f"zoom on the sliding phase, t = {a:.0f}–{b:.0f} s (sign chatters, tanh does not)",
                  fontsize=9, loc="left")
    ax2.axvspan(a, b, color="0.85", zorder=0, label="zoom window")
    # legends beside their axes (right), so they never cover a trace nor sit above the axes
    for ax in (ax2, ax3):
        ax.legend(loc="upper left", bbox_to_anchor=(1.01, 1.0), fontsize=LFS, frameon=False, borderaxespad=0.0)
    for ax in (ax1, ax2, ax3):
        ax.grid(alpha=0.3)
        ax.xaxis.set_major_locator(MaxNLocator(nbins=9, steps=[1, 2, 2.5, 5, 10]))
    ax2.set_xlim(ax1.get_xlim())
    # the legends of ax2 and ax3 to their right: 1.77 in for them
    return place(fig, (0.70, 5.30, 5.13, 2.25), (0.70, 2.83, 5.13, 1.955), (0.70, 0.47, 5.13, 1.665))


#: Panels of :func:`chattering_figure`: (column pattern, quantity key of :data:`QUANTITIES`).
CHATTERING_PANELS = (("tv_{}_rad", "rudder_tv"), ("reversals_{}", "rudder_reversals"),
                     ("energy_{}_rad2s", "control_energy"))


def chattering_figure(ch) -> Figure:
    """Sign vs tanh at both speeds: rudder total variation, rate reversals and control energy.

    A dot plot on log axes (position, not bar length, carries the value), sign and tanh joined
    by a line per speed and the ratio sign/tanh written beside it.

    Parameters
    ----------
    ch : DataFrame
        The chattering table (:func:`auvcli.report.paper_report.chattering_table`).
    """
    fig = _figure(8.4, 3.9)
    axes = fig.subplots(1, 3)
    speeds = [f"{s:g} m/s" for s in ch.speed_mps]
    x = np.arange(len(speeds), dtype=float)
    for ax, (key, q) in zip(axes, CHATTERING_PANELS, strict=True):
        vs, vt = ch[key.format("sign")].to_numpy(float), ch[key.format("tanh")].to_numpy(float)
        ax.vlines(x, np.minimum(vs, vt), np.maximum(vs, vt), color="0.6", lw=1.5, zorder=1)
        ax.plot(x, vs, "o", ms=8, color=C_SIGN, label="sign", zorder=3)
        ax.plot(x, vt, "s", ms=7, color=C_TANH, label="tanh", zorder=3)
        ax.set_yscale("log")
        ax.yaxis.set_major_locator(LogLocator(base=10.0, numticks=6))
        ax.yaxis.set_minor_locator(NullLocator())
        pos = np.concatenate([vs[vs > 0], vt[vt > 0]])
        if pos.size:
            ax.set_ylim(pos.min() / 3.0, pos.max() * 3.0)
        ax.set_xticks(x, speeds)
        ax.set_xlim(-0.6, len(x) - 0.4)
        ax.set_xlabel(label("speed", symbol=False))
        ax.set_ylabel(label(q), fontsize=9)
        ax.grid(alpha=0.3, axis="y")
        for xi, a, b in zip(x, vs, vt, strict=True):
            if b > 0 and a > 0:
                ax.annotate(f"{a / b:.0f}×" if a / b >= 10 else f"{a / b:.2g}×", (xi, math.sqrt(a * b)),
                            xytext=(7, 0), textcoords="offset points", ha="left", va="center", fontsize=8.5)
    h, lab = axes[0].get_legend_handles_labels()
    fig.legend(h, lab, loc="outside upper right", ncols=2, fontsize=LFS)
    fig.suptitle("Chattering: sign vs tanh at both speeds (log axes; ratio sign/tanh beside each pair)",
                 fontsize=10, x=0.01, ha="left")
    return place(fig, (0.70, 0.47, 2.06, 3.08), (3.42, 0.47, 2.06, 3.08), (6.28, 0.47, 2.06, 3.08))


def paper_figures(report, names=None) -> dict[str, Figure]:
    """The figures of a :class:`~auvcli.report.paper_report.PaperReport`, by file stem.

    Parameters
    ----------
    report : PaperReport
    names : iterable of str, optional
        Only these stems (of ``fig3``, ``fig4``, ``fig5``, ``chattering``); default all that
        the report has data for.
    """
    return figures_of(report.sim, report.runs, report.chattering, report.reproduction.params.fin_limit, names)


def figures_of(sim, runs, chattering, fin_limit: float, names=None) -> dict[str, Figure]:
    """The report's figures from the data they show (what :func:`paper_figures` reads of a report).

    Parameters
    ----------
    sim : SimResult or None
        The runs of Figs. 4-5, with a trace (``None``: only ``fig3``).
    runs : tuple of (figure, speed, switching)
        The runs of ``sim`` in order.
    chattering : DataFrame
        The chattering table (may be empty: no chattering figure).
    fin_limit : float
        Rudder limit, rad.
    names : iterable of str, optional
        Only these stems; default all that the data allow.
    """
    want = None if names is None else set(names)

    def wanted(n: str) -> bool:
        return want is None or n in want

    figs = {"fig3": fig3_switching_functions()} if wanted("fig3") else {}
    if sim is None:
        return figs
    reach = sim.metrics["reaching_time_s"]
    for name, number in (("fig4", 4), ("fig5", 5)):
        if not wanted(name):
            continue
        rs = {sw: i for i, (f, _, sw) in enumerate(runs) if f == name}
        speed = next(s for f, s, _ in runs if f == name)
        figs[name] = course_figure(sim, rs, speed, number, {sw: float(reach[i]) for sw, i in rs.items()}, fin_limit)
    if chattering is not None and len(chattering) and wanted("chattering"):
        figs["chattering"] = chattering_figure(chattering)
    return figs
