"""The path-following study: B waypoint missions flown by the sliding-mode and the PID autopilots.

:func:`run_follow` builds, for each law, ONE closed loop of the engine
(:func:`auvcli.simulate.loop.run`) over all missions (leading batch axis B; no per-mission
Python loop in the time loop):

    LOS / ALOS guidance (psi_d, theta_d, z_d)            auvcli.guidance.los.LosReferenceBlock
      -> reference filter (psi_d, theta_d, los.path_pitch smoothed at waypoint switches; [mission.autopilot]
         reference_filter, auvcli.simulate.blocks.ref_filter.RefFilter)
      -> yaw channel on the rudder (water-relative sway: the current at t)
      -> depth channel on the stern plane
      -> actuator (both fins clipped at +-fin_limit, with the vehicle's fin lag and rate limit unless
         actuator_lag = false; propeller held at the cruise trim)
      -> 6-DOF plant in the mission's current (constant, or the Gauss-Markov series at the
         RK4 stage times)
      -> observers: a full-rate probe (cross/vertical-track error, fins, leg) and a decimated
         recorder (plots, MCAP)

Laws (both designed on the linear models at the mission's cruise trim, from
:class:`auvcli.mission.spec.AutopilotSpec`, not the paper's heading spec):

``smc``
    the coupled autopilot of :func:`auvcli.autopilot.build.coupled_channels`: yaw sliding-mode
    law on [v, r, psi] tracking psi_d (tanh boundary layer) and depth sliding-mode law on the
    reduced diving plane [q, theta, z] tracking z_d, its theta error taken from the pitch the leg
    needs, pi_v + alpha_hat (``los.path_pitch``: the elevation plus ALOS's vertical crab-angle
    estimate; ``depth_pitch_feedforward``, default on; off: from level trim);
``ismc``, ``sta``
    the same channels with the integral sliding-mode or super-twisting law
    (:mod:`auvcli.control.laws`; parameters ``[mission.autopilot]`` ``<plane>_integral_pole``,
    ``<plane>_disturbance_rate_bound_radps``, ``sta_k1_factor``, ``sta_k2_margin``);
``pid``
    heading PID on [v, r, psi] (pole placement with an integrator, :func:`auvcli.control.pid.heading_pid`)
    and pitch PID on [q, theta] tracking the guidance's theta_d — the vertical LOS law
    theta_d = pi_v + alpha_hat + atan(z_e / Delta_v) is the depth outer loop; both integrators
    have conditional-integration anti-windup at the fin limits.

With sensors (the default), the boundary layer phi of each ``smc`` / ``ismc`` plane is chosen by
``[mission.autopilot] boundary_layer`` (:mod:`auvcli.mission.boundary`; ``balance``: max(<plane>_phi,
eta / slowest surface pole, 3 sigma of the filtered measurement noise in sigma), recorded in the run's
``designs`` and printed by ``follow``); on the true signals (``--ideal-sensors``) it is ``<plane>_phi``.

The current is generated once per mission (its own seed, child 0 of ``SeedSequence(seed)``),
so the same mission spec gets the same current in every law, batch and position.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Sequence

import numpy as np

from auvcli.autopilot.build import coupled_channels
from auvcli.control import laws as control_laws
from auvcli.control.design_stage import design_on
from auvcli.control.pace import pace_autopilot
from auvcli.control.pid import heading_pid, pitch_pid
from auvcli.control.spec import NUMERIC, DesignSpec, EtaRule
from auvcli.errors import InfeasibleError, UsageError
from auvcli.guidance.los import LosGuidance, LosReferenceBlock, TrueTrackErrors, arrivals_from_legs
from auvcli.linearize import numeric
from auvcli.mission.current import CurrentSeries, current_series
from auvcli.mission.fins import fin_dynamics, follow_loop_record, reference_filters
from auvcli.mission.metrics import MissionEnd, MissionTrace, mission_metrics
from auvcli.mission.result import FollowResult, _samples_to
from auvcli.mission.spec import AutopilotSpec, MissionSpec
from auvcli.simulate.blocks import Actuator, Recorder, SixDofPlant, state_feedback
from auvcli.simulate.blocks.control import body_current
from auvcli.simulate.blocks.observe import FullRateProbe
from auvcli.simulate.blocks.sensors import SensorsSpec, navigation_sensors
from auvcli.simulate.blocks.user_law import with_user_law
from auvcli.simulate.law_channels import law_channel
from auvcli.simulate.loop import ClosedLoop, run
from auvcli.trim import trim
from auvcli.vehicle.dynamics import STATE_NAMES
from auvcli.vehicle.models import compile_model
from auvcli.vehicle.params import VehicleParams

#: Autopilots flown by :func:`run_follow` (the registry :data:`auvcli.control.laws.LAWS`).
LAWS: tuple[str, ...] = control_laws.LAWS
#: Laws flown when none are named (``follow``'s default ``--laws smc,pid``).
DEFAULT_LAWS: tuple[str, ...] = ("smc", "pid")
FIN_NAMES: tuple[str, ...] = ("rudder", "stern_plane")


#: Full-rate probe of what the mission metrics need: output ``"probe"`` with ``cross_track``,
#: ``vertical_track`` (of the TRUE position, :class:`~auvcli.guidance.los.TrueTrackErrors`; the guidance's own
#: ``los.cross_track`` is the measured one), ``leg`` (n_steps + 1, B) and ``fins`` (n_steps + 1, B, 2)
#: (applied rudder and stern plane). A generic engine block, so the compiled loop flies it.
MISSION_PROBE = FullRateProbe((("cross_track", "track.cross_track"), ("vertical_track", "track.vertical_track"),
                               ("leg", "los.leg")), (0, 1), "fins", "probe")


def _check_batch(missions: Sequence[MissionSpec]) -> AutopilotSpec:
    if not missions:
        raise UsageError("missions: need at least one mission")
    ap = missions[0].autopilot
    if any(m.autopilot != ap for m in missions):
        raise UsageError("missions of one batch must share [mission.autopilot]")
    if len({m.current.sample_dt for m in missions}) > 1:
        raise UsageError("missions of one batch must share [mission.current] sample_dt_s")
    return ap


def cruise_speed(params: VehicleParams, mission: MissionSpec) -> float:
    """Cruise speed of a mission: ``speed``, or the trim speed whose propeller is ``propeller``.

    Parameters
    ----------
    params : VehicleParams
    mission : MissionSpec

    Returns
    -------
    float
        m/s.
    """
    if mission.speed is not None:
        return float(mission.speed)
    grid = np.linspace(0.2, 3.0, 57)
    tp = trim(params, grid, require_feasible=False)
    ok = tp.feasible
    prop = tp.inputs[ok, 2]
    if not ok.any() or not prop.min() <= mission.propeller <= prop.max():
        rpm = 60 / (2 * np.pi)
        span = (f"{prop.min() * rpm:.0f} .. {prop.max() * rpm:.0f} rpm ({grid[ok].min():g} .. {grid[ok].max():g} m/s)"
                if ok.any() else "none")
        raise InfeasibleError(f"propeller_rpm: value {mission.propeller * rpm:g} rpm outside the vehicle's trimmable "
                              f"range: {span}")
    return float(np.interp(mission.propeller, prop, grid[ok]))


def mission_currents(missions: Sequence[MissionSpec], duration: float) -> CurrentSeries:
    """The current of every mission (each from its own seed, stream 0) on one grid.

    Parameters
    ----------
    missions : sequence of MissionSpec
    duration : float
        s.

    Returns
    -------
    CurrentSeries
        B = len(missions).
    """
    parts = [current_series(m.current, duration, 1) for m in missions]
    cat = {k: np.concatenate([getattr(p, k) for p in parts], axis=1) for k in ("ned", "speed", "direction",
                                                                                  "vertical")}
    return CurrentSeries(parts[0].dt, cat["ned"], cat["speed"], cat["direction"], cat["vertical"])


def _layer(ap: AutopilotSpec, plane: str, spec: DesignSpec, linear, tp, law: str, variances: dict, lag: float):
    """The plane's design spec with phi by ``ap.boundary_layer`` (:mod:`auvcli.mission.boundary`) for ``law``."""
    from auvcli.mission.boundary import boundary_layer

    tuning = ap.yaw_laws if plane == "yaw" else ap.depth_laws
    rule = ap.boundary_layer if variances.get("measured") else "fixed"  # true signals: the configured phi
    pre = control_laws.design_law(law, linear, tp, spec, tuning).design.law
    poles = tuple(pre.poles) if law == "ismc" else tuple(spec.poles)  # ismc: with the integral pole it placed
    bl = boundary_layer(rule, spec.phi, float(pre.eta[0]), poles, pre.S[0], pre.states, variances, lag)
    return dataclasses.replace(spec, phi=bl.phi), bl


def planes_of(laws: Sequence[str]) -> tuple[str, ...]:
    """The laws the planes fly (``"sta/ismc"``: ``sta`` and ``ismc``), each once, in order."""
    return tuple(dict.fromkeys(p for x in laws for p in x.split("/")))


def _designs(params: VehicleParams, speeds: np.ndarray, ap: AutopilotSpec, laws: Sequence[str] = ("smc",),
             sensors: SensorsSpec | None = None):
    from auvcli.mission.boundary import measured_variances

    cm = compile_model(params)
    tp = trim(params, speeds, model=cm, alone=True)  # each mission's trim from its own speed, in any batch
    lm = numeric(params, tp, model=cm, alone=True)
    ap = pace_autopilot(ap, lm)[0]  # poles never slower than the vehicle's own modes (auvcli.control.pace)
    yaw_spec = DesignSpec(tuple(ap.yaw_poles), EtaRule("constant", ap.yaw_eta), ap.yaw_phi, 0.0, NUMERIC, "yaw",
                          "[mission.autopilot]")
    dep_spec = DesignSpec(tuple(ap.depth_poles), EtaRule("constant", ap.depth_eta), ap.depth_phi, 0.0, NUMERIC,
                          "dive-reduced", "[mission.autopilot]")
    var = {**measured_variances(sensors, float(ap.dt)), "measured": sensors is not None and sensors.enabled}
    lag = ((sensors.filter_rate_tau if sensors is not None and sensors.enabled and sensors.filter else 0.0)
           + (float(ap.fin_time_constant if ap.fin_time_constant is not None else params.fin_time_constant)
              if ap.actuator_lag else 0.0))
    planes = {"yaw": (lm.yaw(), yaw_spec), "depth": (lm.dive_reduced(), dep_spec)}
    layers: dict = {}
    specs: dict = {}
    laws = planes_of(laws)  # the laws of the planes (a pair "sta/ismc" designs both)
    for law in [x for x in laws if x in ("smc", "ismc")]:
        for plane, (lin, sp) in planes.items():
            specs[law, plane], layers[law, plane] = _layer(ap, plane, sp, lin, tp, law, var, lag)
    yaw = design_on(lm.yaw(), tp, specs.get(("smc", "yaw"), yaw_spec))
    dep = design_on(lm.dive_reduced(), tp, specs.get(("smc", "depth"), dep_spec))
    hp = heading_pid(lm, ap.heading_pid_poles)
    pp = pitch_pid(lm, ap.pitch_pid_poles)
    sliding = {law: (control_laws.design_law(law, lm.yaw(), tp, specs.get((law, "yaw"), yaw_spec), ap.yaw_laws),
                     control_laws.design_law(law, lm.dive_reduced(), tp, specs.get((law, "depth"), dep_spec),
                                             ap.depth_laws))
               for law in laws if law in control_laws.SLIDING and law != "smc"}
    return cm, tp, yaw, dep, hp, pp, sliding, layers


def _channels(law: str, B: int, params, tp, designs: tuple, fin: float, series, ff: bool) -> tuple:
    yaw, dep, hp, pp, sliding = designs[:5]
    v_trim = tp.state[:, 1]
    d_r, d_s = tp.inputs[:, 0], tp.inputs[:, 1]
    zeros = np.zeros(B)
    if all(p in control_laws.SLIDING for p in law.split("/")):
        # the coupled yaw + depth sliding-mode autopilot of auvcli.autopilot (issue 14), with the
        # yaw channel's water-relative sway taken from the time-varying current; ismc / sta wrap
        # its channels (auvcli.control.laws); "yaw/depth" (sta/ismc): one law per plane
        y, d = (law.split("/") * 2)[:2]
        ly, ld = sliding.get(y), sliding.get(d)
        yl = yaw.law if ly is None else ly[0].plane_law()
        dl = dep.law if ld is None else ld[1].plane_law()
        ych, dch = coupled_channels(params, tp, yl, dl, switching="tanh", water_relative=True)
        if ff:  # theta tracks pi_v + alpha_hat (pitch feed-forward), z tracks z_d
            dch = dataclasses.replace(dch, tracks=tuple({"theta": "los.path_pitch", "z": "z_d"}.get(s)
                                                        for s in dch.states))
        ych = dataclasses.replace(ych, current_series=series)
        return (ych if ly is None else law_channel(ly[0], ych, fin_limit=fin),
                dch if ld is None else law_channel(ld[1], dch, fin_limit=fin))
    ych = state_feedback(("v", "r", "psi"), hp.K, d_r, np.stack([v_trim, zeros, zeros], -1), hp.ki, slot=0,
                         water_relative=True, name="yaw", current_series=series, u_lower=-fin, u_upper=fin)
    dch = state_feedback(("q", "theta"), pp.K, d_s, np.stack([zeros, zeros], -1), pp.ki, slot=1,
                         tracks=(None, "theta_d"), name="depth", u_lower=-fin, u_upper=fin)
    return ych, dch


@dataclasses.dataclass(frozen=True)
class FollowLoops:
    """The closed loops :func:`run_follow` flies (one per law) and what it needs around them.

    Attributes
    ----------
    loops : dict of str -> ClosedLoop
        One loop per law, over all B missions.
    x0 : ndarray, (B, 12)
        Initial state (cruise trim relative to the water, on the first waypoint plus the offset).
    dt : float
        Step, s.
    n_steps : int
    guidance : LosGuidance
    current : CurrentSeries
        The missions' current (the plant's when it varies in time).
    designs : tuple
        ``(yaw, depth, heading_pid, pitch_pid, sliding)`` designs at the missions' cruise speeds
        (``sliding``: law name -> (yaw, depth) :class:`~auvcli.control.laws.LawDesign` of ismc / sta).
    """

    loops: dict
    x0: np.ndarray
    dt: float
    n_steps: int
    guidance: LosGuidance
    current: CurrentSeries
    designs: tuple
    flown_by: dict = dataclasses.field(default_factory=dict)  # a user law's name -> its backend


def follow_loops(params: VehicleParams, missions: Sequence[MissionSpec], *, laws: Sequence[str] = DEFAULT_LAWS,
                 offset: np.ndarray | None = None, heading_offset: float = 0.0,
                 backend: str = "auto", sensors: SensorsSpec | None = None, users: dict | None = None) -> FollowLoops:
    """Build the closed loop of each law over B missions (what :func:`run_follow` flies).

    Parameters
    ----------
    params : VehicleParams
    missions : sequence of MissionSpec
    laws : sequence of str
    offset : ndarray (3,) or (B, 3), optional
    heading_offset : float
    backend : {"auto", "numpy", "numba"}
        See :func:`run_follow`.
    sensors, users : optional
        See :func:`run_follow`.

    Returns
    -------
    FollowLoops

    Raises
    ------
    UsageError, InfeasibleError
        As :func:`run_follow`.
    """
    missions = tuple(missions)
    ap = _check_batch(missions)
    laws, users = control_laws.expand(laws), users or {}
    bad = [x for x in laws if x not in (*LAWS, *users) and not all(p in control_laws.SLIDING for p in x.split("/"))]
    if bad or not laws:
        raise UsageError(f"laws: value {bad[0] if bad else '[]'!r} not allowed: choose from {', '.join(LAWS)}")
    B = len(missions)
    dt = float(ap.dt)
    duration = max(m.duration_limit for m in missions)
    n_steps = int(np.ceil(duration / dt - 1e-9))
    every = max(1, int(round(ap.record_every / dt)))
    speeds = np.array([cruise_speed(params, m) for m in missions])
    known = [x for x in laws if x not in users] + ["smc"] * bool(users)  # a user's law: smc on its other plane
    cm, tp, yaw, dep, hp, pp, sliding, layers = _designs(params, speeds, ap, known, sensors)
    u_hold = tp.inputs.copy()
    for b, m in enumerate(missions):
        if m.propeller is not None:
            u_hold[b, 2] = m.propeller
    fin = float(params.fin_limit)
    law_guid = LosGuidance.from_specs(missions)
    x0 = tp.state.copy()
    x0[:, 6:9] = law_guid.waypoints[:, 0, :]
    if offset is not None:
        x0[:, 6:9] += np.broadcast_to(np.asarray(offset, float), (B, 3))
    x0[:, 11] = law_guid.leg_azimuth[:, 0] + heading_offset
    gm = any(m.current.kind == "gauss-markov" for m in missions)
    cur = mission_currents(missions, duration + dt)
    c0 = cur(0.0)
    for ax in range(3):  # start at the cruise trim relative to the water (no initial transient)
        x0[:, ax] += body_current(x0, c0, ax)
    series = cur if gm else None
    const = None if gm else cur.ned[0]
    act = Actuator.fins(B, fin, **fin_dynamics(params, ap))
    sensed = navigation_sensors(sensors, [m.current.seed for m in missions]) if sensors is not None else ()
    loops, flown = {}, {}
    for law in laws:  # a user's law flies its plane, the smc law the other
        ych, dch = _channels("smc" if law in users else law, B, params, tp, (yaw, dep, hp, pp, sliding), fin, series,
                             ap.depth_pitch_feedforward)
        plant = SixDofPlant(cm, const, None, backend, STATE_NAMES, series)
        loops[law] = ClosedLoop(plant, (LosReferenceBlock(law_guid), *reference_filters(ap)), (ych, dch), act,
                                (TrueTrackErrors(law_guid), MISSION_PROBE, Recorder(every)), u_hold,
                                tuple(f"{law} mission {b}: {m.guidance.kind}, current seed {m.current.seed}"
                                      for b, m in enumerate(missions)), sensors=sensed)
        if law in users:
            loops[law], flown[law] = with_user_law(loops[law], users[law])
    return FollowLoops(loops, x0, dt, n_steps, law_guid, cur, (yaw, dep, hp, pp, sliding, layers), flown)


def run_follow(params: VehicleParams, missions: Sequence[MissionSpec], *, laws: Sequence[str] = DEFAULT_LAWS,
               offset: np.ndarray | None = None, heading_offset: float = 0.0, backend: str = "auto",
               on_divergence: str = "flag", sensors: SensorsSpec | None = None, users: dict | None = None
               ) -> FollowResult:
    """Fly B missions with each law (one engine call per law over all missions).

    Parameters
    ----------
    params : VehicleParams
        Vehicle (single set).
    missions : sequence of MissionSpec
        B missions sharing ``autopilot`` and the current's ``sample_dt``.
    laws : sequence of str
        Subset of :data:`LAWS` (``"all"``: every one).
    offset : ndarray (3,) or (B, 3), optional
        Initial position relative to the first waypoint, NED m (default: on it).
    heading_offset : float
        Initial heading relative to the first leg's azimuth, rad. The vehicle starts at the
        cruise trim relative to the water (body velocity = trim + the current at t = 0).
    backend : {"auto", "numpy", "numba"}
        Plant derivative backend of the NumPy loop (the engine flies the compiled loop when
        numba is installed, unless ``numpy`` is asked for).
    on_divergence : {"flag", "raise"}
        See :func:`auvcli.simulate.loop.run`.
    sensors : SensorsSpec, optional
        The navigation sensors the guidance and the autopilots read (each mission's noise from its
        current seed, the same for every law); None: the true state and current (the CLI passes the
        config's ``[sensors]``, on by default).
    users : dict, optional
        Law name in ``laws`` -> :class:`~auvcli.control.user_laws.UserLaw` (a user's law on its plane).

    Returns
    -------
    FollowResult

    Raises
    ------
    UsageError
        Unknown law, or missions that cannot share a batch.
    InfeasibleError
        No trim at a cruise speed, or a design that cannot be placed.
    """
    missions = tuple(missions)
    laws = control_laws.expand(laws)
    fl = follow_loops(params, missions, laws=laws, offset=offset, heading_offset=heading_offset, backend=backend,
                      sensors=sensors, users=users)
    B = len(missions)
    dt = fl.dt
    law_guid, cur = fl.guidance, fl.current
    yaw, dep, hp, pp, sliding, layers = fl.designs
    outs, x_end, diverged = [], [], []
    backend_name = ""
    for law in laws:
        res = run(fl.loops[law], fl.x0, dt=dt, n_steps=fl.n_steps, on_divergence=on_divergence)
        backend_name = res.backend
        outs.append(res.outputs)
        x_end.append(res.x)
        diverged.append(res.diverged_time)
    L = len(laws)
    probe = {k: np.concatenate([o["probe"][k] for o in outs], axis=1) for k in ("cross_track", "vertical_track", "leg")}
    fins = np.concatenate([o["probe"]["fins"] for o in outs], axis=1)
    t_full = np.arange(probe["leg"].shape[0]) * dt
    n_wp = np.tile(law_guid.n_waypoints, L)
    arrival = arrivals_from_legs(t_full, probe["leg"], law_guid.waypoints.shape[1])
    transient = np.tile([m.transient for m in missions], L)
    tr = [o["trace"] for o in outs]
    t_rec = tr[0]["t"]
    x_rec = np.concatenate([x["x"] for x in tr], axis=1)
    trace = MissionTrace(t_full, probe["cross_track"], probe["vertical_track"], fins, arrival, n_wp, FIN_NAMES,
                         float(params.fin_limit))
    ended = MissionEnd(probe["leg"], np.concatenate(x_end)[:, 6:9], np.tile(law_guid.waypoints, (L, 1, 1)))
    met = mission_metrics(trace, float(transient[0]), ended=ended, depth_t=t_rec, depth=x_rec[:, :, 8],
                          diverged_time=np.concatenate(diverged))
    keys = [k for k in tr[0] if k in ("psi_d", "theta_d", "z_d") or k.startswith(("los.", "track.", "yaw.", "depth."))]
    refs = {k: np.concatenate([x[k] for x in tr], axis=1) for k in keys}
    # one time loop flies every run to the duration limit; the trace is kept up to the last finish
    # (the first recorded sample at or after it), the rest is the flight along the extension
    n_keep = _samples_to(t_rec, np.where(met.finished, met.finish_time, t_full[-1]).max())
    t_rec, x_rec = t_rec[:n_keep], x_rec[:n_keep]
    refs = {k: v[:n_keep] for k, v in refs.items()}
    act_rec = np.concatenate([x["act"] for x in tr], axis=1)[:n_keep]
    cur_rec = np.stack([cur(t) for t in t_rec]) if len(t_rec) else np.zeros((0, B, 3))
    planes = {"smc": {"yaw": yaw.law.record(0), "depth": dep.law.record(0)}}
    for law, (yd, dd) in sliding.items():
        planes[law] = {"yaw": yd.record(0), "depth": dd.record(0)}
    for (law, plane), bl in layers.items():  # the boundary layer's rule and its terms
        planes[law][plane]["boundary_layer"] = bl.record()
    designs = {}
    for law in laws:  # a pair "sta/ismc": the yaw plane of sta, the depth plane of ismc
        if all(p in planes for p in law.split("/")):
            y, d = (law.split("/") * 2)[:2]
            designs[law] = {"yaw": planes[y]["yaw"], "depth": planes[d]["depth"]}
    for law, flown in fl.flown_by.items():  # a user's law: its record and the loop that flew it
        u = users[law]
        designs[law] = {u.plane: {**u.record(), **dict(u.parameters), "backend": flown},
                        **{k: v for k, v in planes["smc"].items() if k != u.plane}}
    if "pid" in laws:
        designs["pid"] = {"heading": hp.pid(0), "heading_poles": [[p.real, p.imag] for p in hp.poles],
                          "pitch": pp.pid(0), "pitch_poles": [[p.real, p.imag] for p in pp.poles],
                          "pitch_reference": "guidance theta_d (vertical LOS = depth outer loop)"}
    return FollowResult(missions, tuple(laws), tuple(x for x in laws for _ in range(B)),
                        np.tile(np.arange(B), L), met, arrival, t_rec, x_rec, act_rec,
                        refs, np.tile(cur_rec, (1, L, 1)), dt, designs, backend_name, fl.n_steps * dt,
                        loop=follow_loop_record(params, missions[0].autopilot, sensors))
