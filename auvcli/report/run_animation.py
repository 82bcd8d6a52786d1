"""A 3-D animation of a run's track (``auvcli plot LOG.mcap --animation gif``), drawn from a
:class:`auvcli.logs.read.RunLog`.

East, north and height (up = minus depth) in metres, on one scale when the track allows; the
mission's waypoints dashed, the track so far solid, the vehicle a marker with its heading. The
frames are evenly spaced in time. Written through Matplotlib's animation writers: GIF with
Pillow (always there: a Matplotlib dependency), MP4 with ffmpeg (when it is on the PATH).
"""

from __future__ import annotations

import math
import os

import numpy as np

from auvcli.errors import UsageError

#: Animation formats and the Matplotlib writer of each.
WRITERS = {"gif": "pillow", "mp4": "ffmpeg"}
#: Frames of an animation (evenly spaced in time) and their rate, frames per second.
FRAMES, FPS = 120, 15


def check_animation(fmt: str) -> str:
    """``--animation`` checked: ``gif`` or ``mp4`` with its writer present, else a one-line usage error."""
    from matplotlib import animation

    f = fmt.strip().lower()
    if f not in WRITERS:
        raise UsageError(f"--animation: format {fmt!r} not allowed: must be one of {', '.join(WRITERS)}")
    if not animation.writers.is_available(WRITERS[f]):
        raise UsageError(f"--animation: {f} needs Matplotlib's {WRITERS[f]!r} writer (ffmpeg on the PATH), "
                         "which is not available here; use --animation gif")
    return f


def track_animation(log, frames: int | None = None) -> tuple:
    """The figure and :class:`matplotlib.animation.FuncAnimation` of the run's 3-D track.

    Parameters
    ----------
    log : RunLog
        A log with positions (x, y, z) and heading psi.
    frames : int, optional
        Frames, evenly spaced over the run (default :data:`FRAMES`; fewer when the run has fewer samples).

    Returns
    -------
    (Figure, FuncAnimation)

    Raises
    ------
    UsageError
        A log without positions (the linear yaw model).
    """
    from matplotlib import animation

    from auvcli.report.run_figures import agg_figure, title

    if not log.has("x", "y", "z", "psi"):
        raise UsageError(f"--animation: {log.source} has no positions (the linear yaw model); nothing to animate")
    f = log.fields
    east, north, up = f["y"], f["x"], -f["z"]
    k = np.unique(np.linspace(0, len(log.t) - 1, max(2, int(FRAMES if frames is None else frames))).round().astype(int))
    fig = agg_figure((6.4, 5.6))
    fig.set_layout_engine(None)
    ax = fig.add_subplot(projection="3d")
    pts = [np.stack([east, north, up], -1)]
    if log.waypoints is not None:
        wp = log.waypoints
        ax.plot(wp[:, 1], wp[:, 0], -wp[:, 2], "--", color="#222222", lw=0.9, marker="o", ms=3,
                label="waypoints (path)")
        pts.append(np.stack([wp[:, 1], wp[:, 0], -wp[:, 2]], -1))
    lo, hi = np.min([p.min(0) for p in pts], 0), np.max([p.max(0) for p in pts], 0)
    span = max(float(np.max(hi - lo)), 1e-3)
    mid = (lo + hi) / 2
    ax.set_xlim(mid[0] - span / 2, mid[0] + span / 2)
    ax.set_ylim(mid[1] - span / 2, mid[1] + span / 2)
    zr = max(float(hi[2] - lo[2]), span / 20)  # the depth axis on its own scale when the track is flat
    ax.set_zlim(mid[2] - zr / 2 - 0.05 * zr, mid[2] + zr / 2 + 0.05 * zr)
    ax.set_xlabel("east y (m)")
    ax.set_ylabel("north x (m)")
    ax.set_zlabel("height -z (m)")
    fig.suptitle(title(log), fontsize=9)
    (track,) = ax.plot([], [], [], color="#1f77b4", lw=1.3, label="track")
    (dot,) = ax.plot([], [], [], "o", color="#d62728", ms=5, label="vehicle")
    (nose,) = ax.plot([], [], [], color="#d62728", lw=1.5)
    stamp = ax.text2D(0.02, 0.95, "", transform=ax.transAxes, fontsize=9)
    ax.legend(loc="upper right", fontsize=8)
    arm = 0.06 * span

    def draw(j: int):
        i = k[j]
        track.set_data_3d(east[:i + 1], north[:i + 1], up[:i + 1])
        dot.set_data_3d(east[i:i + 1], north[i:i + 1], up[i:i + 1])
        psi = f["psi"][i]
        nose.set_data_3d([east[i], east[i] + arm * math.sin(psi)], [north[i], north[i] + arm * math.cos(psi)],
                         [up[i], up[i]])
        stamp.set_text(f"t = {log.t[i]:.1f} s")
        return track, dot, nose, stamp

    anim = animation.FuncAnimation(fig, draw, frames=len(k), interval=1000 / FPS, blit=False)
    return fig, anim


def write_animation(target, log, stem: str, fmt: str, dpi: float = 80) -> str:
    """Write the track animation as ``<stem>.<fmt>`` into the open output folder ``target``; return the name.

    Parameters
    ----------
    target : OutputDir
    log : RunLog
    stem : str
    fmt : str
        ``gif`` or ``mp4`` (:func:`check_animation`).
    dpi : float
        Resolution of the frames.
    """
    from matplotlib import animation

    from auvcli.report.figures import close

    fig, anim = track_animation(log)
    name = f"{stem}.{fmt}"
    writer = animation.writers[WRITERS[fmt]](fps=FPS)
    anim.save(os.fspath(target.file(name)), writer=writer, dpi=dpi)
    close(fig)
    return name
