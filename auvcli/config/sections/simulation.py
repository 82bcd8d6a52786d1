"""The ``[simulation]`` config section: the closed-loop manoeuvre and its integration.

Layout (every key optional; SI unless the unit is in the name)::

    [simulation]
    duration_s = 200.0                 # simulated time
    dt_s = 0.05                        # fixed RK4 step (see auvcli.simulate.yaw)
    switching = "tanh"                 # tanh | sign
    initial_heading_deg = 0.0          # vehicle heading at t = 0 (also psi_d before the 1st entry)
    current_ned_mps = [0.0, 0.0, 0.0]  # constant ocean current, NED
    actuator_lag = false               # first-order rudder lag (vehicle data's time constant)
    rudder_saturation = true           # clip the rudder at the vehicle's fin limit
    sway_reference = "water"           # sway velocity fed back: water (relative) | ground
    settling_band_deg = 0.5            # heading band of the settling time
    reaching_band = 0.0                # |sigma| band of the reaching time; 0 = the law's phi
    log_every = 1                      # MCAP: keep every n-th sample
    log_epoch_utc = "2026-01-01T00:00:00Z"   # MCAP: ISO-8601 time of t = 0 with Z or an offset
                                       # (+02:00: that exact instant, kept in UTC), quoted or not;
                                       # a fixed default: the same config gives the same bytes; 1970 .. 2261

    [[simulation.course]]              # piecewise-constant heading command (ascending times)
    time_s = 5.0
    heading_deg = 30.0

    [simulation.disturbance]
    kind = "none"                      # none | constant | step | sinusoid
    sway_force_N = 0.0                 # magnitude (sinusoid: amplitude)
    yaw_moment_Nm = 0.0
    start_s = 0.0                      # step onset
    period_s = 20.0                    # sinusoid period
    phase_deg = 0.0                    # sinusoid phase
"""

from __future__ import annotations

import dataclasses
import math
from pathlib import Path

from auvcli.config.epoch import read_epoch
from auvcli.config.reader import Table
from auvcli.logs.epoch import DEFAULT_LOG_EPOCH_UTC, epoch_ns
from auvcli.simulate.profiles import DISTURBANCE_KINDS, CourseProfile, DisturbanceProfile


@dataclasses.dataclass(frozen=True)
class SimulationSection:
    """The ``[simulation]`` section (SI inside; keys in the module docstring)."""

    duration: float = 200.0
    dt: float = 0.05
    switching: str = "tanh"
    initial_heading: float = 0.0
    course: CourseProfile = dataclasses.field(default_factory=CourseProfile)
    disturbance: DisturbanceProfile = dataclasses.field(default_factory=DisturbanceProfile)
    current_ned: tuple[float, float, float] = (0.0, 0.0, 0.0)
    actuator_lag: bool = False
    rudder_saturation: bool = True
    settling_band: float = math.radians(0.5)
    reaching_band: float | None = None
    log_every: int = 1
    sway_reference: str = "water"
    log_epoch_utc: str = DEFAULT_LOG_EPOCH_UTC

    @property
    def epoch_ns(self) -> int:
        """``log_epoch_utc`` (time of t = 0 in the MCAP logs) in integer ns since 1970."""
        return epoch_ns(self.log_epoch_utc)


def read_simulation(t: Table, base: Path) -> SimulationSection:
    """Read and validate ``[simulation]`` (defaults for an empty table)."""
    d = SimulationSection()
    duration = t.number("duration_s", d.duration, gt=0.0, le=1e5)
    dt = t.number("dt_s", d.dt, gt=0.0, le=1.0)
    if dt > duration:
        raise t.error("dt_s", f"value {dt:g} larger than duration_s = {duration:g}")
    switching = t.string("switching", d.switching, choices=("tanh", "sign"))
    psi0 = math.radians(t.number("initial_heading_deg", 0.0, ge=-360.0, le=360.0))
    entries = []
    if t.has("course"):
        for ct in t.tables("course"):
            entries.append((ct.number("time_s", required=True, ge=0.0, le=duration),
                            ct.number("heading_deg", required=True, ge=-360.0, le=360.0)))
            ct.finish()
        for i in range(1, len(entries)):
            if entries[i][0] < entries[i - 1][0]:
                raise t.error(f"course[{i}].time_s", f"value {entries[i][0]:g} before the previous entry's "
                                                     f"{entries[i - 1][0]:g}: times must be ascending")
        course = CourseProfile.from_degrees(entries)
    else:
        t.tables("course")
        course = d.course
    dt_ = t.table("disturbance")
    kind = dt_.string("kind", "none", choices=DISTURBANCE_KINDS)
    dist = DisturbanceProfile(
        kind=kind,
        sway_force_N=dt_.number("sway_force_N", 0.0, ge=-1e4, le=1e4),
        yaw_moment_Nm=dt_.number("yaw_moment_Nm", 0.0, ge=-1e4, le=1e4),
        start_s=dt_.number("start_s", 0.0, ge=0.0),
        period_s=dt_.number("period_s", 20.0, gt=0.0),
        phase_rad=math.radians(dt_.number("phase_deg", 0.0, ge=-360.0, le=360.0)),
    )
    dt_.finish()
    cur = t.numbers("current_ned_mps", [0.0, 0.0, 0.0], length=3)
    if any(abs(c) > 5.0 for c in cur):
        raise t.error("current_ned_mps", f"value {list(cur)} outside the allowed range |c| <= 5 m/s")
    lag = t.boolean("actuator_lag", d.actuator_lag)
    sat = t.boolean("rudder_saturation", d.rudder_saturation)
    band = math.radians(t.number("settling_band_deg", 0.5, gt=0.0, le=90.0))
    rband = t.number("reaching_band", 0.0, ge=0.0, le=10.0)
    log_every = t.integer("log_every", 1, ge=1, le=100000)
    sway_ref = t.string("sway_reference", d.sway_reference, choices=("water", "ground"))
    epoch = read_epoch(t, d.log_epoch_utc)
    t.finish()
    return SimulationSection(duration, dt, switching, psi0, course, dist, tuple(cur), lag, sat, band,
                             rband if rband > 0 else None, log_every, sway_ref, log_epoch_utc=epoch)
