"""The figure set of one run (``simulate --out FOLDER``, ``auvcli plot LOG.mcap``), drawn from a
:class:`auvcli.logs.read.RunLog` (the log read back: the same figures from the run and from its log).

==============  ====================================================================================
figure          panels
==============  ====================================================================================
``positions``   plan view (north over east, the mission's waypoints), depth over time (6-DOF only)
``attitude``    roll, pitch (and its command), heading (and its command), deg
``velocities``  surge, sway, heave (m/s); roll, pitch, yaw rate (deg/s)
``actuators``   rudder (command and applied) with the fin limit, stern plane, propeller (rpm)
``references``  ``simulate``: heading command and error, sliding variable and sat(σ/φ);
                mission: heading, pitch and depth commands, cross- and vertical-track errors
==============  ====================================================================================

Rendering only: every number comes from the log (SI there, degrees and rpm here, on the axes).
Each function returns a :class:`matplotlib.figure.Figure`, by default on an Agg canvas
(``new_figure`` may give pyplot's, to show them).
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from pathlib import Path

import numpy as np
from matplotlib.figure import Figure

from auvcli.report.figures import C_CMD, C_LIM, figure_legend
from auvcli.report.names import law_title

#: Resolution of the saved PNGs, dots per inch.
DPI = 100
#: Stems of the figure files, in drawing order.
STEMS = ("positions", "attitude", "velocities", "actuators", "references")
_DEG = 180.0 / math.pi
_RPM = 60.0 / (2.0 * math.pi)
C_RUN, C_AUX = "#1f77b4", "#d62728"
#: One colour per series of a figure (its legend is shared by the panels).
_PALETTE = ("#1f77b4", "#ff7f0e", "#2ca02c", "#9467bd", "#8c564b", "#e377c2", "#d62728")
NewFigure = Callable[[tuple[float, float]], Figure]


def agg_figure(size: tuple[float, float]) -> Figure:
    """A figure of ``size`` inches with the constrained layout on an Agg canvas (no pyplot state)."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg

    fig = Figure(figsize=size, layout="constrained")
    FigureCanvasAgg(fig)
    return fig


def title(log) -> str:
    """The run a figure shows, in words: the log's name, the vehicle flown and its label (``simulate``) or law
    (mission)."""
    run = log.metadata.get("run") or {}
    metrics = log.metadata.get("metrics") or {}
    if log.kind == "mission":
        what = f"{law_title(metrics.get('law', '?'))} on {log.metadata.get('mission_file', 'a mission')}"
    else:
        what = f"{run.get('label', 'run')}, {run.get('plant', '?')} plant"
    vehicle = (log.metadata.get("vehicle") or {}).get("title")  # a log written before it was recorded: none
    return f"{Path(log.source).name}: " + (f"{vehicle}, " if vehicle else "") + what


def _axes(new_figure: NewFigure, rows: int, log, height: float = 2.0):
    fig = new_figure((7.6, 0.9 + height * rows))
    axs = fig.subplots(rows, 1, sharex=True, squeeze=False)[:, 0]
    for ax in axs:
        ax.grid(True, lw=0.4, alpha=0.5)
    axs[-1].set_xlabel("time t (s)")
    fig.suptitle(title(log), fontsize=9)
    return fig, axs


def _heading_on_state_branch(psi: np.ndarray, cmd: np.ndarray) -> np.ndarray:
    """The heading command drawn next to ``psi``: psi + wrap(cmd - psi), so a turn past ±180 deg stays one line."""
    return psi + np.angle(np.exp(1j * (cmd - psi)))


def positions(log, new_figure: NewFigure = agg_figure) -> Figure | None:
    """Plan view (north over east, equal scale) and depth over time; None for a log without positions."""
    if not log.has("x", "y", "z"):
        return None
    f = log.fields
    fig = new_figure((9.0, 4.6))
    plan, depth = fig.subplots(1, 2, width_ratios=(1.0, 1.25))
    if log.waypoints is not None:
        wp = log.waypoints
        plan.plot(wp[:, 1], wp[:, 0], "--", color=C_CMD, lw=0.9, marker="o", ms=4, label="waypoints (path)")
    plan.plot(f["y"], f["x"], color=C_RUN, lw=1.2, label="track")
    plan.plot(f["y"][0], f["x"][0], "o", color="#2ca02c", ms=5, label="start")
    plan.plot(f["y"][-1], f["x"][-1], "s", color=C_AUX, ms=5, label="end")
    plan.set_aspect("equal", adjustable="datalim")
    plan.set_xlabel("east y (m)")
    plan.set_ylabel("north x (m)")
    plan.set_title("plan view", fontsize=9)
    depth.plot(log.t, f["z"], color=C_RUN, lw=1.2, label="depth z")
    if log.has("depth_command"):
        depth.plot(log.t, f["depth_command"], "--", color=C_CMD, lw=0.9, label="commanded depth z_d")
    depth.invert_yaxis()
    depth.set_xlabel("time t (s)")
    depth.set_ylabel("depth z (m, down)")
    depth.set_title("depth", fontsize=9)
    for ax in (plan, depth):
        ax.grid(True, lw=0.4, alpha=0.5)
    fig.suptitle(title(log), fontsize=9)
    figure_legend(fig, (plan, depth), ncols=5, where="lower")
    return fig


def attitude(log, new_figure: NewFigure = agg_figure) -> Figure:
    """Roll, pitch and heading in degrees, with the pitch and heading commands where the log has them."""
    f = log.fields
    rows = [("phi", "roll φ (deg)", None), ("theta", "pitch θ (deg)", "pitch_command"),
            ("psi", "heading ψ (deg)", "heading_command")]
    rows = [r for r in rows if r[0] in f]
    fig, axs = _axes(new_figure, len(rows), log, 1.7)
    for ax, (name, ylabel, cmd) in zip(axs, rows, strict=True):
        ax.plot(log.t, f[name] * _DEG, color=C_RUN, lw=1.1, label="vehicle")
        if cmd is not None and cmd in f:
            ref = _heading_on_state_branch(f[name], f[cmd]) if name == "psi" else f[cmd]
            ax.plot(log.t, ref * _DEG, "--", color=C_CMD, lw=0.9, label="command")
        ax.set_ylabel(ylabel)
    figure_legend(fig, axs, where="lower")
    return fig


def velocities(log, new_figure: NewFigure = agg_figure) -> Figure:
    """Linear velocities (m/s) and angular rates (deg/s) in the body frame."""
    f = log.fields
    groups = [(("u", "v", "w"), 1.0, "velocity (m/s)", ("surge u", "sway v", "heave w")),
              (("p", "q", "r"), _DEG, "rate (deg/s)", ("roll rate p", "pitch rate q", "yaw rate r"))]
    groups = [g for g in groups if any(n in f for n in g[0])]
    fig, axs = _axes(new_figure, len(groups), log, 2.2)
    for k, (ax, (names, scale, ylabel, labels)) in enumerate(zip(axs, groups, strict=True)):
        for n, lab, c in zip(names, labels, _PALETTE[3 * k:3 * k + 3], strict=True):
            if n in f:
                ax.plot(log.t, f[n] * scale, color=c, lw=1.0, label=lab)
        ax.set_ylabel(ylabel)
    figure_legend(fig, axs, ncols=6, where="lower")
    return fig


def actuators(log, new_figure: NewFigure = agg_figure) -> Figure:
    """Rudder (command before saturation, and applied), stern plane (deg) and propeller (rpm)."""
    f = log.fields
    rows = [r for r in ("rudder_actual", "stern_plane_actual", "propeller_actual") if r in f]
    fig, axs = _axes(new_figure, len(rows), log, 1.8)
    held = log.metadata.get("held_inputs") or {}
    limit = (log.metadata.get("actuator_limits") or {}).get("fin_limit_rad")
    for ax, name in zip(axs, rows, strict=True):
        note = " (held at trim)" if name in held else ""
        if name == "propeller_actual":
            ax.plot(log.t, f[name] * _RPM, color="#2ca02c", lw=1.1, label="propeller" + note)
            ax.set_ylabel("propeller (rpm)")
            continue
        if name == "rudder_actual" and "rudder_command" in f:  # under the applied rudder: seen where it saturates
            ax.plot(log.t, f["rudder_command"] * _DEG, color="#9a9a9a", lw=1.6,
                    label="rudder command (law output, before saturation)")
        label = {"rudder_actual": "rudder applied δr", "stern_plane_actual": "stern plane applied δs"}[name]
        ax.plot(log.t, f[name] * _DEG, color=C_RUN if name == "rudder_actual" else "#ff7f0e", lw=0.9,
                label=label + note)
        if limit is not None:
            for sgn in (1.0, -1.0):
                ax.axhline(sgn * limit * _DEG, color=C_LIM, ls=(0, (5, 3)), lw=0.9,
                           label=f"fin limit ±{limit * _DEG:.3g} deg" if sgn > 0 else None)
        ax.set_ylabel(("rudder δr" if name == "rudder_actual" else "stern plane δs") + " (deg)")
    figure_legend(fig, axs, ncols=2, where="lower")
    return fig


def references(log, new_figure: NewFigure = agg_figure) -> Figure:
    """The commands and errors the controller worked on: heading error and the sliding variable
    (``simulate``), or the track errors and the guidance's commands (mission)."""
    f = log.fields
    if log.kind == "mission":
        rows = [(("cross_track", "vertical_track"), 1.0, "track error (m)", ("cross-track y_e", "vertical-track z_e")),
                (("yaw_error",), _DEG, "heading error (deg)", ("heading error ψ - ψ_d",)),
                (("depth_error",), _DEG if log.unit("depth_error") == "rad" else 1.0,
                 f"depth-channel error ({'deg' if log.unit('depth_error') == 'rad' else 'm'})",
                 ("θ - θ_d (PID)" if log.unit("depth_error") == "rad" else "z - z_d (SMC)",))]
    else:
        rows = [(("heading_command",), _DEG, "command ψ_d (deg)", ("heading command ψ_d",)),
                (("heading_error",), _DEG, "heading error (deg)", ("heading error wrap(ψ - ψ_d)",)),
                (("sigma", "sat"), 1.0, "σ (Sᵀx), sat(σ/φ)", ("sliding variable σ", "switching sat(σ/φ)"))]
    rows = [r for r in rows if any(n in f for n in r[0])]
    fig, axs = _axes(new_figure, len(rows), log, 1.8)
    k = 0
    for ax, (names, scale, ylabel, labels) in zip(axs, rows, strict=True):
        for n, lab in zip(names, labels, strict=True):
            if n in f:
                ax.plot(log.t, f[n] * scale, color=_PALETTE[k], lw=1.0, label=lab)
                k += 1
        ax.axhline(0.0, color="#888888", lw=0.6)
        ax.set_ylabel(ylabel)
    figure_legend(fig, axs, ncols=4, where="lower")
    return fig


def figure_set(log, new_figure: NewFigure = agg_figure) -> list[tuple[str, Figure]]:
    """Every figure of the run, ``(stem, figure)`` in :data:`STEMS` order (``positions`` only with positions).

    Parameters
    ----------
    log : RunLog
        From :func:`auvcli.logs.read.read_log`.
    new_figure : callable
        ``new_figure((w, h))`` -> Figure with a constrained layout (default: on an Agg canvas).

    Returns
    -------
    list of (str, Figure)
    """
    draw = {"positions": positions, "attitude": attitude, "velocities": velocities, "actuators": actuators,
            "references": references}
    out = [(stem, draw[stem](log, new_figure)) for stem in STEMS]
    return [(stem, fig) for stem, fig in out if fig is not None]


def write_run_plots(target, log, stem: str, *, formats: Sequence[str] = ("png",), dpi: float = DPI) -> list[str]:
    """Write the run's table ``<stem>.csv`` and its figures (each in ``formats``) into ``target``.

    Parameters
    ----------
    target : OutputDir
        The open output folder.
    log : RunLog
    stem : str
        Name of the table (the log's own, e.g. ``run`` for ``run.mcap``).
    formats : sequence of str
        Figure formats (:data:`auvcli.report.save.FORMATS`).
    dpi : float
        Raster resolution.

    Returns
    -------
    list of str
        The files written, table first.
    """
    from auvcli.report.figures import close
    from auvcli.report.save import save_figure

    target.write_csv(f"{stem}.csv", log.table(), float_format=None)  # shortest round-trip: the log's values
    names = [f"{stem}.csv"]
    for name, fig in figure_set(log):
        names += save_figure(fig, target, name, formats=formats, dpi=dpi)
        close(fig)
    return names


def show_figures(log) -> str | None:
    """Show the run's figures in windows (blocks until they are closed); a one-line reason when it cannot.

    Returns
    -------
    str or None
        Why nothing was shown (no display, no interactive Matplotlib backend), else None.
    """
    import os
    import sys

    if sys.platform.startswith("linux") and not (os.environ.get("DISPLAY") or os.environ.get("WAYLAND_DISPLAY")):
        return "--plot: no display (DISPLAY and WAYLAND_DISPLAY are unset); the figures were not shown"
    import matplotlib.pyplot as plt
    from matplotlib.backends import BackendFilter, backend_registry

    backend = plt.get_backend()
    if backend.lower() not in {b.lower() for b in backend_registry.list_builtin(BackendFilter.INTERACTIVE)}:
        return f"--plot: Matplotlib has no interactive backend here (it uses {backend!r}); the figures were not shown"
    figs = figure_set(log, lambda size: plt.figure(figsize=size, layout="constrained"))
    for stem, fig in figs:
        fig.canvas.manager.set_window_title(f"auvcli: {stem}")
    plt.show()
    return None
