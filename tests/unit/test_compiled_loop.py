"""The compiled closed loop (auvcli.simulate.compiled) against the NumPy loop, the reference.

Both fly the same ClosedLoop blocks over the paper's manoeuvre (configs/paper.toml
[simulation]: 30 deg course step at 5 s, sinusoidal sway/yaw disturbance, 40 s at dt 0.01 s)
at 0.75 and 1.5 m/s with tanh and sign, on the same numba derivative kernel; the compiled loop
repeats the NumPy loop's operations in the same order, so they agree to rounding (only libm
vs NumPy's exp/sin/tanh may differ by an ulp): states and signals within 1e-12 of each
series' peak magnitude, metrics within 1e-12 relative (analytic: same arithmetic, no tolerance
to tune). The path-following loop of ``auvcli follow`` (LOS / ALOS guidance, a Gauss-Markov
current at the RK4 stage times, anti-windup, the full-rate probe) is checked the same way over
two short missions.
"""

from __future__ import annotations

import dataclasses
import types

import numpy as np
import pytest
from _close import series_close  # tests/unit/_close.py (pytest puts this folder on sys.path)
from _yaw import loop_of, yaw_runs

from auvcli.config.scenario import load_config
from auvcli.control.design_stage import design_at_speeds
from auvcli.simulate import loop as engine_loop
from auvcli.simulate.blocks import Actuator, ScheduledGains
from auvcli.simulate.scenario import DisturbanceProfile
from auvcli.vehicle.dynamics import compile_model
from auvcli.vehicle.plant import numba_available

pytestmark = pytest.mark.skipif(not numba_available(), reason="numba not installed")

RTOL = 1e-12
RUNS = [(0.75, "tanh"), (0.75, "sign"), (1.5, "tanh"), (1.5, "sign")]


@pytest.fixture(scope="module")
def setup():
    cfg = load_config(None)
    params = cfg.vehicle.load()
    sim = cfg.section("simulation")
    des = design_at_speeds(params, [0.75, 1.5], cfg.section("design").spec())
    return types.SimpleNamespace(cfg=cfg, params=params, sim=sim, des=des, model=compile_model(params))


def _batch(s, runs, **kw):
    speeds = [0.75, 1.5]
    opts = dict(course=s.sim.course, disturbance=s.sim.disturbance, current_ned=s.sim.current_ned,
                initial_heading=s.sim.initial_heading)
    opts.update(kw)
    return yaw_runs(s.params, s.des.trim, s.des.law, [w for _, w in runs],
                       index=[speeds.index(v) for v, _ in runs], **opts)


def _fly(cl, x0, dt, n_steps, **kw):
    ref = engine_loop.run(cl, x0, dt=dt, n_steps=n_steps, compiled=False, **kw)
    fast = engine_loop.run(cl, x0, dt=dt, n_steps=n_steps, **kw)
    assert fast.backend == "numba-compiled-loop"  # the compiled loop ran (not a silent fallback)
    return ref, fast


def _series_close(a, b, name):
    series_close(a, b, name, RTOL)


def _metrics_close(a: dict, b: dict):
    assert a.keys() == b.keys()
    for k in a:
        x, y = np.asarray(a[k], float), np.asarray(b[k], float)
        assert np.array_equal(np.isnan(x), np.isnan(y)) and np.array_equal(np.isinf(x), np.isinf(y)), k
        f = np.isfinite(x)
        np.testing.assert_allclose(y[f], x[f], rtol=RTOL, atol=0.0, err_msg=k)


def _compare(ref, fast):
    for name in ref.outputs:
        if name == "trace":
            assert list(ref.outputs[name]) == list(fast.outputs[name])  # same keys, same order
            for key in ref.outputs[name]:
                _series_close(ref.outputs[name][key], fast.outputs[name][key], key)
        else:
            _metrics_close(ref.outputs[name], fast.outputs[name])
    # the final state is the trace's last sample (checked above); here: the same returned array
    np.testing.assert_array_equal(fast.x, fast.outputs["trace"]["x"][-1])
    assert np.array_equal(np.isnan(ref.diverged_time), np.isnan(fast.diverged_time))


def _steps(sim):
    return int(round(sim.duration / sim.dt))


def test_paper_manoeuvre_sign_and_tanh_with_disturbance(setup):
    s = setup
    assert not s.sim.disturbance.kind == "none"  # regression: the paper scenario has a disturbance
    cl, x0 = loop_of(_batch(s, RUNS), model=s.model, trace_every=1)
    ref, fast = _fly(cl, x0, s.sim.dt, _steps(s.sim))
    _compare(ref, fast)
    # the runs are not trivial: the vehicle turned through the 30 deg step
    assert np.all(np.abs(ref.x[:, 11]) > np.radians(25))  # analytic: 30 deg command reached


def test_one_vehicle_lag_rate_limit_current(setup):
    s = setup
    b = _batch(s, [(1.5, "tanh")], current_ned=(0.2, -0.1, 0.0))
    cl, x0 = loop_of(b, model=s.model, actuator_lag=True, trace_every=5)
    act = cl.actuator.with_slot(0, rate=np.radians(10.0))  # rudder rate limit 10 deg/s with the lag
    cl = dataclasses.replace(cl, actuator=act)
    ref, fast = _fly(cl, x0, s.sim.dt, _steps(s.sim))
    _compare(ref, fast)
    assert ref.outputs["metrics"]["rudder_total_variation_rad"][0] > 0


def test_rate_limit_only_and_step_disturbance(setup):
    s = setup
    dist = DisturbanceProfile(kind="step", sway_force_N=20.0, yaw_moment_Nm=-15.0, start_s=12.0)
    cl, x0 = loop_of(_batch(s, RUNS, disturbance=dist), model=s.model, trace_every=4)
    cl = dataclasses.replace(cl, actuator=cl.actuator.with_slot(0, rate=np.radians(5.0)))
    ref, fast = _fly(cl, x0, s.sim.dt, _steps(s.sim))
    _compare(ref, fast)


def test_half_turn_course_step(setup):
    from auvcli.simulate.scenario import CourseProfile

    s = setup
    course = CourseProfile((5.0,), (np.pi,))  # 180 deg: the overshoot's unwrapped-error path
    cl, x0 = loop_of(_batch(s, RUNS[:2], course=course), model=s.model, trace_every=10)
    ref, fast = _fly(cl, x0, s.sim.dt, 2000)
    _compare(ref, fast)


def _overshoot_from_trace(t, psi, psi_d, t_c):
    """deg: the overshoot by its definition, from a heading trace: the first crossing of the command (a sign
    change of the wrapped error away from the +-180 deg seam) gives the turning direction; then the largest
    wrapped error beyond the command that way (0 if the heading never reaches it)."""
    e = np.remainder(psi[t >= t_c - 1e-12] - psi_d + np.pi, 2 * np.pi) - np.pi
    cross = np.flatnonzero((np.sign(e[1:]) != np.sign(e[:-1])) & (np.abs(e[1:] - e[:-1]) < np.pi))
    if e[0] == 0.0 or not len(cross):
        return 0.0
    way = np.sign(e[cross[0] + 1] - e[cross[0]])
    return float(np.degrees(max(0.0, np.max(way * e[cross[0] + 1:]))))


def test_half_turn_from_10_to_minus_170_deg(setup):
    from auvcli.simulate.scenario import CourseProfile

    s = setup
    course = CourseProfile((5.0,), (np.radians(-170.0),))  # a -180 deg step (issue 22, T22)
    cl, x0 = loop_of(_batch(s, RUNS, course=course, initial_heading=np.radians(10.0)), model=s.model,
                         trace_every=1)
    ref, fast = _fly(cl, x0, s.sim.dt, 4000)
    _compare(ref, fast)  # compiled == NumPy (the metrics to 1e-12)
    tr = ref.outputs["trace"]
    over = ref.outputs["metrics"]["overshoot_deg"]
    final = ref.outputs["metrics"]["heading_error_final_deg"]
    for i in range(len(RUNS)):
        want = _overshoot_from_trace(tr["t"], tr["x"][:, i, 11], np.radians(-170.0), 5.0)  # analytic (definition)
        assert over[i] == pytest.approx(want, abs=1e-9), (RUNS[i], over[i], want, final[i])
    # regression: in 200 s some runs are still far short of the command; none of them reports an overshoot
    short = np.abs(final) > 45.0
    assert short.any() and np.all(over[short] == 0.0), (final, over)


def test_scheduled_gains_with_propeller_ramp(setup):
    from auvcli.sweep.schedule import schedule_loop
    from auvcli.trim import trim

    s = setup
    speeds = [0.75, 1.0, 1.5]
    des = design_at_speeds(s.params, speeds, s.cfg.section("design").spec())
    tr = des.trim
    trim_state = np.zeros((3, 3))
    trim_state[:, 0] = tr.state[:, 1]
    sched = ScheduledGains.scheduled(des.law, tr.inputs[:, 0], trim_state)
    tp = trim(s.params, [0.8, 1.4])
    man = types.SimpleNamespace(course_times=(5.0, 20.0), course=(np.radians(30.0), 0.0), ramp_start=8.0,
                                ramp_duration=10.0)
    sim = dataclasses.replace(s.sim, actuator_lag=True, current_ned=(0.1, 0.1, 0.0))
    x0 = np.repeat(tp.state[:1], 2, axis=0)
    gains = ScheduledGains.concat([sched, ScheduledGains.fixed(des.law.index(1), tr.inputs[1:2, 0],
                                                               trim_state[1:2])])
    cl = schedule_loop(man, sim, gains, des.law.eta[[0, 1]], x0, np.repeat(tp.inputs[:1], 2, 0),
                       tp.inputs[0, 2], tp.inputs[1, 2], s.params, s.model, backend="auto")
    ref, fast = _fly(cl, x0, 0.01, 3000)
    _compare(ref, fast)
    gain = ref.outputs["trace"]["yaw.gain"][:, 0]
    assert gain.max() > gain.min()  # the scheduled run's gain changed with speed (not a fixed law)


def test_flagged_divergence_matches(setup):
    s = setup
    b = _batch(s, RUNS[:2])
    x0 = b.x0.copy()
    cl, _ = loop_of(b, model=s.model)
    x0[1, 0] = 1e154  # run 1 blows up within a few steps
    ref, fast = _fly(cl, x0, s.sim.dt, 200, on_divergence="flag")
    assert np.isnan(ref.diverged_time[0]) and np.isfinite(ref.diverged_time[1])
    np.testing.assert_array_equal(fast.diverged_time, ref.diverged_time)
    scale = np.max(np.abs(ref.x[0]))  # the healthy run's final state, relative to its largest component
    assert np.max(np.abs(fast.x[0] - ref.x[0])) <= RTOL * scale


def test_raise_on_divergence_names_the_run(setup):
    s = setup
    b = _batch(s, RUNS[:2])
    x0 = b.x0.copy()
    cl, _ = loop_of(b, model=s.model)
    x0[1, 0] = 1e154
    msgs = []
    for compiled in (False, True):
        with pytest.raises(engine_loop.SimulationDiverged) as exc:
            engine_loop.run(cl, x0, dt=s.sim.dt, n_steps=200, compiled=compiled)
        msgs.append(str(exc.value))
    assert msgs[0] == msgs[1]
    assert "run 1" in msgs[0]


def test_unknown_block_falls_back_with_one_notice(setup, capsys):
    from auvcli.simulate import compiled

    s = setup

    @dataclasses.dataclass(frozen=True)
    class MyActuator(Actuator):
        pass

    cl, x0 = loop_of(_batch(s, RUNS[:1]), model=s.model)
    a = cl.actuator
    cl = dataclasses.replace(cl, actuator=MyActuator(a.lower, a.upper, a.rate, a.tau))
    compiled._NOTICES.clear()
    r1 = engine_loop.run(cl, x0, dt=s.sim.dt, n_steps=5)
    r2 = engine_loop.run(cl, x0, dt=s.sim.dt, n_steps=5)
    err = capsys.readouterr().err
    assert r1.backend != "numba-compiled-loop" and r2.backend != "numba-compiled-loop"
    assert err.count("\n") == 1 and "MyActuator" in err and "NumPy loop" in err  # once per process


@pytest.mark.parametrize("on_divergence", ["flag", "raise"])
def test_lockstep_lanes_do_not_change_the_result(setup, monkeypatch, on_divergence):
    """Runs flown in lockstep groups (compiled.LANES) give bit-identical results for any group
    size and thread split, with a diverging run in the middle of a group (analytic: each run's
    arithmetic is the same, only the order in which runs are evaluated changes)."""
    from auvcli.simulate import compiled

    s = setup
    b = _batch(s, (RUNS * 3)[:11])
    x0 = b.x0.copy()
    x0[:, 11] += np.linspace(0.0, 0.3, 11)  # different headings: different trajectories per run
    x0[5, 0] = 1e154  # run 5 (inside the second group of 4 and the first of 8) blows up
    cl, _ = loop_of(b, model=s.model)
    out = {}
    for lanes, threads in ((1, 1), (3, 1), (4, 2), (8, 1), (16, 3)):
        monkeypatch.setattr(compiled, "LANES", lanes)
        if on_divergence == "raise":
            with pytest.raises(engine_loop.SimulationDiverged) as exc:
                compiled.run_compiled(cl, x0, dt=s.sim.dt, n_steps=120, threads=threads)
            out[lanes, threads] = str(exc.value)
        else:
            r = compiled.run_compiled(cl, x0, dt=s.sim.dt, n_steps=120, threads=threads, on_divergence="flag")
            out[lanes, threads] = r
    first = out[1, 1]
    for key, r in out.items():
        if on_divergence == "raise":
            assert r == first and "run 5" in r, key
            continue
        assert np.isfinite(r.diverged_time[5]) and np.isnan(np.delete(r.diverged_time, 5)).all(), key
        np.testing.assert_array_equal(r.x, first.x, err_msg=str(key))
        for name in first.outputs:
            for k, v in first.outputs[name].items():
                np.testing.assert_array_equal(np.asarray(r.outputs[name][k]), np.asarray(v), err_msg=f"{key} {k}")


def test_work_layout_follows_the_plant_stage_with_the_same_bits(setup, monkeypatch):
    """The work arrays are Fortran-ordered (lanes contiguous) exactly when the plant's stage runs the SoA rows
    (B >= SOA_MIN_BATCH), else C-ordered (each vehicle's row contiguous); analytic: the layout changes no
    operation, so a batch (SoA rows, F) and each of its runs flown alone (scalar rows, C) give the same bits."""
    from auvcli.simulate import compiled, fused
    from auvcli.simulate.blocks import plant as bp

    s = setup
    seen = []
    real = fused.work

    def spy(*a, **k):
        w = real(*a, **k)
        seen.append((w[0].flags.f_contiguous and not w[0].flags.c_contiguous, w[2].flags.f_contiguous,
                     w[4].flags.f_contiguous))
        return w

    monkeypatch.setattr(fused, "work", spy)
    B = bp.SOA_MIN_BATCH
    b = _batch(s, (RUNS * 2)[:B])
    x0 = b.x0.copy()
    x0[:, 11] += np.linspace(0.0, 0.3, B)
    cl, _ = loop_of(b, model=s.model)
    batch = compiled.run_compiled(cl, x0, dt=s.sim.dt, n_steps=200, threads=1)
    assert seen == [(True, True, True)]
    for i in range(B):
        one = _batch(s, [(RUNS * 2)[i]])
        cl1, _ = loop_of(one, model=s.model)
        seen.clear()
        r = compiled.run_compiled(cl1, x0[i:i + 1], dt=s.sim.dt, n_steps=200, threads=1)
        assert seen == [(False, False, False)], i
        np.testing.assert_array_equal(r.x[0], batch.x[i], err_msg=f"run {i}")


@pytest.mark.parametrize("terminal", [True, False])
def test_first_compile_is_announced_on_a_terminal_only(setup, monkeypatch, capsys, terminal):
    """With no compiled form cached, one note says the run is compiling (a terminal only: logs and
    the one-line error contract of scripts stay clean)."""
    from auvcli.simulate import compiled
    from auvcli.vehicle import dynamics_numba as dn

    s = setup
    cl, x0 = loop_of(_batch(s, RUNS[:1]), model=s.model)
    monkeypatch.setattr(dn, "has_disk_cache", lambda d: False)
    monkeypatch.setattr(compiled, "_to_terminal", lambda: terminal)
    monkeypatch.setattr(compiled, "_NOTICES_COMPILE", [])
    monkeypatch.setattr(compiled, "_NOTICES", set())
    for _ in range(2):
        compiled.run_compiled(cl, x0, dt=s.sim.dt, n_steps=3)
    err = capsys.readouterr().err
    assert err.count("compiling the closed loop") == (1 if terminal else 0), err


def test_has_disk_cache_sees_a_compiled_dispatcher(setup):
    """A dispatcher already compiled in this process counts as cached (analytic)."""
    from auvcli.simulate import compiled
    from auvcli.vehicle import dynamics_numba as dn

    cl, x0 = loop_of(_batch(setup, RUNS[:1]), model=setup.model)
    compiled.run_compiled(cl, x0, dt=setup.sim.dt, n_steps=2)
    from auvcli.simulate import fused

    assert fused.loaded() and all(dn.has_disk_cache(f) is True for f in fused.loaded())
    assert dn.has_disk_cache(object()) is None  # not a dispatcher: no answer, no failure


@pytest.mark.parametrize("what", ["plant current series", "channel current series"])
def test_features_without_a_compiled_form_fall_back(setup, capsys, what):
    """A time-varying current that is not a CurrentSeries grid (any callable), in the plant or in a
    channel, is not in the compiled loop: the NumPy loop flies it, with a notice, rather than the
    compiled loop ignoring it."""
    from auvcli.simulate import compiled

    s = setup
    cl, x0 = loop_of(_batch(s, RUNS[:1]), model=s.model)
    series = lambda t: np.array([[0.05 * np.sin(0.1 * t), 0.02, 0.0]])  # noqa: E731
    ch = cl.channels[0]
    if what == "plant current series":
        cl = dataclasses.replace(cl, plant=dataclasses.replace(cl.plant, current_series=series))
    else:
        cl = dataclasses.replace(cl, channels=(dataclasses.replace(ch, water_relative=True, current_series=series),
                                               *cl.channels[1:]))
    compiled._NOTICES.clear()
    r = engine_loop.run(cl, x0, dt=s.sim.dt, n_steps=5)
    assert r.backend != "numba-compiled-loop"
    assert "no compiled form" in capsys.readouterr().err


def test_anti_windup_on_the_paper_manoeuvre(setup):
    """An integrator with conditional-integration limits (tighter than the rudder's travel, so the
    30 deg step drives the command past them) flies compiled and equals the NumPy loop."""
    s = setup
    cl, x0 = loop_of(_batch(s, RUNS), model=s.model, trace_every=1)
    B = len(RUNS)
    ch = dataclasses.replace(cl.channels[0], ki=np.full(B, 0.02), u_lower=np.full(B, -0.15), u_upper=np.full(B, 0.1))
    cl = dataclasses.replace(cl, channels=(ch, *cl.channels[1:]))
    ref, fast = _fly(cl, x0, s.sim.dt, _steps(s.sim))
    _compare(ref, fast)
    u, e = ref.outputs["trace"]["yaw.cmd"], ref.outputs["trace"]["yaw.error"]
    held = ((u < -0.15) & (-0.02 * e < 0)) | ((u > 0.1) & (-0.02 * e > 0))
    assert held.sum(axis=0).min() >= 10, held.sum(axis=0)  # the integrator was held in every run


# --- path following (auvcli follow): LOS / ALOS, time-varying current, anti-windup, full-rate probe ---

def _follow_missions():
    """Two short missions of one batch (600 steps at dt 0.1 s, traced every sample): ALOS with 3
    waypoints and LOS with 4 (padded legs), each in its own Gauss-Markov current (noisy enough to
    change over a step), started 0.5 rad off the first leg (the PID's rudder saturates). Spheres of
    acceptance of 8 m: every run reaches p1 inside its sphere early (with 5 m the SMC run of the LOS
    mission passes p1 outside it and stays on leg 0)."""
    from auvcli.mission.spec import AutopilotSpec, CurrentSpec, GaussMarkovSpec, GuidanceSpec, MissionSpec

    ap = AutopilotSpec(dt=0.1, record_every=0.1)

    def current(seed):
        return CurrentSpec("gauss-markov", GaussMarkovSpec(0.2, 20.0, 0.02, 0.05, 0.35),
                           GaussMarkovSpec(np.radians(80.0), 30.0, 0.05, 0.5, 2.5),
                           GaussMarkovSpec(0.0, 20.0, 0.002, -0.02, 0.02), seed=seed, sample_dt=1.0)

    def mission(wps, guidance, seed):
        return MissionSpec(waypoints=tuple(tuple(map(float, w)) for w in wps), acceptance_radius=8.0, speed=1.5,
                           duration_limit=60.0, guidance=GuidanceSpec(guidance, 20.0, 20.0, 0.02, 0.02),
                           transient=0.0, current=current(seed), autopilot=ap)

    return [mission([(0, 0, 5), (40, 0, 8), (40, 40, 6)], "alos", 4),
            mission([(0, 0, 5), (30, 0, 5), (30, 30, 7), (0, 30, 7)], "los", 7)]


@pytest.fixture(scope="module")
def follow(setup):
    from auvcli.mission.run import follow_loops

    # the numba derivative in both loops (the NumPy loop's plant backend; the compiled loop's kernel)
    fl = follow_loops(setup.params, _follow_missions(), heading_offset=0.5, backend="numba")
    return fl, {law: _fly(cl, fl.x0, fl.dt, fl.n_steps) for law, cl in fl.loops.items()}


@pytest.mark.parametrize("law", ["smc", "pid"])
def test_follow_loop_matches_the_numpy_loop(follow, law):
    """The follow loop (LOS / ALOS block, current series at the RK4 stage times and in the
    water-relative yaw channel, anti-windup, full-rate probe, recorder) on the compiled loop
    equals the NumPy loop: every state, reference, LOS diagnostic, signal and probe series
    within 1e-12 of its peak (analytic: same arithmetic, in the same order)."""
    fl, flown = follow
    ref, fast = flown[law]
    assert list(ref.outputs) == list(fast.outputs) == ["track", "probe", "trace"]  # track: no output (signals only)
    for name in ("probe", "trace"):
        assert list(ref.outputs[name]) == list(fast.outputs[name]), name  # same keys, same order
        for key in ref.outputs[name]:
            _series_close(ref.outputs[name][key], fast.outputs[name][key], f"{name}.{key}")
    np.testing.assert_array_equal(fast.x, fast.outputs["trace"]["x"][-1])
    tr = ref.outputs["trace"]
    assert {"los.cross_track", "los.leg", "los.beta_hat", "los.alpha_hat", "los.path_elevation",
            "yaw.cmd", "depth.cmd"} <= set(tr)
    # what the comparison exercised (each would be a different series if the feature were wrong)
    leg = ref.outputs["probe"]["leg"]
    for b in range(2):
        switch = np.flatnonzero(np.diff(leg[:, b]))
        assert len(switch) >= 1 and switch[0] < fl.n_steps - 100, (b, switch)  # a waypoint switch, early
    beta, alpha = tr["los.beta_hat"][:, 0], tr["los.alpha_hat"][:, 0]
    assert len(np.unique(beta)) > 100 and len(np.unique(alpha)) > 100  # ALOS adapts (mission 0)
    assert np.all(tr["los.beta_hat"][:, 1] == 0.0)  # plain LOS (mission 1): no adaptation
    cur = fl.current.ned[: int(fl.n_steps * fl.dt) + 2]
    assert np.all(np.ptp(cur[:, :, :2], axis=0) > 1e-3)  # the current varies over the run, in both missions
    cl = fl.loops[law]
    if law == "pid":  # conditional integration held an integrator at least once (SlidingModeChannel._winding)
        ch = cl.channels[0]
        u, e = tr["yaw.cmd"], tr["yaw.error"]
        held = ((u < ch.u_lower) & (-ch.ki * e < 0)) | ((u > ch.u_upper) & (-ch.ki * e > 0))
        assert held[:-1].sum() >= 10, held.sum()
    else:
        assert cl.channels[0].water_relative and cl.channels[0].current_series is cl.plant.current_series


def test_run_follow_flies_the_compiled_loop_with_the_numpy_loops_metrics(setup, monkeypatch):
    """run_follow reports the compiled loop; its mission metrics and arrival times equal those of
    the NumPy loop (metrics within 1e-12 relative, arrivals exactly: the same leg trace)."""
    from auvcli.mission.run import run_follow

    missions = _follow_missions()
    fast = run_follow(setup.params, missions, heading_offset=0.5, backend="numba")
    assert fast.backend == "numba-compiled-loop" and fast.summary()["backend"] == "numba-compiled-loop"
    monkeypatch.setattr(engine_loop, "COMPILED_LOOPS", [])
    ref = run_follow(setup.params, missions, heading_offset=0.5, backend="numba")
    assert ref.backend == "numba"
    np.testing.assert_array_equal(fast.arrival, ref.arrival)
    assert np.isfinite(ref.arrival[:, 1]).all()
    a, b = ref.metrics, fast.metrics
    for f in ("cross_track_rms", "cross_track_max", "vertical_track_rms", "vertical_track_max",
              "fin_total_variation", "fin_energy", "leg_times", "finish_time"):
        x, y = np.asarray(getattr(a, f), float), np.asarray(getattr(b, f), float)
        assert np.array_equal(np.isnan(x), np.isnan(y)), f
        np.testing.assert_allclose(y[np.isfinite(x)], x[np.isfinite(x)], rtol=RTOL, atol=0.0, err_msg=f)
    np.testing.assert_array_equal(a.finished, b.finished)
    for key in ref.refs:
        _series_close(ref.refs[key], fast.refs[key], key)
    _series_close(ref.state, fast.state, "state")
