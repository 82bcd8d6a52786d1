"""The ``[sweep]`` config section: the speed grid, feasibility thresholds, and the
speed-change manoeuvre of the gain-scheduling demonstration.

Layout (every key optional; SI unless the unit is in the name)::

    [sweep]
    speeds = "0.5:2.0"                # default grid: "START:STOP[:STEP]" (STOP included), "S1,S2,..."
                                      # or an array [S1, S2, ...], m/s
    max_saturation_fraction = 0.5     # rudder saturated longer than this share of the run -> infeasible
    course_tolerance_deg = 0.5        # |final heading error| above this -> "course not reached"

    [sweep.schedule]                  # gain-scheduled vs fixed design on a speed change
    start_speed_mps = 0.75            # initial trim (propeller at its trim rpm)
    end_speed_mps = 1.5               # final trim rpm
    ramp_start_s = 60.0               # propeller rpm ramp between the two trims
    ramp_duration_s = 30.0
    duration_s = 300.0
    dt_s = 0.05
    course_times_s = [0.0, 100.0, 170.0]   # course steps: time each command starts, s
    course_deg = [20.0, -20.0]        # and the commanded course, deg
    fixed_design_speed_mps = 0.75     # the fixed design to compare with (default:
                                      # start_speed_mps, the design of the initial speed)
"""

from __future__ import annotations

import math
from pathlib import Path

from auvcli.config.reader import Table
from auvcli.sweep.spec import ScheduleManoeuvre, SweepSection

__all__ = ["ScheduleManoeuvre", "SweepSection", "read_sweep"]


def _read_schedule(t: Table) -> ScheduleManoeuvre:
    d = ScheduleManoeuvre()
    u1 = t.number("start_speed_mps", d.start_speed, gt=0.0, le=5.0)
    u2 = t.number("end_speed_mps", d.end_speed, gt=0.0, le=5.0)
    if u2 == u1:
        raise t.error("end_speed_mps", f"value {u2:g} must differ from start_speed_mps {u1:g} (a speed change)")
    r0 = t.number("ramp_start_s", d.ramp_start, ge=0.0)
    rd = t.number("ramp_duration_s", d.ramp_duration, ge=0.0)
    T = t.number("duration_s", d.duration, gt=0.0, le=36000.0)
    dt = t.number("dt_s", d.dt, gt=0.0, le=1.0)
    if dt > T:
        raise t.error("dt_s", f"value {dt:g} larger than duration_s {T:g}")
    if r0 + rd > T:
        raise t.error("ramp_duration_s", f"ramp ends at {r0 + rd:g} s, after duration_s {T:g}")
    times = t.numbers("course_times_s", list(d.course_times), min_length=1)
    course = t.numbers("course_deg", [math.degrees(c) for c in d.course], min_length=1)
    if len(times) != len(course):
        raise t.error("course_deg", f"expected {len(times)} values (one per course_times_s), got {len(course)}")
    if times[0] != 0.0 or any(b <= a for a, b in zip(times, times[1:], strict=False)):
        raise t.error("course_times_s", f"must start at 0 and increase strictly, got {list(times)}")
    if times[-1] >= T:
        raise t.error("course_times_s", f"last step at {times[-1]:g} s is not before duration_s {T:g}")
    if any(abs(c) > 180.0 for c in course):
        raise t.error("course_deg", f"values must lie in [-180, 180], got {list(course)}")
    fixed = t.number("fixed_design_speed_mps", u1, gt=0.0, le=5.0)
    t.finish()
    return ScheduleManoeuvre(u1, u2, r0, rd, T, dt, tuple(times),
                             tuple(math.radians(c) for c in course), fixed)


def read_sweep(t: Table, base: Path) -> SweepSection:
    """Read and validate ``[sweep]`` (defaults for an empty table)."""
    from auvcli.speedgrid import parse_speed_grid

    d = SweepSection()
    raw = t.data.get("speeds")
    if isinstance(raw, list):  # an array is the comma list written as TOML: speeds = [0.5, 0.75]
        speeds = ",".join(repr(v) for v in t.numbers("speeds", required=True, min_length=1))
    elif isinstance(raw, int | float) and not isinstance(raw, bool):  # one number: a one-speed grid
        speeds = repr(t.number("speeds", required=True))
    else:
        speeds = t.string("speeds", d.speeds)
    parse_speed_grid(speeds, name=t.key("speeds"), file=t.file)  # ConfigError naming file and key
    sat = t.number("max_saturation_fraction", d.max_saturation_fraction, ge=0.0, le=1.0)
    tol = t.number("course_tolerance_deg", math.degrees(d.course_tolerance), gt=0.0, le=180.0)
    sched = _read_schedule(t.table("schedule"))
    t.finish()
    return SweepSection(speeds, sat, math.radians(tol), sched)
