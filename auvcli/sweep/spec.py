"""The sweep's spec: the speed grid, feasibility thresholds, and the speed-change manoeuvre of
the gain-scheduling demonstration (parsed from ``[sweep]`` by :mod:`auvcli.config.sections.sweep`)."""

from __future__ import annotations

import dataclasses
import math


@dataclasses.dataclass(frozen=True)
class ScheduleManoeuvre:
    """The speed-change manoeuvre of the gain-scheduling demo (SI inside).

    Attributes
    ----------
    start_speed, end_speed : float
        Trim speeds the propeller ramps between, m/s.
    ramp_start, ramp_duration : float
        Start and length of the linear propeller-rpm ramp, s.
    duration, dt : float
        Run length and RK4 step, s.
    course_times : tuple of float
        Times at which each course command starts, s (increasing, first 0).
    course : tuple of float
        Commanded course after each time, rad.
    fixed_design_speed : float
        Speed of the fixed (unscheduled) design it is compared with, m/s.
    """

    start_speed: float = 0.75
    end_speed: float = 1.5
    ramp_start: float = 60.0
    ramp_duration: float = 30.0
    duration: float = 300.0
    dt: float = 0.1
    course_times: tuple[float, ...] = (0.0, 150.0)
    course: tuple[float, ...] = tuple(math.radians(c) for c in (20.0, -20.0))
    fixed_design_speed: float = 0.75


@dataclasses.dataclass(frozen=True)
class SweepSection:
    """The ``[sweep]`` section.

    Attributes
    ----------
    speeds : str
        Default speed grid text (``START:STOP[:STEP]`` or comma list), m/s.
    max_saturation_fraction : float
        A speed whose rudder is saturated for more than this fraction of the manoeuvre is
        flagged infeasible.
    course_tolerance : float
        Final heading error above which the course counts as not reached, rad.
    schedule : ScheduleManoeuvre
    """

    speeds: str = "0.5:2.0"
    max_saturation_fraction: float = 0.5
    course_tolerance: float = math.radians(0.5)
    schedule: ScheduleManoeuvre = dataclasses.field(default_factory=ScheduleManoeuvre)
