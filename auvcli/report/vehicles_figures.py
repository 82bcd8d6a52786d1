"""Figures of the one page comparing vehicles (:mod:`auvcli.report.vehicles_report`): one panel per vehicle.

``follow``: each vehicle's plan view and its cross-track / vertical-track errors, every law of its first
mission, one column per vehicle (each on its own time base: the vehicles finish at different times).
``sweep``: the feasible speeds of every vehicle on one speed axis and the closed-loop settling time.
Matplotlib Figure objects on an Agg canvas; saving is the caller's.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
from matplotlib.figure import Figure

from auvcli.report.figures import figure_legend
from auvcli.report.mission_figures import _fig, law_color
from auvcli.report.names import law_title

#: Colours of the vehicles on a shared axis (sweep), in the order flown.
VEHICLE_COLORS = ("#2471a3", "#d35400", "#1e8449", "#8e44ad")


def _runs(result) -> list[int]:
    """The runs drawn for a vehicle: every law on its first mission."""
    return [result.run_index(law, 0) for law in result.laws]


def _kept(result, i: int) -> np.ndarray:
    """Samples of run ``i`` up to its finish (all of them when it did not finish)."""
    ft = result.metrics.finish_time[i]
    return result.t <= (ft if np.isfinite(ft) else np.inf)


def tracks(vehicles: Sequence) -> Figure:
    """The plan view (north up) of every vehicle's runs, one panel per vehicle, the waypoint path in grey.

    Parameters
    ----------
    vehicles : sequence of :class:`~auvcli.report.vehicles_report.Vehicle`
        Each with a :class:`~auvcli.mission.result.FollowResult`.

    Returns
    -------
    Figure
    """
    n = len(vehicles)
    fig, ax = _fig(1, n, (5.2 * n + 0.5, 5.4))
    for k, v in enumerate(vehicles):
        a, res = ax[0, k], v.result
        wp = res.missions[0].waypoint_array
        a.plot(wp[:, 1], wp[:, 0], "o-", color="0.55", lw=2.5, ms=4, alpha=0.6, label="path (waypoint legs)")
        for i in _runs(res):
            x = res.state[_kept(res, i), i]
            a.plot(x[:, 7], x[:, 6], color=law_color(res.law[i], res.laws), lw=1.1, label=law_title(res.law[i]))
        a.set_aspect("equal", adjustable="datalim")
        a.set_title(v.title)
        a.set_xlabel("east (m)")
        a.set_ylabel("north (m)")
        a.grid(alpha=0.3)
    figure_legend(fig, ax[0, :], ncols=4, where="lower")
    return fig


def errors(vehicles: Sequence) -> Figure:
    """Cross-track (top) and vertical-track (bottom) error against time, one column per vehicle.

    Parameters
    ----------
    vehicles : sequence of :class:`~auvcli.report.vehicles_report.Vehicle`
        Each with a :class:`~auvcli.mission.result.FollowResult`.

    Returns
    -------
    Figure
    """
    n = len(vehicles)
    fig, ax = _fig(2, n, (5.2 * n + 0.5, 6.0), sharey="row")
    for k, v in enumerate(vehicles):
        res = v.result
        for row, key in enumerate(("track.cross_track", "track.vertical_track")):
            a = ax[row, k]
            for i in _runs(res):
                keep = _kept(res, i)
                a.plot(res.t[keep], res.refs[key][keep, i], color=law_color(res.law[i], res.laws), lw=1.1,
                       label=law_title(res.law[i]))
            tr = res.missions[0].transient
            a.axvspan(0, tr, color="0.9", zorder=0, label="transient (not in the metrics)")
            a.axhline(0, color="0.5", lw=0.6)
            a.grid(alpha=0.3)
        ax[0, k].set_title(v.title)
        ax[1, k].set_xlabel("time t (s)")
    ax[0, 0].set_ylabel("cross-track $y_e$ (m)")
    ax[1, 0].set_ylabel("vertical-track $z_e$ (m)")
    figure_legend(fig, ax, ncols=4, where="lower")
    return fig


def feasible(vehicles: Sequence) -> Figure:
    """Every vehicle's sweep on one speed axis: feasible speeds (filled) and not (crosses), the feasible
    range as a bar (top), and the closed-loop settling time of each speed (bottom).

    Parameters
    ----------
    vehicles : sequence of :class:`~auvcli.report.vehicles_report.Vehicle`
        Each with a :class:`~auvcli.sweep.result.SweepResult`.

    Returns
    -------
    Figure
    """
    n = len(vehicles)
    fig, ax = _fig(2, 1, (9.0, 2.2 + 0.5 * n + 3.2), sharex=True, height_ratios=[0.6 + 0.45 * n, 3.0])
    top, bot = ax[0, 0], ax[1, 0]
    for k, v in enumerate(vehicles):
        c = VEHICLE_COLORS[k % len(VEHICLE_COLORS)]
        df = v.result.to_pandas()
        u, ok = df["speed_mps"].to_numpy(float), df["feasible"].to_numpy(bool)
        y = n - 1 - k
        if ok.any():
            top.plot([u[ok].min(), u[ok].max()], [y, y], color=c, lw=7, alpha=0.3, solid_capstyle="round")
        top.plot(u[ok], np.full(ok.sum(), y), "o", color=c, ms=6, label=f"{v.title}: feasible")
        top.plot(u[~ok], np.full((~ok).sum(), y), "x", color="0.35", ms=6, mew=1.5)
        st = df["settling_time_s"].to_numpy(float)
        bot.plot(u, np.where(ok, st, np.nan), "o-", color=c, lw=1.2, ms=4, label=f"{v.title}: settling time")
    top.plot([], [], "x", color="0.35", mew=1.5, label="not feasible (reason: the vehicle's sweep.csv)")
    top.set_yticks(range(n), [v.title for v in reversed(vehicles)])
    top.set_ylim(-0.6, n - 0.4)
    top.set_title("feasible speed range per vehicle")
    top.grid(alpha=0.3, axis="x")
    bot.set_xlabel("speed $u_0$ (m/s)")
    bot.set_ylabel("settling time (s)")
    bot.set_title("closed-loop settling time at the feasible speeds")
    bot.grid(alpha=0.3)
    figure_legend(fig, (top, bot), ncols=3, where="lower")
    return fig
