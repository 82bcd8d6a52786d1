"""Figures of a speed sweep (matplotlib; return Figure objects, saving is the caller's).

Every plot is against the sweep speed; infeasible speeds are shaded, with the reason in the
legend (propeller limit, saturation, course not reached).
"""

from __future__ import annotations

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import pandas as pd  # noqa: E402
from matplotlib.figure import Figure  # noqa: E402

SHADE = "#f4c7c3"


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
        ax.set_xlabel("speed u0 (m/s)")
    fig.suptitle(title)
    fig.tight_layout()
    return fig


def _plot(ax, df: pd.DataFrame, col: str, label: str | None = None, **kw) -> None:
    d = df.sort_values("speed_mps")
    ax.plot(d.speed_mps, d[col], marker="o", ms=3, label=label or col, **kw)


def gains_figure(df: pd.DataFrame) -> Figure:
    """K, S and the switching gain (and eta) against speed."""
    fig, ax = plt.subplots(1, 3, figsize=(13, 4))
    for c in ("K_v", "K_r", "K_psi"):
        _plot(ax[0], df, c)
    ax[0].set_title("state feedback K (rad per unit state)")
    for c in ("S_v", "S_r", "S_psi"):
        _plot(ax[1], df, c)
    ax[1].set_title("sliding surface S (unit vector)")
    _plot(ax[2], df, "switching_gain", "switching gain g = -eta/(S'b) (rad)")
    ax2 = ax[2].twinx()
    d = df.sort_values("speed_mps")
    ax2.plot(d.speed_mps, d.eta, "--", color="tab:gray", label="eta (rad/s^2, right)")
    ax2.set_ylabel("eta")
    ax[2].set_yscale("log")
    ax[2].set_title("switching gain and eta")
    h1, l1 = ax[2].get_legend_handles_labels()
    h2, l2 = ax2.get_legend_handles_labels()
    ax[2].legend(h1 + h2, l1 + l2, fontsize=8)
    _finish(fig, ax, df, "Sliding-mode design across speed")
    ax[0].legend(fontsize=8)
    ax[1].legend(fontsize=8)
    return fig


def poles_figure(df: pd.DataFrame) -> Figure:
    """Open-loop yaw-plane poles (numeric and analytic models) against speed."""
    fig, ax = plt.subplots(1, 2, figsize=(12, 4))
    for c, m in (("tab:blue", "numeric"), ("tab:orange", "analytic")):
        for p in (2, 3):
            _plot(ax[0], df, f"ol_pole{p}_re_{m}", f"pole {p} ({m})", color=c,
                  ls="-" if p == 2 else ":")
    ax[0].set_ylabel("real part (1/s)")
    ax[0].set_title("open-loop yaw poles (pole 1, the heading integrator, is at 0)")
    ax[0].legend(fontsize=8)
    d = df.sort_values("speed_mps")
    for p in (2, 3):
        r = d[f"ol_pole{p}_re_numeric"] / d[f"ol_pole{p}_re_analytic"] - 1
        ax[1].plot(d.speed_mps, 100 * r, marker="o", ms=3, label=f"pole {p}: numeric / analytic - 1")
    ax[1].set_ylabel("%")
    ax[1].set_title("numeric (full 6-DOF) vs analytic (eq. 9) poles")
    ax[1].legend(fontsize=8)
    return _finish(fig, ax, df, "Open-loop yaw dynamics across speed")


def model_figure(df: pd.DataFrame) -> Figure:
    """Yaw-plane A and b entries, numeric and analytic, scaled by u0 and u0^2."""
    fig, ax = plt.subplots(1, 2, figsize=(12, 4))
    d = df.sort_values("speed_mps")
    u = d.speed_mps
    for c in ("A_vv", "A_vr", "A_rv", "A_rr"):
        line, = ax[0].plot(u, d[f"{c}_numeric"] / u, marker="o", ms=3, label=f"{c} numeric")
        ax[0].plot(u, d[f"{c}_analytic"] / u, ls="--", color=line.get_color(), label=f"{c} analytic")
    ax[0].set_title("A / u0 (constant if A scales with u0)")
    ax[0].legend(fontsize=7, ncol=2)
    for c in ("b_v", "b_r"):
        line, = ax[1].plot(u, d[f"{c}_numeric"] / u**2, marker="o", ms=3, label=f"{c} numeric")
        ax[1].plot(u, d[f"{c}_analytic"] / u**2, ls="--", color=line.get_color(), label=f"{c} analytic")
    ax[1].set_title("b / u0^2 (constant if b scales with u0^2)")
    ax[1].legend(fontsize=8)
    return _finish(fig, ax, df, "Yaw-plane model entries across speed")


def metrics_figure(df: pd.DataFrame) -> Figure:
    """Closed-loop metrics of the manoeuvre against speed."""
    fig, ax = plt.subplots(2, 3, figsize=(13, 7))
    items = [("settling_time_s", "settling time (s)"), ("overshoot_deg", "overshoot (deg)"),
             ("saturation_fraction", "rudder saturation fraction"),
             ("rudder_total_variation_rad", "rudder total variation (rad)"),
             ("control_energy", "control energy (rad^2 s)"),
             ("heading_error_final_deg", "final heading error (deg)")]
    for a, (c, t) in zip(np.ravel(ax), items, strict=True):
        _plot(a, df, c, t)
        a.set_title(t)
    _plot(ax[0, 0], df, "reaching_time_s", "reaching time (s)")
    _plot(ax[0, 0], df, "reaching_time_bound_s", "|sigma0|/eta bound (s)", ls="--")
    ax[0, 0].set_title("settling and reaching time (s)")
    ax[0, 0].legend(fontsize=8)
    return _finish(fig, ax, df, "Closed-loop nonlinear simulation across speed")


def schedule_figure(t: np.ndarray, course_deg: np.ndarray, runs: dict[str, dict[str, np.ndarray]]) -> Figure:
    """Course, rudder, surge speed and switching gain of the scheduled and fixed runs.

    Parameters
    ----------
    t : ndarray (n,)
        Time, s.
    course_deg : ndarray (n,)
        Commanded course, deg.
    runs : dict
        label -> {"psi_deg", "rudder_deg", "u_mps", "gain"} arrays of length n.
    """
    fig, ax = plt.subplots(4, 1, figsize=(11, 10), sharex=True)
    ax[0].plot(t, course_deg, "k--", lw=1, label="command")
    for name, r in runs.items():
        ax[0].plot(t, r["psi_deg"], label=name)
        ax[1].plot(t, r["rudder_deg"], label=name, lw=0.9)
        ax[2].plot(t, r["u_mps"], label=name)
        ax[3].plot(t, r["gain"], label=name)
    ax[0].set_ylabel("course (deg)")
    ax[1].set_ylabel("rudder (deg)")
    ax[2].set_ylabel("surge u (m/s)")
    ax[3].set_ylabel("switching gain (rad)")
    ax[3].set_xlabel("time (s)")
    for a in ax:
        a.grid(True, alpha=0.3)
        a.legend(fontsize=8)
    fig.suptitle("Gain-scheduled vs fixed sliding-mode law on a speed change")
    fig.tight_layout()
    return fig
