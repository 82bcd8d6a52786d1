"""Figures of a path-following study (matplotlib Figure objects on an Agg canvas; saving is the caller's).

Every figure shows the runs ``runs`` (indices into a :class:`auvcli.mission.result.FollowResult`),
one colour per law and one line style per mission (guidance variant or current seed).
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure

from auvcli.report.figures import figure_legend, limit_lines
from auvcli.report.names import LEGEND_FONTSIZE as LFS
from auvcli.report.names import law_title

COLORS = {"smc": "#2471a3", "pid": "#c0392b"}
LABELS = {"smc": "SMC (yaw + depth sliding mode)", "pid": "PID (heading + pitch, anti-windup)"}
#: Colours and markers of the other laws, in the order flown (distinct from COLORS and from each other).
_OTHER_COLORS = ("#1e8449", "#8e44ad", "#e7298a", "#17a589", "#5d6d7e", "#b7950b")
_MARKERS = ("o", "s", "^", "D", "v", "P", "X", "*")
STYLES = ("-", "--", ":", "-.")
_RPM = 60.0 / (2.0 * np.pi)
#: Most missions of a batch figure with its two panels side by side (two-line labels fit at 8 pt).
_SIDE_BY_SIDE = 16
#: Most mission labels on one batch axis (one-line, upright, 8 pt on the full-width axis: ~0.16 in each).
_MAX_TICK_LABELS = 64


def _fig(nrows: int, ncols: int, size: tuple[float, float], **kw):
    fig = Figure(figsize=size, layout="constrained")
    FigureCanvasAgg(fig)
    return fig, fig.subplots(nrows, ncols, squeeze=False, **kw)


def run_label(result, i: int) -> str:
    """Legend text of run ``i``: law, guidance and current seed.

    Parameters
    ----------
    result : FollowResult
    i : int

    Returns
    -------
    str
    """
    return f"{law_title(result.law[i])} · {mission_label(result, int(result.mission_index[i]))}"


def mission_label(result, m: int, sep: str = ", ") -> str:
    """Text naming mission ``m`` of a batch: its guidance law and (with a random current) the current seed.

    Parameters
    ----------
    result : FollowResult
    m : int
        Index into ``result.missions``.
    sep : str
        Between the guidance and the seed (``"\n"`` for a tick label).

    Returns
    -------
    str
    """
    mi = result.missions[m]
    seed = f"{sep}seed {mi.current.seed}" if mi.current.kind == "gauss-markov" else ""
    return f"{mi.guidance.kind.upper()}{seed}"


def law_color(law: str, laws: Sequence[str]) -> str:
    """Colour of ``law`` among the laws flown: :data:`COLORS` for the known ones, else the next of a palette.

    Parameters
    ----------
    law : str
    laws : sequence of str
        The laws flown (``FollowResult.laws``), in order.

    Returns
    -------
    str
    """
    if law in COLORS:
        return COLORS[law]
    others = [x for x in laws if x not in COLORS]
    return _OTHER_COLORS[others.index(law) % len(_OTHER_COLORS)] if law in others else "k"


def law_marker(law: str, laws: Sequence[str]) -> str:
    """Marker of ``law``: one per law in the order flown (o, s, ^, D, ...).

    Parameters
    ----------
    law : str
    laws : sequence of str
    """
    return _MARKERS[list(laws).index(law) % len(_MARKERS)] if law in laws else "o"


def law_label(law: str) -> str:
    """Legend text of a law (:data:`LABELS`, else :func:`~auvcli.report.names.law_title`).

    Parameters
    ----------
    law : str
    """
    return LABELS.get(law, law_title(law))


def _style(result, i: int, runs: Sequence[int]) -> dict:
    ms = sorted({int(result.mission_index[j]) for j in runs})
    k = ms.index(int(result.mission_index[i]))
    return {"color": law_color(result.law[i], result.laws), "ls": STYLES[k % len(STYLES)], "lw": 1.1}


def _finish_mask(result, i: int) -> np.ndarray:
    ft = result.metrics.finish_time[i]
    return result.t <= (ft if np.isfinite(ft) else np.inf)


def track(result, runs: Sequence[int]) -> Figure:
    """North-east plan view (path, waypoints with their spheres of acceptance seen from above,
    trajectories) and the depth profile.

    Parameters
    ----------
    result : FollowResult
    runs : sequence of int

    Returns
    -------
    Figure
    """
    fig, ax = _fig(1, 2, (11.5, 5.2), width_ratios=[1.1, 1.0])
    a, d = ax[0, 0], ax[0, 1]
    m0 = result.missions[result.mission_index[runs[0]]]
    wp = m0.waypoint_array
    a.plot(wp[:, 1], wp[:, 0], color="0.55", lw=2.5, alpha=0.6, label="path (waypoint legs)", zorder=1)
    th = np.linspace(0, 2 * np.pi, 60)
    for j, w in enumerate(wp):
        a.plot(w[1] + m0.acceptance_radius * np.sin(th), w[0] + m0.acceptance_radius * np.cos(th), color="0.4",
               lw=0.7)
        a.annotate(f"p{j}", (w[1], w[0]), textcoords="offset points", xytext=(6, 6), fontsize=8)
    a.plot(wp[:, 1], wp[:, 0], "o", color="k", ms=3.5, label="waypoints (sphere of acceptance, plan view)", zorder=3)
    for i in runs:
        keep = _finish_mask(result, i)
        x = result.state[keep, i]
        st = _style(result, i, runs)
        a.plot(x[:, 7], x[:, 6], label=run_label(result, i), zorder=2, **st)
        d.plot(result.t[keep], x[:, 8], label=run_label(result, i), **st)
    zd = result.refs["z_d"][:, runs[0]]
    d.plot(result.t, zd, color="0.55", lw=2.5, alpha=0.5, label="path depth $z_d$", zorder=0)
    a.set_xlabel("east (m)")
    a.set_ylabel("north (m)")
    a.set_aspect("equal", adjustable="datalim")
    a.set_title("plan view (north up)")
    a.grid(alpha=0.3)
    d.invert_yaxis()
    d.set_xlabel("time t (s)")
    d.set_ylabel("depth z (m, down)")
    d.set_title("depth profile")
    d.grid(alpha=0.3)
    figure_legend(fig, (a, d), ncols=3, where="lower")
    return fig


def errors(result, runs: Sequence[int]) -> Figure:
    """Cross-track and vertical-track error against time (the transient shaded).

    Parameters
    ----------
    result : FollowResult
    runs : sequence of int

    Returns
    -------
    Figure
    """
    fig, ax = _fig(2, 1, (11.5, 6.0), sharex=True)
    tr = result.missions[result.mission_index[runs[0]]].transient
    for k, (key, name, title) in enumerate((
            ("track.cross_track", "cross-track $y_e$ (m)", "cross-track error (+ to starboard of the path)"),
            ("track.vertical_track", "vertical-track $z_e$ (m)", "vertical-track error (+ below the path)"))):
        a = ax[k, 0]
        for i in runs:
            keep = _finish_mask(result, i)
            a.plot(result.t[keep], result.refs[key][keep, i], label=run_label(result, i), **_style(result, i, runs))
        a.axvspan(0, tr, color="0.9", zorder=0, label=f"transient ({tr:g} s, not in the metrics)")
        a.axhline(0, color="0.5", lw=0.6)
        a.set_ylabel(name)
        a.set_title(title, fontsize=10)
        a.grid(alpha=0.3)
    ax[1, 0].set_xlabel("time t (s)")
    figure_legend(fig, ax[:, 0], ncols=3)
    return fig


def actuators(result, runs: Sequence[int], fin_limit: float) -> Figure:
    """Rudder, stern plane (with the fin limits) and propeller against time.

    Parameters
    ----------
    result : FollowResult
    runs : sequence of int
    fin_limit : float
        Fin saturation, rad.

    Returns
    -------
    Figure
    """
    # the propeller is usually held (flat): a short panel, its value written in it
    fig, ax = _fig(3, 1, (11.5, 7.5), sharex=True, height_ratios=[3.0, 3.0, 1.2])
    names = ("rudder δr (deg)", "stern plane δs (deg)", "propeller\nn (rpm)")
    for k in range(3):
        a = ax[k, 0]
        lo, hi = np.inf, -np.inf
        for i in runs:
            keep = _finish_mask(result, i)
            v = result.act[keep, i, k]
            v = np.degrees(v) if k < 2 else v * _RPM
            a.plot(result.t[keep], v, label=run_label(result, i), **_style(result, i, runs))
            if np.isfinite(v).any():
                lo, hi = min(lo, np.nanmin(v)), max(hi, np.nanmax(v))
        if k < 2:
            limit_lines(a, float(np.degrees(fin_limit)))  # the limits inside the axes, with a margin
        else:
            a.ticklabel_format(axis="y", useOffset=False)
            ylo, yhi = a.get_ylim()
            mid, half = 0.5 * (ylo + yhi), max(0.5 * (yhi - ylo), 0.05 * abs(0.5 * (ylo + yhi)), 1.0)
            a.set_ylim(mid - half, mid + half)
            if np.isfinite(lo) and hi - lo < 1.0:
                a.text(0.005, 0.92, f"constant, {0.5 * (lo + hi):.0f} rpm", transform=a.transAxes, va="top",
                       fontsize=LFS)
        a.set_ylabel(names[k])
        a.grid(alpha=0.3)
    ax[2, 0].set_xlabel("time t (s)")
    figure_legend(fig, ax[:, 0], ncols=3)
    return fig


def current(result, runs: Sequence[int]) -> Figure:
    """Ocean current of the shown missions: horizontal speed, direction and vertical component.

    Parameters
    ----------
    result : FollowResult
    runs : sequence of int

    Returns
    -------
    Figure
    """
    fig, ax = _fig(3, 1, (11.5, 6.0), sharex=True)
    seen = set()
    for i in runs:
        mi = int(result.mission_index[i])
        m = result.missions[mi]
        key = (m.current.kind, m.current.seed)
        if key in seen:
            continue
        seen.add(key)
        c = result.current[:, i]
        lab = f"{m.current.kind}, seed {m.current.seed}" if m.current.kind == "gauss-markov" else m.current.kind
        ax[0, 0].plot(result.t, np.hypot(c[:, 0], c[:, 1]), label=lab)
        ax[1, 0].plot(result.t, np.degrees(np.arctan2(c[:, 1], c[:, 0])), label=lab)
        ax[2, 0].plot(result.t, c[:, 2], label=lab)
    for a, n in zip(ax[:, 0], ("speed (m/s)", "direction flowing towards,\nfrom north (deg)",
                               "vertical (m/s, + down)"), strict=True):
        a.set_ylabel(n)
        a.grid(alpha=0.3)
    ax[2, 0].set_xlabel("time t (s)")
    figure_legend(fig, ax[:, 0], ncols=4)
    return fig


def batch_metrics(result) -> Figure:
    """Cross-track RMS and finish time of every run of a batch: one point per law and mission, the missions
    on a categorical axis labelled by guidance law and current seed.

    Up to :data:`_SIDE_BY_SIDE` missions the two panels stand side by side; a larger batch stacks them on one
    shared, full-width mission axis with one-line labels turned upright (every mission labelled up to
    :data:`_MAX_TICK_LABELS`; beyond, every k-th, the others marked by minor ticks), so no two labels overlap.

    Parameters
    ----------
    result : FollowResult

    Returns
    -------
    Figure
    """
    nm = len(result.missions)
    stacked = nm > _SIDE_BY_SIDE
    if stacked:
        fig, ax = _fig(2, 1, (11.5, 8.0), sharex=True)
        panels = ax[:, 0]
    else:
        fig, ax = _fig(1, 2, (11.5, 4.2 if nm <= 8 else 5.0))
        panels = ax[0]
    off = {law: 0.12 * (k - 0.5 * (len(result.laws) - 1)) for k, law in enumerate(result.laws)}
    for law in result.laws:
        idx = [i for i in range(len(result)) if result.law[i] == law]
        x = np.asarray(result.mission_index[idx], float) + off[law]
        for a, y in ((panels[0], result.metrics.cross_track_rms[idx]), (panels[1], result.metrics.finish_time[idx])):
            a.plot(x, y, ls="none", marker=law_marker(law, result.laws), color=law_color(law, result.laws),
                   label=law_label(law), ms=5)
    panels[0].set_ylabel("cross-track RMS (m)")
    panels[1].set_ylabel("time to finish (s; unfinished runs not drawn)")
    if not np.isfinite(result.metrics.finish_time).any():  # nothing to draw: say so, no made-up axis
        panels[1].text(0.5, 0.5, "no run finished", transform=panels[1].transAxes,
                       ha="center", va="center", fontsize=11, color="0.35")
        panels[1].set_yticks([])
    step = -(-nm // _MAX_TICK_LABELS)  # ceil: every step-th mission labelled
    labelled = range(0, nm, step)
    ticks = [mission_label(result, m, sep=", " if stacked else "\n") for m in labelled]
    xlabel = "mission of the batch (guidance law, current seed)"
    if step > 1:
        xlabel += f"; one in {step} labelled, minor ticks mark the others"
    for a in panels:
        a.set_xticks(labelled, ticks, fontsize=8, rotation=0 if nm <= 8 else 90)
        if step > 1:
            a.set_xticks([m for m in range(nm) if m % step], minor=True)
        a.set_xlim(-0.6, nm - 0.4)
        a.grid(alpha=0.3, axis="y")
        if not stacked or a is panels[-1]:
            a.set_xlabel(xlabel)
    if stacked:
        panels[0].tick_params(axis="x", labelbottom=False)
    figure_legend(fig, panels, ncols=min(len(result.laws), 3))
    return fig
