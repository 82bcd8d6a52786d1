"""The ``[mission]`` config section (or a separate mission file): waypoints, guidance, current.

Layout (SI unless the unit is in the name)::

    [mission]
    waypoints = [[0, 0, 5], [600, 0, 5], [1200, 400, 20]]   # [north_m, east_m, down_m], >= 2
                                        # (|north_m|, |east_m| <= 1e6)
    acceptance_radius_m = 10.0          # sphere of acceptance: a waypoint is reached only inside it
    speed_mps = 1.5                     # cruise speed ... or propeller_rpm (exactly one required)
    duration_limit_s = 3600.0           # the run ends here even if the mission did not
    guidance = "alos"                   # los | alos
    lookahead_horizontal_m = 20.0       # Delta_h
    lookahead_vertical_m = 20.0         # Delta_v
    adaptation_gain_horizontal = 0.001  # ALOS gamma_h, 1/(m s)
    adaptation_gain_vertical = 0.001    # ALOS gamma_v, 1/(m s)
    crab_angle_limit_deg = 20.0         # ALOS projection bound M of the crab-angle estimates
    transient_s = 60.0                  # metrics skip the first transient_s
    max_depth_m = 100.0                 # deepest waypoint allowed
    log_epoch_utc = "2026-01-01T00:00:00Z"   # ISO-8601 time of t = 0 in the logs, with Z or an offset
                                        # (+02:00: that exact instant, kept in UTC), quoted or not

    [mission.current]
    kind = "gauss-markov"               # none | constant | gauss-markov (default: constant when
                                        # the table has keys, none when it is absent)
    speed_mps = 0.15                    # (mean) horizontal speed
    direction_deg = 45.0                # (mean) direction the current flows towards, from north
    vertical_mps = 0.0                  # (mean) vertical component, positive down
    # gauss-markov only: x' = -(x - mean)/T + noise * w, clamped to the limits after each step
    seed = 1
    sample_dt_s = 1.0                   # grid of the random walk (interpolated in between)
    speed_time_constant_s = 300.0
    speed_noise = 0.002                 # m/s per sqrt(s); stationary std = noise sqrt(T/2)
    speed_limits_mps = [0.05, 0.25]
    direction_time_constant_s = 600.0
    direction_noise_deg = 0.3           # deg per sqrt(s)
    direction_limits_deg = [0.0, 90.0]
    vertical_time_constant_s = 300.0
    vertical_noise = 0.0                # m/s per sqrt(s)
    vertical_limits_mps = [-0.02, 0.02]

    [mission.autopilot]                 # the follow autopilots' own design (not the paper's)
    yaw_poles = [0.0, -0.41, -0.42]     # yaw SMC on [v, r, psi]: eigenvalues of A - bK, one at 0
    yaw_eta = 0.05                      # reaching-law gain (the paper's 0.004 turns too slowly for LOS)
    yaw_phi = 0.01                      # boundary layer of tanh(sigma / phi): a lower bound under ...
    boundary_layer = "balance"          # ... the rule max(phi, eta / slowest surface pole, 3 sigma_noise)
                                        # (auvcli.mission.boundary); "fixed": the <plane>_phi as given
    depth_poles = [0.0, -0.3, -0.35]    # depth SMC on the reduced diving plane [q, theta, z]
    depth_eta = 0.05
    depth_phi = 0.01
    depth_pitch_feedforward = true      # depth SMC: theta error from the leg's elevation (not level trim)
    heading_pid_poles = [-0.5, [-0.3, 0.2], [-0.3, -0.2], -0.05]   # [v, r, psi, integral]; [re, im]
    pitch_pid_poles = [-0.6, -0.4, -0.05]                          # [q, theta, integral]
    dt_s = 0.05                         # simulation step
    record_every_s = 1.0                # sampling of the plotted / logged trace
    actuator_lag = true                 # fins with the vehicle's lag and rate limit ([actuators] of the
                                        # vehicle file); false: the paper's ideal fins (saturation only)
    # fin_time_constant_s = 0.1         # overrides of the vehicle's fin lag ...
    # fin_rate_limit_deg_s = 30.0       # ... and rate limit (default: the vehicle file's)
    reference_filter = true             # smooth psi_d, theta_d (and the SMC's pitch feed-forward) at
                                        # waypoint switches: second-order model, rate/acceleration limits
    reference_natural_frequency_rad_s = 1.0   # omega_n, at most 0.5 / dt_s
    reference_damping = 1.0
    heading_rate_limit_deg_s = 10.0
    heading_accel_limit_deg_s2 = 30.0
    pitch_rate_limit_deg_s = 2.0
    pitch_accel_limit_deg_s2 = 1.0
    yaw_integral_pole = -0.17           # ismc: extra pole of [v, r, psi, integral of the heading error], 1/s
    depth_integral_pole = -0.1          # ismc: extra pole of [q, theta, z, integral of the depth error], 1/s
    yaw_disturbance_rate_bound_radps = 0.05    # sta: L_u, bound on the matched disturbance's rate (fin rad/s)
    depth_disturbance_rate_bound_radps = 0.05
    sta_k1_factor = 1.5                 # sta: k1 = factor * sqrt(L)
    sta_k2_margin = 1.5                 # sta: k2 = margin * (L + 2 L^2 / k1^2) (Moreno-Osorio, > 1)

Instead of the keys above, ``[mission]`` may name a separate mission file::

    [mission]
    file = "missions/example.toml"      # relative to the config file (else the shipped configs folder)

An absent ``[mission]`` reads as ``None``. :func:`load_mission` reads a separate mission file: a
TOML whose only top-level table is ``[mission]``, validated by the same reader. Every error is
one line naming the file and key. Which mission ``auvcli follow`` flies (:func:`resolve_mission`):

1. ``--mission FILE`` when given (relative to the working folder);
2. else the config's ``[mission]`` (its ``file``, or its keys);
3. else ``missions/example.toml`` next to the config file (the copy ``auvcli init`` writes),
   else the shipped example mission.
"""

from __future__ import annotations

import math
from pathlib import Path

from auvcli.config.epoch import read_epoch
from auvcli.config.reader import Table, check_number, load_toml
from auvcli.config.scenario import Config
from auvcli.control.laws import LawTuning
from auvcli.errors import ConfigError
from auvcli.mission.boundary import RULES
from auvcli.mission.spec import (
    CURRENT_KINDS,
    GUIDANCE_KINDS,
    AutopilotSpec,
    CurrentSpec,
    GaussMarkovSpec,
    GuidanceSpec,
    MissionSpec,
    ReferenceFilterSpec,
)

_GM_KEYS = ("seed", "sample_dt_s", "speed_time_constant_s", "speed_noise", "speed_limits_mps",
            "direction_time_constant_s", "direction_noise_deg", "direction_limits_deg",
            "vertical_time_constant_s", "vertical_noise", "vertical_limits_mps")
#: Largest |north| and |east| of a waypoint, m (1000 km: beyond any mission of duration_limit_s <= 1e6 s,
#: and far inside the floats the guidance, metrics and figures compute with).
MAX_DISTANCE_M = 1e6
#: rpm -> rad/s.
_RPM = 2.0 * math.pi / 60.0


def read_mission(t: Table, base: Path) -> MissionSpec | None:
    """Read and validate ``[mission]``; ``None`` when the table is empty (no mission).

    Parameters
    ----------
    t : Table
        The ``[mission]`` table.
    base : Path
        The config file's folder (``file`` is relative to it).

    Returns
    -------
    MissionSpec or None
    """
    if not t.data:
        t.finish()
        return None
    if t.has("file"):
        other = [k for k in t.data if k != "file"]
        if other:
            raise t.error(other[0], "not allowed next to 'file': put the mission's keys in the mission file "
                                    "or here, not both")
        from auvcli.resources import configs_dir

        path = t.path("file", base, fallback=configs_dir())
        t.finish()
        return load_mission(path)
    d = MissionSpec(waypoints=((0.0, 0.0, 0.0), (1.0, 0.0, 0.0)))
    max_depth = t.number("max_depth_m", d.max_depth, gt=0.0, le=11000.0)
    wps = _waypoints(t, max_depth)
    legs = [math.dist(a, b) for a, b in zip(wps[:-1], wps[1:], strict=True)]
    radius = t.number("acceptance_radius_m", d.acceptance_radius, gt=0.0, le=1e4)
    shortest = min(legs)
    if radius >= shortest:
        k = legs.index(shortest)
        raise t.error("acceptance_radius_m", f"value {radius:g} m not below the shortest leg ({shortest:g} m, "
                                             f"waypoints[{k}] -> waypoints[{k + 1}]): the circle must lie inside "
                                             "every leg")
    speed, prop = _cruise(t)
    duration = t.number("duration_limit_s", d.duration_limit, gt=0.0, le=1e6)
    g = GuidanceSpec()
    guidance = GuidanceSpec(
        kind=t.string("guidance", g.kind, choices=GUIDANCE_KINDS),
        lookahead_horizontal=t.number("lookahead_horizontal_m", g.lookahead_horizontal, gt=0.0, le=1e4),
        lookahead_vertical=t.number("lookahead_vertical_m", g.lookahead_vertical, gt=0.0, le=1e4),
        gain_horizontal=t.number("adaptation_gain_horizontal", g.gain_horizontal, ge=0.0, le=10.0),
        gain_vertical=t.number("adaptation_gain_vertical", g.gain_vertical, ge=0.0, le=10.0),
        crab_limit=math.radians(t.number("crab_angle_limit_deg", math.degrees(g.crab_limit), gt=0.0, lt=90.0)),
    )
    transient = t.number("transient_s", d.transient, ge=0.0)
    if transient >= duration:
        raise t.error("transient_s", f"value {transient:g} not below duration_limit_s = {duration:g}")
    epoch = read_epoch(t, d.log_epoch_utc)
    current = _current(t.table("current"))
    autopilot = _autopilot(t.table("autopilot"))
    t.finish()
    return MissionSpec(waypoints=wps, acceptance_radius=radius, speed=speed, propeller=prop,
                       duration_limit=duration, guidance=guidance, transient=transient, max_depth=max_depth,
                       log_epoch_utc=epoch, current=current, autopilot=autopilot)


def load_mission(path: str | Path) -> MissionSpec:
    """Read a separate mission file: a TOML whose only top-level table is ``[mission]``.

    Parameters
    ----------
    path : str or Path

    Returns
    -------
    MissionSpec

    Raises
    ------
    ConfigError
        On any syntax, key, type or range problem (one line, naming the file and key).
    """
    p = Path(path)
    root = Table(load_toml(p), str(p))
    if not root.has("mission"):
        raise root.error("mission", "missing required section [mission] in the mission file")
    spec = read_mission(root.table("mission", required=True), p.resolve().parent)
    if spec is None:
        raise root.error("mission", "empty section [mission]: expected at least 'waypoints'")
    root.finish()
    return spec


#: The mission flown when neither ``--mission`` nor the config's ``[mission]`` names one,
#: relative to the config file's folder (else the shipped configs folder).
DEFAULT_MISSION = "missions/example.toml"


def resolve_mission(config: Config, named: str | Path | None = None) -> tuple[MissionSpec, Path, str]:
    """The mission ``auvcli follow`` flies, the file it came from and why that file.

    Parameters
    ----------
    config : Config
        The loaded scenario config.
    named : path, optional
        ``--mission FILE`` (relative to the working folder).

    Returns
    -------
    tuple of (MissionSpec, Path, str)
        The mission, its file and how the file was chosen (for the stderr line).
    """
    from auvcli.resources import configs_dir, display_path, find_file

    if named is not None:
        return load_mission(named), Path(named), "named with --mission"
    shown = display_path(config.path)
    base = Path.cwd() if config.path is None else Path(config.path).resolve().parent
    raw = config.raw.get("mission")
    if isinstance(raw, dict) and raw:
        if "file" not in raw:
            return config.section("mission"), Path(config.path), f"the [mission] section of {shown}"
        path, _ = find_file(str(raw["file"]), base, configs_dir())
        return config.section("mission"), path, f"[mission] file of {shown}"
    path = find_file(DEFAULT_MISSION, base, configs_dir())[1][-1]  # the first that exists, used or refused
    shipped = path.resolve().is_relative_to(configs_dir().resolve())
    return load_mission(path), path, "the shipped example mission" if shipped else f"next to {shown}"


def _waypoints(t: Table, max_depth: float) -> tuple[tuple[float, float, float], ...]:
    raw = t._get("waypoints", None, True, "an array of [north_m, east_m, down_m] arrays")
    key = t.key("waypoints")
    if not isinstance(raw, list) or not all(isinstance(w, list) for w in raw):
        raise t.error("waypoints", f"expected an array of [north_m, east_m, down_m] arrays, got {raw!r:.60}")
    if len(raw) < 2:
        raise t.error("waypoints", f"expected at least two waypoints, got {len(raw)}")
    out = []
    for i, w in enumerate(raw):
        if len(w) != 3:
            raise ConfigError(t.file, f"{key}[{i}]", f"expected [north_m, east_m, down_m] (3 numbers), got {w!r:.60}")
        n, e, dn = (check_number(v, t.file, f"{key}[{i}][{j}]", ge=-MAX_DISTANCE_M, le=MAX_DISTANCE_M)
                    for j, v in enumerate(w))
        if dn < 0.0:
            raise ConfigError(t.file, f"{key}[{i}]", f"down = {dn:g} m is above the surface: depths must be >= 0")
        if dn > max_depth:
            raise ConfigError(t.file, f"{key}[{i}]", f"down = {dn:g} m deeper than max_depth_m = {max_depth:g}")
        p = (n, e, dn)
        if out and p == out[-1]:
            raise ConfigError(t.file, f"{key}[{i}]", f"repeats waypoints[{i - 1}] = {list(p)}: consecutive "
                                                     "waypoints must differ")
        out.append(p)
    return tuple(out)


def _cruise(t: Table) -> tuple[float | None, float | None]:
    has_speed, has_rpm = t.has("speed_mps"), t.has("propeller_rpm")
    if has_speed and has_rpm:
        raise t.error("propeller_rpm", "set either speed_mps or propeller_rpm, not both")
    if not (has_speed or has_rpm):
        raise t.error("speed_mps", "missing cruise: set exactly one of speed_mps (m/s) or propeller_rpm")
    if has_rpm:
        t.number("speed_mps", 0.0)  # mark as read (absent)
        return None, t.number("propeller_rpm", gt=0.0, le=5000.0) * _RPM
    return t.number("speed_mps", required=True, gt=0.0, le=10.0), None


def _gm(t: Table, name: str, unit_key: str, mean: float, noise_key: str, scale: float,
        limits_key: str, lo: float, hi: float) -> GaussMarkovSpec:
    tc = t.number(f"{name}_time_constant_s", 300.0, gt=0.0, le=1e7)
    noise = t.number(noise_key, 0.0, ge=0.0, le=1e3) * scale
    lim = t.numbers(limits_key, [lo, hi], length=2)
    lower, upper = lim[0] * scale, lim[1] * scale
    if not lower <= mean <= upper:
        raise t.error(limits_key, f"value {list(lim)} does not contain {unit_key} = {mean / scale:g}: "
                                  "expected [lower, upper] around the mean")
    return GaussMarkovSpec(mean, tc, noise, lower, upper)


def _smc_poles(t: Table, name: str, default: tuple[float, ...]) -> tuple[float, ...]:
    p = t.numbers(name, list(default), length=len(default), le=0.0)
    if sum(1 for v in p if v == 0.0) != 1 or len(set(p)) != len(p):
        raise t.error(name, f"value {list(p)} not allowed: exactly one pole at 0 (the sliding surface), the others "
                            "< 0 and distinct")
    return p


def _pid_poles(t: Table, name: str, default: tuple[complex, ...]) -> tuple[complex, ...]:
    raw = t._get(name, None, False)  # read even when absent: the key is one of the table's known keys
    if raw is None:
        return default
    if not isinstance(raw, list) or len(raw) != len(default):
        raise t.error(name, f"expected an array of {len(default)} poles (numbers or [re, im] pairs), got {raw!r:.60}")
    out = []
    for i, v in enumerate(raw):
        pair = v if isinstance(v, list) else [v, 0.0]
        if len(pair) != 2:
            raise ConfigError(t.file, f"{t.key(name)}[{i}]", f"expected a number or [re, im], got {v!r:.40}")
        re, im = (check_number(x, t.file, f"{t.key(name)}[{i}]") for x in pair)
        if re >= 0.0:
            raise ConfigError(t.file, f"{t.key(name)}[{i}]", f"real part {re:g} not allowed: poles must be < 0")
        out.append(complex(re, im))
    if sorted(out, key=lambda z: (z.real, z.imag)) != sorted((z.conjugate() for z in out),
                                                             key=lambda z: (z.real, z.imag)):
        raise t.error(name, "complex poles must come in conjugate pairs ([re, im] and [re, -im])")
    return tuple(out)


def _tuning(t: Table, plane: str, d: LawTuning) -> LawTuning:
    """The ismc / sta parameters of one plane (``<plane>_integral_pole``, ``<plane>_disturbance_rate_bound_radps``,
    the shared ``sta_k1_factor`` and ``sta_k2_margin``)."""
    return LawTuning(t.number(f"{plane}_integral_pole", d.integral_pole, ge=-10.0, lt=0.0),
                     t.number(f"{plane}_disturbance_rate_bound_radps", d.rate_bound, gt=0.0, le=10.0),
                     t.number("sta_k1_factor", d.k1_factor, gt=0.0, le=100.0),
                     t.number("sta_k2_margin", d.k2_margin, gt=1.0, le=100.0))


def _autopilot(t: Table) -> AutopilotSpec:
    """``[mission.autopilot]``: the follow autopilots' own design (keys in AutopilotSpec)."""
    d = AutopilotSpec()
    dt = t.number("dt_s", d.dt, gt=0.0, le=1.0)
    every = t.number("record_every_s", d.record_every, gt=0.0, le=3600.0)
    if every < dt:
        raise t.error("record_every_s", f"value {every:g} below dt_s = {dt:g}")
    out = AutopilotSpec(
        yaw_poles=_smc_poles(t, "yaw_poles", d.yaw_poles),
        yaw_eta=t.number("yaw_eta", d.yaw_eta, gt=0.0, le=10.0),
        yaw_phi=t.number("yaw_phi", d.yaw_phi, gt=0.0, le=10.0),
        depth_poles=_smc_poles(t, "depth_poles", d.depth_poles),
        depth_eta=t.number("depth_eta", d.depth_eta, gt=0.0, le=10.0),
        depth_phi=t.number("depth_phi", d.depth_phi, gt=0.0, le=10.0),
        depth_pitch_feedforward=t.boolean("depth_pitch_feedforward", d.depth_pitch_feedforward),
        heading_pid_poles=_pid_poles(t, "heading_pid_poles", d.heading_pid_poles),
        pitch_pid_poles=_pid_poles(t, "pitch_pid_poles", d.pitch_pid_poles),
        dt=dt, record_every=every, yaw_laws=_tuning(t, "yaw", d.yaw_laws),
        depth_laws=_tuning(t, "depth", d.depth_laws),
        boundary_layer=t.string("boundary_layer", d.boundary_layer, choices=RULES), **_fins(t, dt))
    t.finish()
    return out


def _fins(t: Table, dt: float) -> dict:
    """The fin dynamics and reference filter keys of ``[mission.autopilot]`` (AutopilotSpec fields)."""
    d, r = AutopilotSpec(), ReferenceFilterSpec()

    def deg(key: str, default: float, le: float) -> float:
        return math.radians(t.number(key, math.degrees(default), gt=0.0, le=le))

    tau = _optional(t, "fin_time_constant_s", ge=0.0, le=10.0)
    rate = _optional(t, "fin_rate_limit_deg_s", gt=0.0, le=1e4)
    rate = None if rate is None else math.radians(rate)
    filt = ReferenceFilterSpec(
        enabled=t.boolean("reference_filter", r.enabled),
        natural_frequency=t.number("reference_natural_frequency_rad_s", r.natural_frequency, gt=0.0, le=0.5 / dt),
        damping=t.number("reference_damping", r.damping, gt=0.0, le=10.0),
        heading_rate_limit=deg("heading_rate_limit_deg_s", r.heading_rate_limit, 1e3),
        heading_accel_limit=deg("heading_accel_limit_deg_s2", r.heading_accel_limit, 1e4),
        pitch_rate_limit=deg("pitch_rate_limit_deg_s", r.pitch_rate_limit, 1e3),
        pitch_accel_limit=deg("pitch_accel_limit_deg_s2", r.pitch_accel_limit, 1e4))
    return {"actuator_lag": t.boolean("actuator_lag", d.actuator_lag), "fin_time_constant": tau,
            "fin_rate_limit": rate, "reference_filter": filt}


def _optional(t: Table, name: str, **limits: float) -> float | None:
    """An optional number without a default: None when absent (read either way, so the key is one of
    the table's known keys in an unknown-key message)."""
    return t.number(name, **limits) if t.has(name) else t._get(name, None, False)


def _current(t: Table) -> CurrentSpec:
    kind = t.string("kind", "none" if not t.data else "constant", choices=CURRENT_KINDS)
    if kind == "none":
        t.finish()
        return CurrentSpec()
    speed = t.number("speed_mps", 0.0, ge=0.0, le=5.0)
    direction = math.radians(t.number("direction_deg", 0.0, ge=-360.0, le=360.0))
    vertical = t.number("vertical_mps", 0.0, ge=-1.0, le=1.0)
    if kind == "constant":
        extra = [k for k in _GM_KEYS if t.has(k)]
        if extra:
            raise t.error(extra[0], "allowed only with kind = \"gauss-markov\"")
        t.finish()
        return CurrentSpec("constant", GaussMarkovSpec(speed), GaussMarkovSpec(direction), GaussMarkovSpec(vertical))
    seed = t.integer("seed", 0, ge=0, le=2**63 - 1)
    sample_dt = t.number("sample_dt_s", 1.0, gt=0.0, le=3600.0)
    sp = _gm(t, "speed", "speed_mps", speed, "speed_noise", 1.0, "speed_limits_mps", 0.0, 5.0)
    if sp.lower < 0.0:
        raise t.error("speed_limits_mps", f"lower limit {sp.lower:g} below 0: a speed is >= 0 "
                                          "(the direction carries the sign)")
    di = _gm(t, "direction", "direction_deg", direction, "direction_noise_deg", math.pi / 180.0,
             "direction_limits_deg", -1e6, 1e6)
    ve = _gm(t, "vertical", "vertical_mps", vertical, "vertical_noise", 1.0, "vertical_limits_mps", -1.0, 1.0)
    t.finish()
    return CurrentSpec("gauss-markov", sp, di, ve, seed, sample_dt)
