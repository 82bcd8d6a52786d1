"""The batch engine: batch == loop of single runs, batched vehicle parameters, trim is an
equilibrium of the closed loop, divergence is reported cleanly."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest
from _yaw import fly, yaw_runs

from auvcli.control import smc
from auvcli.paper.published import paper_design_spec
from auvcli.simulate import CourseProfile, DisturbanceProfile, SimulationDiverged


@pytest.fixture(scope="module")
def law(yaw_numeric, trim_paper):
    return smc.design(yaw_numeric, paper_design_spec())


# A deliberately mixed batch: speeds, switching functions, course sequences, disturbance kinds,
# current, initial heading and an integrator gain all differ between runs.
RUNS = [
    dict(i=0, sw="tanh", course=CourseProfile.from_degrees([(1.0, 10.0)]),
         dist=DisturbanceProfile("constant", 3.0, -8.0), cur=(0.0, 0.0, 0.0), psi0=0.0, ki=0.0),
    dict(i=1, sw="sign", course=CourseProfile.from_degrees([(1.0, 10.0), (8.0, -5.0)]),
         dist=DisturbanceProfile("step", -2.0, 6.0, start_s=3.0), cur=(0.0, 0.0, 0.0), psi0=0.0, ki=0.0),
    dict(i=0, sw="linear", course=CourseProfile.from_degrees([(0.0, 5.0)]),
         dist=DisturbanceProfile("sinusoid", 4.0, 10.0, period_s=7.0, phase_rad=0.3), cur=(0.1, 0.05, 0.0),
         psi0=0.0, ki=0.05),
    dict(i=1, sw="tanh", course=CourseProfile((), ()), dist=DisturbanceProfile(), cur=(0.0, -0.1, 0.0),
         psi0=math.radians(20.0), ki=0.0),
]


def _batch(params, trim_paper, law, runs):
    return yaw_runs(params, trim_paper, law, [r["sw"] for r in runs], index=[r["i"] for r in runs],
                       course=[r["course"] for r in runs], disturbance=[r["dist"] for r in runs],
                       current_ned=np.array([r["cur"] for r in runs]),
                       initial_heading=np.array([r["psi0"] for r in runs]), ki=np.array([r["ki"] for r in runs]))


@pytest.fixture(scope="module")
def batch_and_loop(params, model, trim_paper, law):
    kw = dict(duration=12.0, dt=0.05, trace=True, model=model)
    batch = fly(_batch(params, trim_paper, law, RUNS), **kw)
    singles = [fly(_batch(params, trim_paper, law, [r]), **kw) for r in RUNS]
    return batch, singles


def test_batch_equals_loop(batch_and_loop):
    # analytic: runs do not interact, so the batch must equal the loop of single runs. Measured:
    # identical to the last bit (the tolerance 1e-12 only guards against BLAS reordering).
    batch, singles = batch_and_loop
    worst = 0.0
    for j, single in enumerate(singles):
        a, b = batch.trace.state[:, j, :], single.trace.state[:, 0, :]
        worst = max(worst, float(np.max(np.abs(a - b))))
        for key in ("rudder_actual", "sigma", "heading_error"):
            d = np.max(np.abs(getattr(batch.trace, key)[:, j] - getattr(single.trace, key)[:, 0]))
            assert d <= 1e-12, f"run {j} ({batch.labels[j]}): {key} batch vs loop differ by {d:.3e}"
        for key, v in batch.metrics.items():
            v1 = single.metrics[key][0]
            assert (np.isnan(v[j]) and np.isnan(v1)) or abs(v[j] - v1) <= 1e-12 * max(1.0, abs(v1)), (
                f"run {j}: metric {key} batch {v[j]!r} vs loop {v1!r}")
    assert worst <= 1e-12, f"state batch vs loop: max abs difference {worst:.3e}"


def test_batch_is_not_trivial(batch_and_loop):
    # the mixed runs really differ (otherwise batch == loop proves little)
    batch, _ = batch_and_loop
    psi = batch.trace.state[-1, :, 11]
    assert len(set(np.round(psi, 6))) == len(RUNS), f"final headings {psi}"


def test_batched_vehicle_parameters_match_single(params, trim_paper, law, model):
    # analytic: parameters broadcast to a (B,) batch (the Monte Carlo path) give the same runs as
    # one shared parameter set; tolerance 1e-12 (per-vehicle M^-1 products may round differently).
    runs = RUNS[:2]
    kw = dict(duration=6.0, dt=0.05, trace=True)
    shared = fly(_batch(params, trim_paper, law, runs), model=model, **kw)
    batched = fly(_batch(params.broadcast(len(runs)), trim_paper, law, runs), **kw)
    d = float(np.max(np.abs(shared.trace.state - batched.trace.state)))
    assert d <= 1e-12, f"batched vs shared parameters: max abs state difference {d:.3e}"


@pytest.mark.parametrize("switching", ["tanh", "linear"])
def test_zero_command_stays_at_trim(params, trim_paper, law, model, switching):
    # analytic: with no course change, no disturbance and no current the trim state is an
    # equilibrium of the closed loop (x_err = 0 -> delta = trim rudder). Tolerance 1e-9 on every
    # state except the north position, which advances at u0.
    b = yaw_runs(params, trim_paper, law, [switching] * 2, course=CourseProfile((), ()))
    res = fly(b, duration=60.0, dt=0.05, trace=True, model=model)
    dev = res.trace.state - trim_paper.state[None]
    dev[..., 6] -= res.trace.t[:, None] * trim_paper.state[None, :, 0]
    worst = float(np.max(np.abs(dev)))
    assert worst < 1e-9, f"{switching}: max deviation from trim over 60 s {worst:.3e}"
    assert np.all(res.metrics["rudder_total_variation_rad"] < 1e-9)


def test_zero_command_sign_chatters_but_stays_near_trim(params, trim_paper, law, model):
    # analytic: the ideal relay sign(sigma) acts on round-off (sigma ~ 1e-18 is not 0), so the sign
    # law chatters at the equilibrium; regression: the heading stays within 0.05 deg of the command.
    b = yaw_runs(params, trim_paper, law, ["sign"] * 2, course=CourseProfile((), ()))
    res = fly(b, duration=30.0, dt=0.05, trace=True, model=model)
    worst = float(np.degrees(np.max(np.abs(res.trace.heading_error))))
    assert worst < 0.05, f"sign at trim: max |heading error| {worst:.4f} deg"


def test_non_finite_state_raises_clean_error(params, trim_paper, law, model):
    # analytic: an absurd initial surge speed overflows the quadratic drag in the first step
    b = yaw_runs(params, trim_paper, law, ["tanh"] * 2)
    x0 = b.x0.copy()
    x0[1, 0] = 1e200
    b = dataclasses.replace(b, x0=x0)
    with np.errstate(all="ignore"), pytest.raises(SimulationDiverged) as ei:
        fly(b, duration=10.0, dt=0.05, model=model)
    msg = str(ei.value)
    assert "run 1" in msg and "t = 0.05 s" in msg, msg
    assert ei.value.exit_code == 3


def test_bad_engine_arguments(params, trim_paper, law, model):
    from auvcli.errors import UsageError

    b = yaw_runs(params, trim_paper, law, ["tanh"], index=[0])
    for kw in (dict(dt=0.0), dict(dt=float("nan")), dict(duration=-1.0), dict(plant="quadratic")):
        args = dict(duration=1.0, dt=0.05, model=model) | kw
        with pytest.raises(UsageError):
            fly(b, **args)


def test_on_divergence_flag_freezes_only_the_bad_run(params, trim_paper, law, model):
    # analytic: with on_divergence="flag" a diverging run is frozen and flagged (its metrics NaN),
    # and the other runs are exactly what they are without it (runs do not interact).
    b = yaw_runs(params, trim_paper, law, ["tanh"] * 2, index=[0, 0])
    x0 = b.x0.copy()
    x0[1, 0] = 1e200
    bad = dataclasses.replace(b, x0=x0)
    res = fly(bad, duration=10.0, dt=0.05, model=model, on_divergence="flag")
    ok = fly(yaw_runs(params, trim_paper, law, ["tanh"], index=[0]), duration=10.0, dt=0.05, model=model)
    d = res.metrics["diverged_time_s"]
    assert math.isnan(d[0]) and d[1] == pytest.approx(0.05), f"diverged_time_s = {d}"
    assert math.isnan(res.metrics["heading_error_final_deg"][1]), res.metrics["heading_error_final_deg"]
    for key in ("heading_error_final_deg", "rudder_total_variation_rad", "control_energy"):
        a, e = res.metrics[key][0], ok.metrics[key][0]
        assert abs(a - e) <= 1e-12 * max(1.0, abs(e)), f"{key}: flagged batch {a!r} vs single run {e!r}"


@pytest.mark.parametrize("ref", ["water", "ground"])
def test_sway_reference_is_irrelevant_without_current(params, trim_paper, law, model, ref):
    # analytic: without a current, water- and ground-referenced sway are the same signal
    b = yaw_runs(params, trim_paper, law, ["tanh"], index=[0],
                    course=[CourseProfile.from_degrees([(1.0, 10.0)])])
    a = fly(b, duration=20.0, dt=0.05, model=model, sway_reference=ref, trace=True)
    w = fly(b, duration=20.0, dt=0.05, model=model, sway_reference="water", trace=True)
    assert np.array_equal(a.trace.state, w.trace.state), "sway reference changed a current-free run"


def test_water_referenced_sway_rejects_the_current_bias(params, trim_paper, law, model):
    # regression (measured 2026-12-13): in a 0.1 m/s cross current the ground-referenced law
    # feeds back K_v v_c ~ 9.9 * 0.1 rad and settles far off course; the water-referenced law
    # (the velocity the design model is written in) reaches it.
    b = yaw_runs(params, trim_paper, law, ["tanh"], index=[0],
                    course=[CourseProfile.from_degrees([(1.0, 10.0)])], current_ned=np.array([[0.0, 0.1, 0.0]]))
    water = fly(b, duration=150.0, dt=0.05, model=model, sway_reference="water")
    ground = fly(b, duration=150.0, dt=0.05, model=model, sway_reference="ground")
    ew = abs(water.metrics["heading_error_final_deg"][0])
    eg = abs(ground.metrics["heading_error_final_deg"][0])
    assert ew < 0.5, f"water-referenced: final heading error {ew:.3f} deg (want < 0.5)"
    assert eg > 5.0, f"ground-referenced: final heading error {eg:.3f} deg (expected a large bias)"
