"""The Monte Carlo stage: determinism, batch = single runs, success rule, nominal trim, baseline design."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest
from _yaw import YawRuns, fly

from auvcli.config.scenario import load_config
from auvcli.config.sections.montecarlo import GROUPS, MonteCarloSection
from auvcli.config.sections.simulation import SimulationSection
from auvcli.montecarlo import run as mcrun
from auvcli.montecarlo.run import LAWS, baseline_gains, run_montecarlo, success_of
from auvcli.simulate import CourseProfile, DisturbanceProfile
from auvcli.simulate.scenario import course_batch, disturbance_batch
from auvcli.simulate.yaw import law_rows

# A short manoeuvre keeps the tests fast: 10 deg course step at 1 s, 15 s, with the paper's disturbance.
SHORT = SimulationSection(duration=15.0, dt=0.05, course=CourseProfile.from_degrees([(1.0, 10.0)]),
                          disturbance=DisturbanceProfile("sinusoid", 4.0, 10.0, period_s=20.0))


@pytest.fixture(scope="module")
def cfg():
    return load_config(None)


@pytest.fixture(scope="module")
def spec():
    return MonteCarloSection(samples=24, seed=5)


@pytest.fixture(scope="module")
def result(cfg, spec):
    return run_montecarlo(cfg.vehicle.load(), cfg.section("design").spec(), spec, SHORT)


def test_same_seed_same_numbers(cfg, spec, result):
    # analytic: one seeded generator and a deterministic engine -> bit-identical metrics.
    again = run_montecarlo(cfg.vehicle.load(), cfg.section("design").spec(), spec, SHORT)
    for law in LAWS:
        for k, v in result.metrics[law].items():
            np.testing.assert_array_equal(v, again.metrics[law][k], err_msg=f"{law} {k} differs between runs")
    assert result.summary() == again.summary()


def test_other_seed_other_samples(cfg, spec, result):
    # analytic: a different seed draws different vehicles, so the metrics differ.
    other = run_montecarlo(cfg.vehicle.load(), cfg.section("design").spec(), dataclasses.replace(spec, seed=6), SHORT)
    d = np.max(np.abs(other.metrics["tanh"]["control_energy"] - result.metrics["tanh"]["control_energy"]))
    assert d > 1e-6, f"seed 6 vs 5: control energies differ by only {d:.3g}"


def test_chunking_does_not_change_results(cfg, spec, result, monkeypatch):
    # analytic: runs do not interact, so splitting the 3n runs into engine calls changes nothing.
    monkeypatch.setattr(mcrun, "CHUNK", 7)
    chunked = run_montecarlo(cfg.vehicle.load(), cfg.section("design").spec(), spec, SHORT)
    for law in LAWS:
        for k in ("heading_error_final_deg", "control_energy", "rudder_total_variation_rad"):
            a, b = result.metrics[law][k], chunked.metrics[law][k]
            err = float(np.max(np.abs(a - b)))
            assert err < 1e-12, f"{law} {k}: chunked differs by {err:.3g}"


def test_sample_equals_its_single_run(cfg, result):
    # analytic: sample i of the batch equals one hand-built run of vehicle i (its params, current,
    # initial heading error added to the vehicle heading, nominal command), tanh law.
    s, des, i = result.samples, result.design, 3
    p = s.params.select([i])
    x0 = des.trim.state[[0]].copy()
    x0[0, 11] = SHORT.initial_heading + s.heading_error0[i]
    one = YawRuns(p, des.trim.select([0]), law_rows(des.law, [0]), ("tanh",), np.zeros(1),
                  course_batch([SHORT.course], np.array([SHORT.initial_heading])),
                  disturbance_batch([SHORT.disturbance]), s.current_ned[[i]], x0, ("one",))
    r = fly(one, duration=SHORT.duration, dt=SHORT.dt, backend="numpy")
    for k in ("heading_error_final_deg", "control_energy", "overshoot_deg"):
        got, ref = result.metrics["tanh"][k][i], r.metrics[k][0]
        assert abs(got - ref) <= 1e-9 * max(1.0, abs(ref)), f"{k}: batch {got!r} vs single {ref!r}"


@pytest.mark.slow
def test_initial_heading_error_is_the_vehicles(cfg):
    # analytic: the command starts at the nominal heading and the error is the vehicle's, so at the
    # course step (10 deg at 1 s) sigma_0 ~ S_psi (e0 - 10 deg): the bound |sigma_0| / eta must fall
    # strictly as e0 grows (were e0 added to the command as well, it would not depend on e0 at all).
    spec = MonteCarloSection(samples=8, spread=tuple((g, 0.0) for g in GROUPS), current_speed_max=0.0)
    r = run_montecarlo(cfg.vehicle.load(), cfg.section("design").spec(), spec, SHORT)
    e0 = r.samples.heading_error0
    bound = r.metrics["tanh"]["reaching_time_bound_s"][np.argsort(e0)]
    assert np.ptp(e0) > math.radians(2.0), f"initial errors {np.degrees(e0)}"
    assert np.all(np.diff(bound) < 0), f"reaching bound by increasing e0: {bound}"


def test_success_rule():
    # analytic: success = |final error| <= tolerance AND saturation fraction < the limit.
    spec = MonteCarloSection(heading_tolerance=math.radians(0.5), max_saturation_fraction=0.2)
    m = {"heading_error_final_deg": np.array([0.1, -0.49, 0.51, 0.0, 0.2]),
         "saturation_fraction": np.array([0.0, 0.19, 0.0, 0.2, 0.5])}
    assert success_of(m, spec).tolist() == [True, True, False, False, False]


def test_success_rate_consistent_with_metrics(result):
    # analytic: the summary's counts follow from the per-sample metrics.
    s = result.summary()
    assert s["samples"] == 24 and s["seed"] == 5
    for law in LAWS:
        ok = success_of(result.metrics[law], result.spec)
        assert s["laws"][law]["n_success"] == int(ok.sum())
        assert s["laws"][law]["success_rate"] == pytest.approx(ok.mean())
    assert s["success_rate"] == s["laws"]["tanh"]["success_rate"]


def test_nominal_trim_is_exact_for_the_samples(result):
    # analytic: at straight level trim (v = w = p = q = r = 0) the perturbed derivatives multiply zero
    # velocities/rates, and weight and buoyancy scale together, so the nominal trim stays an equilibrium.
    assert result.trim_source == "nominal"
    assert result.trim_residual_max < 1e-12, f"nominal trim residual {result.trim_residual_max:.3g}"


def test_zero_uncertainty_gives_identical_samples(cfg):
    # analytic: with no spread, no current and no heading error every sample is the nominal vehicle.
    spec = MonteCarloSection(samples=4, spread=tuple((g, 0.0) for g in GROUPS), current_speed_max=0.0,
                             initial_heading_error=0.0)
    r = run_montecarlo(cfg.vehicle.load(), cfg.section("design").spec(), spec, SHORT)
    for law in LAWS:
        e = r.metrics[law]["heading_error_final_deg"]
        assert np.ptp(e) == 0.0, f"{law}: identical samples gave different final errors {e}"


def test_baseline_places_the_poles(result):
    # analytic: the closed loop of the augmented (v, r, psi, z) model has the requested poles.
    A, b = result.design.law.A[0], result.design.law.b[0]
    poles = (-0.41, -0.42, -0.05, -0.06)
    K, ki = baseline_gains(A, b, poles)
    Acl = np.zeros((4, 4))
    Acl[:3, :3] = A - np.outer(b, K)
    Acl[:3, 3] = -b * ki
    Acl[3, 2] = 1.0
    ev = np.sort(np.linalg.eigvals(Acl).real)
    assert np.allclose(ev, np.sort(poles), atol=1e-8), f"baseline poles {ev}, requested {poles}"


def test_smc_gain_has_no_heading_term(result):
    # analytic: the design's zero pole is the heading mode, so K_psi = 0 -- the reason the baseline
    # places its own gains instead of -K x plus an integrator (stable at best with zeta ~ 0.1).
    K = result.design.law.K[0]
    assert abs(K[2]) < 1e-9 * np.abs(K).max(), f"K = {K}"


def test_worst_orders_failures_first(result):
    # analytic: the documented order (failures first, then by |final heading error|).
    w = result.worst(count=len(result))
    succ = w["success"].to_numpy()
    assert not np.any(succ[:-1] & ~succ[1:]), "a success is listed before a failure"
    fail_err = np.abs(w.loc[~w.success, "heading_error_final_deg"].to_numpy())
    assert np.all(np.diff(fail_err) <= 0), f"failures not ordered by |error|: {fail_err}"


def test_per_sample_table(result):
    # regression: one row per (sample, law), factors attached.
    df = result.to_pandas()
    assert len(df) == 3 * len(result) and set(df.law) == set(LAWS)
    for c in ("sample", "success", "settling_time_s", "overshoot_deg", "rudder_total_variation_rad",
              "control_energy", "Nr", "mass", "current_speed_mps", "heading_error0_rad"):
        assert c in df.columns, c
