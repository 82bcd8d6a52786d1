"""Gain scheduling (auvcli.simulate.blocks.ScheduledGains, auvcli.sweep.schedule)."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from auvcli.control.smc import design
from auvcli.linearize import analytic_yaw
from auvcli.paper.published import paper_design_spec
from auvcli.simulate.blocks import ScheduledGains


@pytest.fixture(scope="module")
def laws(params):
    sp = np.array([0.5, 1.0, 1.5])
    lm = analytic_yaw(params, sp)
    return design(lm, paper_design_spec())


def test_schedule_interpolates_linearly_and_holds_ends(laws):
    """analytic: at a grid speed the table returns that law exactly; halfway between two grid
    speeds the mean of their gains (linear in u); outside the grid the end values."""
    tab = ScheduledGains.concat([ScheduledGains.scheduled(laws, np.zeros(3), np.zeros((3, 3))),
                                 ScheduledGains.fixed(laws.index(0), np.zeros(1), np.zeros((1, 3)))])
    g = tab.at(np.array([1.0, 1.0]))
    K, g = g.K, g.gain
    assert np.abs(K[0] - laws.K[1]).max() < 1e-15, f"K at a grid speed: {K[0]} vs {laws.K[1]}"
    assert abs(g[0] - laws.switching_gain[1]) < 1e-15
    assert np.abs(K[1] - laws.K[0]).max() < 1e-15, "the fixed run ignores u"
    K, g = tab.at(np.array([1.25, 1.25])).K, tab.at(np.array([1.25, 1.25])).gain
    mid = 0.5 * (laws.K[1] + laws.K[2])
    assert np.abs(K[0] - mid).max() < 1e-12, f"midpoint K {K[0]} vs mean {mid}"
    assert abs(g[0] - 0.5 * (laws.switching_gain[1] + laws.switching_gain[2])) < 1e-15
    K = tab.at(np.array([3.0, 0.1])).K
    assert np.abs(K[0] - laws.K[2]).max() < 1e-15, "above the grid: hold the last law"
    K = tab.at(np.array([0.1, 0.1])).K
    assert np.abs(K[0] - laws.K[0]).max() < 1e-15, "below the grid: hold the first law"


def _loop(params, model, tp, gains, eta, *, course_deg=10.0, sim=None, duration=20.0, dt=0.1):
    """The schedule demonstration's blocks with the propeller held at the start trim."""
    from auvcli.config.sections.simulation import SimulationSection
    from auvcli.sweep.schedule import schedule_loop
    from auvcli.sweep.spec import ScheduleManoeuvre

    man = ScheduleManoeuvre(start_speed=0.75, end_speed=1.5, ramp_start=0.0, ramp_duration=0.0, duration=duration,
                            dt=dt, course_times=(0.0,), course=(np.radians(course_deg),))
    n = tp.inputs[0, 2]
    R = len(gains)
    return schedule_loop(man, sim if sim is not None else SimulationSection(), gains, eta,
                         np.repeat(tp.state[:1], R, 0), np.repeat(tp.inputs[:1], R, 0), n, n, params, model)


def test_scheduled_equals_fixed_when_speed_does_not_change(params, model):
    """analytic: with the propeller held at trim, u stays at the design speed, so a schedule whose
    grid point is that speed flies the same trajectory as the fixed law there (tol 1e-6 deg;
    u drifts slightly during the turn, and the neighbouring laws are close)."""
    from auvcli.linearize import numeric
    from auvcli.simulate.loop import run
    from auvcli.sweep.schedule import _yaw_trim
    from auvcli.trim import trim

    sp = np.array([0.75, 0.7500001])
    tp = trim(params, sp, model=model)
    lm = numeric(params, tp, model=model).yaw()
    law = design(lm, paper_design_spec())
    tab = ScheduledGains.concat([ScheduledGains.scheduled(law, tp.inputs[:, 0], _yaw_trim(tp.state)),
                                 ScheduledGains.fixed(law.index(0), tp.inputs[:1, 0], _yaw_trim(tp.state[:1]))])
    res = run(_loop(params, model, tp, tab, law.eta), tp.state[[0, 0]], dt=0.1, n_steps=200)
    x = res.outputs["trace"]["x"]
    d = np.degrees(np.abs(x[:, 0, 11] - x[:, 1, 11]).max())
    assert d < 1e-6, f"scheduled vs fixed heading differ by {d:.2e} deg"
    assert res.outputs["metrics"]["rms_heading_error_deg"][0] > 1.0, "the course step must actually be flown"


def test_one_point_table_equals_fixed_gain_channel(params, model, trim_paper, yaw_numeric):
    """analytic: a one-point ScheduledGains table is the same law as FixedGains, so the scheduled
    channel flies the engine's fixed-gain run (simulate) of the same law, with lag, a disturbance
    and a current. Only the summation order (einsum vs left to right) and sigma / phi vs
    sigma * (1 / phi) differ: tolerance 1e-9 (measured 1e-19 on the state, 3e-18 rad on the rudder)."""
    from _yaw import fly, loop_of, yaw_runs

    from auvcli.simulate import CourseProfile, DisturbanceProfile
    from auvcli.simulate.loop import ClosedLoop, run

    law = design(yaw_numeric, paper_design_spec())
    batch = yaw_runs(params, trim_paper, law, ["tanh", "tanh"], course=CourseProfile.from_degrees([(1.0, 15.0)]),
                        disturbance=DisturbanceProfile("sinusoid", 4.0, 10.0, period_s=7.0),
                        current_ned=(0.1, -0.05, 0.0))
    kw = dict(actuator_lag=True, trace_every=1, backend="numpy")
    fixed = fly(batch, duration=20.0, dt=0.05, model=model, trace=True, actuator_lag=True, backend="numpy")
    cl, x0 = loop_of(batch, model=model, **kw)
    from auvcli.sweep.schedule import _yaw_trim

    gains = ScheduledGains.fixed(law, trim_paper.inputs[:, 0], _yaw_trim(trim_paper.state))
    yaw = dataclasses.replace(cl.channels[0], gains=gains)
    sched = run(ClosedLoop(cl.plant, cl.references, (yaw,), cl.actuator, cl.observers, cl.u_hold, cl.labels), x0,
                dt=0.05, n_steps=400)
    tr = sched.outputs["trace"]
    dx = np.abs(tr["x"] - fixed.trace.state).max()
    du = np.abs(tr["act"][:, :, 0] - fixed.trace.rudder_actual).max()
    assert dx <= 1e-9 and du <= 1e-9, f"one-point table vs fixed gains: state {dx:.2e}, rudder {du:.2e}"
    assert np.degrees(np.abs(fixed.trace.heading_error)).max() > 10.0, "the course step must be flown"


def test_scheduled_run_carries_lag_disturbance_and_current(params, model, trim_paper):
    """The scheduled sweep run flies the [simulation] section's lag, disturbance and current:
    analytic: delta_f_max equals ||M_vr^-1 (Y_d, N_d)|| of the constant disturbance; the applied
    rudder follows the held command through the exact first-order lag,
    a(t + dt) = c + (a(t) - c) exp(-dt / tau) (tol 1e-12 rad); the current moves the vehicle
    over ground by more than its drift would without (|y(T) - y_still(T)| > 1 m after 60 s at 0.1 m/s)."""
    from auvcli.config.sections.simulation import SimulationSection
    from auvcli.simulate.loop import run
    from auvcli.simulate.scenario import DisturbanceProfile, delta_f_norm
    from auvcli.sweep.schedule import _yaw_trim

    tp = trim_paper
    law = design(_yaw_model(params, model, tp), paper_design_spec())
    gains = ScheduledGains.concat([ScheduledGains.scheduled(law, tp.inputs[:, 0], _yaw_trim(tp.state)),
                                   ScheduledGains.fixed(law.index(0), tp.inputs[:1, 0], _yaw_trim(tp.state[:1]))])
    eta = np.array([0.002, 0.002])
    sim = SimulationSection(disturbance=DisturbanceProfile("constant", 5.0, -10.0), current_ned=(0.0, 0.1, 0.0),
                            actuator_lag=True)
    res = run(_loop(params, model, tp, gains, eta, sim=sim, duration=60.0), tp.state[[0, 0]], dt=0.1, n_steps=600)
    still = run(_loop(params, model, tp, gains, eta, duration=60.0), tp.state[[0, 0]], dt=0.1, n_steps=600)
    m = res.outputs["metrics"]
    dfn = float(delta_f_norm(np.array([5.0, -10.0]), model.M))
    assert np.allclose(m["delta_f_max"], dfn, rtol=1e-12, atol=0), f"delta_f_max {m['delta_f_max']} vs {dfn}"
    assert still.outputs["metrics"]["delta_f_max"].max() == 0.0
    tr = res.outputs["trace"]
    tau = float(params.actuator_time_constant)
    c = np.clip(tr["cmd"][:, :, 0], -params.fin_limit, params.fin_limit)
    pred = c[:-1] + (tr["act"][:-1, :, 0] - c[:-1]) * np.exp(-0.1 / tau)
    err = np.abs(pred - tr["act"][1:, :, 0]).max()
    assert err <= 1e-12, f"lagged rudder vs exact first-order response: {err:.2e} rad"
    assert np.abs(tr["act"][1:, :, 0] - c[:-1]).max() > 1e-4, "the lag must actually delay the rudder"
    dy = np.abs(res.x[:, 7] - still.x[:, 7])
    assert (dy > 1.0).all(), f"current drift over ground {dy} m"


def _yaw_model(params, model, tp):
    from auvcli.linearize import numeric

    return numeric(params, tp, model=model).yaw()


def test_scheduled_law_settles_faster_on_the_speed_change(params, model):
    """regression (pinned from our own run, configs/sweep.toml, grid 0.5:2.0): on the shipped
    [sweep.schedule] manoeuvre (propeller ramp 0.75 -> 1.5 m/s trims, course +20 then -20 deg)
    the gain-scheduled law settles in 94.8 s after the last step, the fixed 0.75 m/s design in
    127.8 s (tolerance 1 s each, i.e. 10 samples at dt 0.1 s), and uses less rudder (total variation
    0.431 vs 0.822 rad, tol 0.01). Both end near the 1.5 m/s trim (tol 0.01 m/s) on the course.
    Pinned on the NumPy loop; flown now on the compiled loop (fly_schedule's default), which equals
    it within 1e-12 (test_schedule_flies_the_same_on_the_compiled_and_the_numpy_loop): the pins hold
    unchanged."""
    from auvcli.config.scenario import load_config
    from auvcli.resources import configs_dir
    from auvcli.speedgrid import parse_speed_grid
    from auvcli.sweep.run import run_sweep
    from auvcli.sweep.schedule import run_schedule

    cfg = load_config(configs_dir() / "sweep.toml")
    res = run_sweep(params, parse_speed_grid(cfg.section("sweep").speeds), cfg.section("design").spec(),
                    cfg.section("simulation"), cfg.section("sweep"), model=model)
    sched, fixed = run_schedule(res, params, model).summary()["runs"]
    assert sched["label"] == "gain-scheduled" and fixed["label"] == "fixed 0.75 m/s"
    for r, settle, tv in ((sched, 94.8, 0.431), (fixed, 127.8, 0.822)):
        assert r["settling_time_s"] is not None, f"{r['label']} never settled"
        assert abs(r["settling_time_s"] - settle) <= 1.0, (
            f"{r['label']}: settling {r['settling_time_s']:.1f} s, pinned {settle} s")
        assert abs(r["rudder_total_variation_rad"] - tv) <= 0.01, (
            f"{r['label']}: rudder TV {r['rudder_total_variation_rad']:.4f} rad, pinned {tv}")
        assert abs(r["final_speed_mps"] - 1.5) <= 0.01, f"{r['label']}: final u {r['final_speed_mps']:.4f} m/s"
        assert abs(r["heading_error_final_deg"]) <= 0.5, f"{r['label']}: final error {r['heading_error_final_deg']}"
    assert sched["settling_time_s"] < fixed["settling_time_s"], (
        f"scheduled {sched['settling_time_s']:.1f} s should settle before fixed {fixed['settling_time_s']:.1f} s")


def test_schedule_flies_the_same_on_the_compiled_and_the_numpy_loop(params, model, monkeypatch):
    """analytic: the sweep's schedule demonstration (fly_schedule, default backend "auto") flies the
    compiled loop, which repeats the NumPy loop's operations (tests/unit/test_compiled_loop.py),
    so the NumPy reference (backend "numpy": NumPy loop, NumPy derivative) gives the same traces
    and metrics up to rounding: tolerance 1e-12 of each trace's peak and 1e-12 relative on the
    metrics (measured ~1e-14 over the shipped 300 s manoeuvre; here a 60 s version of it, with
    the ramp and both course steps, over a 6-speed sweep)."""
    from auvcli.config.scenario import load_config
    from auvcli.resources import configs_dir
    from auvcli.simulate import loop as engine_loop
    from auvcli.sweep import schedule as S
    from auvcli.sweep.run import run_sweep
    from auvcli.vehicle.plant import numba_available

    if not numba_available():
        pytest.skip("numba not installed: both backends are the NumPy loop")
    cfg = load_config(configs_dir() / "sweep.toml")
    sim = cfg.section("simulation")
    short = dataclasses.replace(sim, duration=5.0, dt=0.1)  # the schedule uses the sweep's trims and laws only
    sweep = run_sweep(params, np.array([0.5, 0.75, 1.0, 1.25, 1.5, 1.75]), cfg.section("design").spec(), short,
                      cfg.section("sweep"), model=model)
    man = dataclasses.replace(cfg.section("sweep").schedule, duration=60.0, ramp_start=10.0, ramp_duration=20.0,
                              course_times=(0.0, 30.0))
    backends = []

    def spy(*a, **k):
        res = engine_loop.run(*a, **k)
        backends.append(res.backend)
        return res

    monkeypatch.setattr(S, "run", spy)
    fast = S.fly_schedule(man, sim, sweep, params, model)
    ref = S.fly_schedule(man, sim, sweep, params, model, backend="numpy")
    assert backends == ["numba-compiled-loop", "numpy"], backends
    for k in ("state", "rudder", "gain", "propeller"):
        a, b = getattr(ref.run, k), getattr(fast.run, k)
        scale = np.maximum(np.abs(a).max(axis=0), 1e-300)
        err = (np.abs(a - b).max(axis=0) / scale).max()
        assert err <= 1e-12, f"{k}: compiled vs NumPy loop differ by {err:.2e} of the peak"
    assert np.ptp(ref.run.gain[:, 0]) > 0 and np.ptp(ref.run.propeller[:, 0]) > 0, "the ramp and the schedule act"
    for k, a in ref.run.metrics.items():
        a, b = np.asarray(a, float), np.asarray(fast.run.metrics[k], float)
        assert np.array_equal(np.isnan(a), np.isnan(b)), f"{k}: {a} vs {b}"
        ok = ~np.isnan(a)
        assert np.allclose(b[ok], a[ok], rtol=1e-12, atol=0), f"{k}: compiled {b} vs NumPy {a}"


def test_schedule_text_says_when_a_law_does_not_hold_the_course(monkeypatch):
    """analytic (new-user finding): an overshoot beyond 180 deg is a turn past the command by more than half a
    circle (the REMUS 100 on the 0.75 m/s gains: 337 deg), said in words; an unsettled run says so, not "-"."""
    from auvcli.sweep.schedule import ScheduleResult

    man = type("M", (), {"start_speed": 0.75, "end_speed": 1.5})()
    res = ScheduleResult(labels=("a", "b"), run=None, grid=np.array([0.75, 1.5]), manoeuvre=man, start_rpm=0.0,
                         end_rpm=0.0)
    base = {"rms_heading_error_deg": 1.0, "rudder_total_variation_rad": 0.1, "saturation_fraction": 0.0}
    runs = [{**base, "label": "gain-scheduled", "overshoot_deg": 2.0, "settling_time_s": 40.0},
            {**base, "label": "fixed 0.75 m/s", "overshoot_deg": 337.25, "settling_time_s": None}]
    monkeypatch.setattr(ScheduleResult, "summary", lambda self: {"runs": runs})
    held, spun = res.text().splitlines()[1:]
    assert "settling 40.0 s" in held and "half a circle" not in held, held
    assert "deg, not settled, rudder" in spun and "more than half a circle past the command" in spun, spun
