"""The coupled autopilot's frozen specs: the ``[autopilot]`` manoeuvre (parsed at the config edge, flown
by :mod:`auvcli.autopilot.study`), its depth limits and the set-up of one coupled loop (:class:`LoopSetup`).

Kept apart from the study so that loading a config (which builds this spec) does not load the
study's dependencies (pandas, the design stage).
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Sequence

import numpy as np

from auvcli.errors import UsageError

__all__ = ["PROPELLER_MODES", "DepthLimits", "LoopSetup", "ManoeuvreSpec"]

#: How the propeller is driven: held at trim, or copied from the ``propeller`` reference.
PROPELLER_MODES: tuple[str, ...] = ("trim", "commanded")


@dataclasses.dataclass(frozen=True)
class DepthLimits:
    """Allowed depths of a manoeuvre (NED z, m, positive down).

    Attributes
    ----------
    min_depth : float
        Shallowest allowed depth (0: never above the surface), m (>= 0).
    max_depth : float
        Deepest allowed depth, m (> min_depth).
    """

    min_depth: float = 0.0
    max_depth: float = 100.0

    def __post_init__(self) -> None:
        if not (math.isfinite(self.min_depth) and self.min_depth >= 0):
            raise UsageError(f"min_depth_m: value {self.min_depth!r} not allowed: must be >= 0 "
                             "(z < 0 is above the surface)")
        if not (math.isfinite(self.max_depth) and self.max_depth > self.min_depth):
            raise UsageError(f"max_depth_m: value {self.max_depth!r} not allowed: must be > "
                             f"min_depth_m = {self.min_depth:g}")

    def check(self, depth: float, key: str) -> float:
        """``depth`` if it lies within the limits, else a one-line error naming ``key``.

        Parameters
        ----------
        depth : float
            Depth z, m.
        key : str
            Config key or option that gave it (named in the error).

        Raises
        ------
        UsageError
            Above the surface, above ``min_depth`` or below ``max_depth``.
        """
        d = float(depth)
        if not math.isfinite(d):
            raise UsageError(f"{key}: value {depth!r} not allowed: must be a finite depth in m")
        if d < 0:
            raise UsageError(f"{key}: value {d:g} not allowed: above the surface (depth z must be >= 0 m, "
                             "NED z positive down)")
        if d < self.min_depth or d > self.max_depth:
            raise UsageError(f"{key}: value {d:g} outside the allowed depth range "
                             f"[{self.min_depth:g}, {self.max_depth:g}] m (min_depth_m, max_depth_m)")
        return d


@dataclasses.dataclass(frozen=True, eq=False)
class LoopSetup:
    """How the coupled loop of :func:`~auvcli.autopilot.build.coupled_loop` is closed and started.

    A frozen spec, built at the edge and passed down.

    Attributes
    ----------
    switching : str or sequence of str
        ``tanh`` | ``sign`` | ``linear``, one or one per run (both channels; see
        :func:`~auvcli.autopilot.build.coupled_channels`).
    propeller : str
        One of :data:`PROPELLER_MODES`.
    yaw_ki, depth_ki : float
        Integrator gains on the heading / depth error (0: none).
    current_ned : ndarray (B, 3) or (3,), optional
        Constant ocean current, NED m/s (None: still water).
    water_relative : bool
        Channels use water-relative velocities (only matters with a current).
    fin_saturation, actuator_lag : bool
        Rudder and stern-plane saturation at the fin limit / first-order lag.
    trace_every : int
        Record every n-th sample (0: no :class:`~auvcli.simulate.blocks.Recorder`).
    initial_heading : float or ndarray (B,)
        psi at t = 0, rad.
    initial_depth : float or ndarray (B,)
        z at t = 0, m.
    backend : str
        Plant derivative backend.
    """

    switching: str | Sequence[str] = "tanh"
    propeller: str = "trim"
    yaw_ki: float = 0.0
    depth_ki: float = 0.0
    current_ned: np.ndarray | None = None
    water_relative: bool = True
    fin_saturation: bool = True
    actuator_lag: bool = False
    trace_every: int = 0
    initial_heading: float | np.ndarray = 0.0
    initial_depth: float | np.ndarray = 0.0
    backend: str = "auto"


@dataclasses.dataclass(frozen=True)
class ManoeuvreSpec:
    """What the coupled autopilot flies (the ``[autopilot]`` section; SI: m, s, rad, rad/s).

    Attributes
    ----------
    speeds : tuple of float
        Trim / design speeds, m/s.
    duration, dt : float
        s.
    switching : tuple of str
        Switching functions flown (``sign``, ``tanh``).
    propeller : str
        ``trim`` or ``commanded``.
    propeller_speed : float
        Commanded propeller speed, rad/s (``commanded``).
    propeller_time : float
        When the commanded propeller speed is applied, s.
    initial_depth, initial_heading : float
        m, rad.
    limits : DepthLimits
    fin_saturation, actuator_lag : bool
    depth_band, heading_band : float
        Settling bands, m and rad.
    current_ned : tuple of 3 floats
        Current of the nominal runs, NED m/s.
    study_currents : tuple of (3 floats)
        Constant currents of the ``combined, current k`` variants, NED m/s.
    depth_steps : tuple of (time_s, depth_m)
    course_steps : tuple of (time_s, heading_rad)
    feasibility_speeds : tuple of float
        Speed grid of the feasibility scan, m/s.
    """

    speeds: tuple[float, ...] = (0.75, 1.5)
    duration: float = 300.0
    dt: float = 0.05
    switching: tuple[str, ...] = ("sign", "tanh")
    propeller: str = "trim"
    propeller_speed: float = 0.0
    propeller_time: float = 0.0
    initial_depth: float = 10.0
    initial_heading: float = 0.0
    limits: DepthLimits = dataclasses.field(default_factory=DepthLimits)
    fin_saturation: bool = True
    actuator_lag: bool = False
    depth_band: float = 0.1
    heading_band: float = math.radians(0.5)
    current_ned: tuple[float, float, float] = (0.0, 0.0, 0.0)
    study_currents: tuple[tuple[float, float, float], ...] = ((0.0, 0.2, 0.0), (0.0, 0.0, 0.02))
    depth_steps: tuple[tuple[float, float], ...] = ((5.0, 20.0),)
    course_steps: tuple[tuple[float, float], ...] = ((5.0, math.radians(30.0)),)
    feasibility_speeds: tuple[float, ...] = (0.5, 0.6, 0.7, 0.75, 0.9, 1.0, 1.25, 1.5, 1.75, 1.85)
