"""The ``[autopilot]`` manoeuvre as a frozen spec (parsed at the config edge, flown by
:mod:`auvcli.autopilot.study`).

Kept apart from the study so that loading a config (which builds this spec) does not load the
study's dependencies (pandas, the design stage).
"""

from __future__ import annotations

import dataclasses
import math

from auvcli.autopilot.build import DepthLimits

__all__ = ["ManoeuvreSpec"]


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
