"""The ``[autopilot]`` config section: manoeuvres of the coupled yaw + depth autopilot.

The designs come from ``[design]`` (yaw, rudder) and ``[design.dive]`` (depth, stern plane);
this section says what to fly (a separate section, not an extension of ``[simulation]``, so
the yaw-only ``simulate`` / ``sweep`` / ``montecarlo`` outputs cannot change). Layout (every
key optional; SI unless the unit is in the name; the values shown are the DEFAULTS)::

    [autopilot]
    speeds_mps = [0.75, 1.5]           # trim / design speeds flown by `auvcli autopilot` (distinct at 6 digits)
    duration_s = 300.0
    dt_s = 0.05
    switching = ["sign", "tanh"]       # laws flown, each once (both channels): sign | tanh (the paper's) | ismc | sta;
                                       # or "all"; your own: "FILE.py:Name" (relative to this file) or "module:Name"
    propeller = "trim"                 # trim (held) | commanded (propeller_rpm from propeller_time_s)
    propeller_rpm = 0.0                # commanded propeller speed (propeller = "commanded"), rpm
    propeller_time_s = 0.0
    initial_depth_m = 10.0             # z at t = 0 (NED, positive down)
    initial_heading_deg = 0.0
    min_depth_m = 0.0                  # shallowest allowed depth: never above the surface (z >= 0)
    max_depth_m = 100.0                # deepest allowed depth
    fin_saturation = true              # clip rudder and stern plane at the vehicle's fin limit
    actuator_lag = true                # fins with the vehicle's lag and rate limit ([actuators] of the
                                       # vehicle file); false: ideal fins (saturation only)
    depth_band_m = 0.1                 # settling band of depth ...
    heading_band_deg = 0.5             # ... and heading
    current_ned_mps = [0.0, 0.0, 0.0]  # current of the nominal runs
    study_currents_ned_mps = [[0.0, 0.2, 0.0], [0.0, 0.0, 0.02]]   # constant currents whose effect
                                       # the report shows (one "combined, current k" run each)

    feasibility_speeds_mps = [0.5, 0.6, 0.7, 0.75, 0.9, 1.0, 1.25, 1.5, 1.75, 1.85]   # feasibility scan

    [[autopilot.depth]]                # depth steps (ascending times); default: one 10 m step at 5 s
    time_s = 5.0
    depth_m = 20.0

    [[autopilot.course]]               # course steps; default: one 30 deg step at 5 s
    time_s = 5.0
    heading_deg = 30.0

Every depth (initial and steps) must lie in [min_depth_m, max_depth_m]; a depth above the
surface (< 0) or beyond the limit is refused (exit 2, one line naming the key).
"""

from __future__ import annotations

import contextlib
import math
from pathlib import Path

from auvcli.autopilot.spec import PROPELLER_MODES, DepthLimits, ManoeuvreSpec
from auvcli.config.reader import Table, check_number
from auvcli.control.user_laws import is_user_law
from auvcli.errors import UsageError

RPM_PER_RAD_S = 60.0 / (2.0 * math.pi)


#: The parsed section is the library's frozen manoeuvre spec.
AutopilotSection = ManoeuvreSpec


def _current(t: Table, key: str, default) -> tuple[float, float, float]:
    cur = t.numbers(key, list(default), length=3)
    if any(abs(c) > 5.0 for c in cur):
        raise t.error(key, f"value {list(cur)} outside the allowed range |c| <= 5 m/s")
    return tuple(float(c) for c in cur)  # type: ignore[return-value]


def _distinct_labels(t: Table, key: str, speeds) -> None:
    """Refuse two speeds that read the same at 6 significant digits (``%g``).

    The report names runs, JSON keys, legends and figure files by ``f"{u:g}"``: two speeds equal at
    that resolution (``0.75`` and ``0.7500000001``) would share one name.
    """
    seen: dict[str, float] = {}
    for s in speeds:
        label = f"{float(s):g}"
        if label in seen:
            raise t.error(key, f"values must be distinct at 6 significant digits (runs and files are named by "
                               f"speed), got {seen[label]!r} and {float(s)!r}")
        seen[label] = float(s)


#: What ``switching`` may name: the paper law's switching functions and the laws beyond it
#: (:mod:`auvcli.control.laws`; their parameters are the ``[design]`` keys).
AUTOPILOT_LAWS = ("tanh", "sign", "ismc", "sta")


def _user_law_path(spec: str, base: Path) -> str:
    """A user law's ``FILE.py:Name`` with FILE relative to the config's folder (``module:Name`` unchanged)."""
    where, _, name = spec.rpartition(":")
    if where.endswith(".py") and not Path(where).expanduser().is_absolute():
        path = Path(base) / where
        with contextlib.suppress(OSError, ValueError):  # shown relative to the working folder when inside it
            path = path.resolve().relative_to(Path.cwd().resolve())
        return f"{path}:{name}"
    return spec


def read_autopilot(t: Table, base: Path) -> ManoeuvreSpec:
    """Read and validate ``[autopilot]`` (defaults for an empty table)."""
    d = ManoeuvreSpec()
    speeds = t.numbers("speeds_mps", list(d.speeds), min_length=1)
    for i, s in enumerate(speeds):
        if not (math.isfinite(s) and s > 0):
            raise t.error(f"speeds_mps[{i}]", f"value {s:g} outside the allowed range > 0 (m/s)")
    _distinct_labels(t, "speeds_mps", speeds)
    duration = t.number("duration_s", d.duration, gt=0.0, le=1e5)
    dt = t.number("dt_s", d.dt, gt=0.0, le=1.0)
    if dt > duration:
        raise t.error("dt_s", f"value {dt:g} larger than duration_s = {duration:g}")
    if t.has("switching") and isinstance(t.data["switching"], str):
        one = t.string("switching", "tanh", choices=(*AUTOPILOT_LAWS, "all"))
        sw = AUTOPILOT_LAWS if one == "all" else (one,)  # "all": every law, as follow --laws all
    else:
        raw = t.data.get("switching", list(d.switching))
        t._get("switching", None, False)
        if isinstance(raw, list):  # a user's law (auvcli.control.user_laws): its file relative to this config
            raw = [_user_law_path(s, base) if isinstance(s, str) and is_user_law(s) else s for s in raw]
        if not isinstance(raw, list) or not raw or any(s not in AUTOPILOT_LAWS and not is_user_law(s) for s in raw):
            raise t.error("switching", f"value {raw!r} not allowed: {', '.join(AUTOPILOT_LAWS)}, or a list of them "
                          "(and your own laws, \"FILE.py:Name\" or \"module:Name\")")
        if len(set(raw)) != len(raw):
            raise t.error("switching", f"value {raw!r} not allowed: each of {', '.join(AUTOPILOT_LAWS)} at most once")
        sw = tuple(raw)
    prop = t.string("propeller", d.propeller, choices=PROPELLER_MODES)
    rpm = t.number("propeller_rpm", 0.0, ge=0.0, le=1e4)
    prop_t = t.number("propeller_time_s", 0.0, ge=0.0, le=duration)
    if prop == "commanded" and rpm <= 0:
        raise t.error("propeller_rpm", "must be > 0 rpm when propeller = \"commanded\"")
    try:
        limits = DepthLimits(t.number("min_depth_m", 0.0), t.number("max_depth_m", 100.0))
    except UsageError as exc:
        key = str(exc).split(":", 1)[0]
        raise t.error(key, str(exc).split(": ", 1)[1]) from None

    def depth(tab: Table, key: str, default: float | None) -> float:
        val = tab.number(key, default, required=default is None)
        try:
            return limits.check(val, key)
        except UsageError as exc:
            raise tab.error(key, str(exc).split(": ", 1)[1]) from None

    z0 = depth(t, "initial_depth_m", d.initial_depth)
    psi0 = math.radians(t.number("initial_heading_deg", 0.0, ge=-360.0, le=360.0))
    sat = t.boolean("fin_saturation", d.fin_saturation)
    lag = t.boolean("actuator_lag", d.actuator_lag)
    zband = t.number("depth_band_m", d.depth_band, gt=0.0, le=100.0)
    hband = math.radians(t.number("heading_band_deg", 0.5, gt=0.0, le=90.0))
    cur = _current(t, "current_ned_mps", d.current_ned)
    raw = t.data.get("study_currents_ned_mps", [list(c) for c in d.study_currents])
    t._get("study_currents_ned_mps", None, False)
    if not isinstance(raw, list) or not all(isinstance(c, list) and len(c) == 3 for c in raw) or len(raw) > 8:
        raise t.error("study_currents_ned_mps", f"expected up to 8 arrays of 3 numbers (NED m/s), got {raw!r}")
    scur = tuple(tuple(check_number(v, t.file, t.key(f"study_currents_ned_mps[{i}][{j}]"), ge=-5.0, le=5.0)
                       for j, v in enumerate(c)) for i, c in enumerate(raw))
    fspeeds = t.numbers("feasibility_speeds_mps", list(d.feasibility_speeds), min_length=1, gt=0.0, le=10.0)
    _distinct_labels(t, "feasibility_speeds_mps", fspeeds)
    zsteps = []
    if t.has("depth"):
        for zt in t.tables("depth"):
            zsteps.append((zt.number("time_s", required=True, ge=0.0, le=duration), depth(zt, "depth_m", None)))
            zt.finish()
    else:
        t.tables("depth")
        zsteps = list(d.depth_steps)
    csteps = []
    if t.has("course"):
        for ct in t.tables("course"):
            csteps.append((ct.number("time_s", required=True, ge=0.0, le=duration),
                           math.radians(ct.number("heading_deg", required=True, ge=-360.0, le=360.0))))
            ct.finish()
    else:
        t.tables("course")
        csteps = list(d.course_steps)
    for name, steps in (("depth", zsteps), ("course", csteps)):
        for i in range(1, len(steps)):
            if steps[i][0] < steps[i - 1][0]:
                raise t.error(f"{name}[{i}].time_s", f"value {steps[i][0]:g} before the previous entry's "
                                                     f"{steps[i - 1][0]:g}: times must be ascending")
    t.finish()
    return ManoeuvreSpec(tuple(float(s) for s in speeds), duration, dt, sw, prop, rpm / RPM_PER_RAD_S, prop_t,
                            z0, psi0, limits, sat, lag, zband, hband, cur, scur, tuple(zsteps), tuple(csteps),
                         tuple(float(u) for u in fspeeds))
