"""Closed-loop runs of the shipped scenario (configs/paper.toml [simulation]) at both paper speeds.

One batch of four runs (0.75 / 1.5 m/s x tanh / sign) on the 6-DOF model, computed once.
The scenario (30 deg course step at 5 s, sinusoidal sway/yaw disturbance with ||Delta f||
below eq. 22's bound) is our assumption: the paper states neither.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from auvcli.config.scenario import load_config
from auvcli.simulate.pipeline import run_design_and_simulate

RUNS = [(0.75, "tanh"), (0.75, "sign"), (1.5, "tanh"), (1.5, "sign")]


@pytest.fixture(scope="module")
def cfg():
    return load_config(None)


@pytest.fixture(scope="module")
def paper_runs(cfg):
    res, des = run_design_and_simulate(cfg.vehicle.load(), cfg.section("design").spec(), cfg.section("simulation"),
                                       [s for s, _ in RUNS], [w for _, w in RUNS])
    return res, des.law


def test_scenario_is_the_documented_assumption(cfg):
    # regression: the shipped scenario the report and these tests describe
    sim = cfg.section("simulation")
    assert sim.course.times_s == (5.0,) and math.isclose(math.degrees(sim.course.headings_rad[0]), 30.0)
    assert sim.disturbance.kind == "sinusoid"


@pytest.mark.parametrize("i", range(len(RUNS)), ids=[f"{s}-{w}" for s, w in RUNS])
def test_course_reached_within_half_degree(paper_runs, i):
    # published claim (Figs. 4-5, text): the desired course is reached at both speeds despite the
    # disturbance; tolerance 0.5 deg (ours).
    res, _ = paper_runs
    e = res.metrics["heading_error_final_deg"][i]
    assert abs(e) < 0.5, f"{res.labels[i]}: final heading error {e:.4f} deg (tolerance 0.5 deg)"
    st = res.metrics["settling_time_s"][i]
    assert np.isfinite(st) and st < res.duration - 5.0, f"{res.labels[i]}: not settled (settling time {st})"


@pytest.mark.parametrize("speed", [0.75, 1.5])
def test_sign_chatters_tanh_does_not(paper_runs, speed):
    # published claim (section 5): sign chatters, tanh does not. Measured (regression): rudder total
    # variation sign / tanh ~ 750x at 0.75 m/s and ~ 1200x at 1.5 m/s; we assert >= 50x, and that the
    # tanh rudder rate reverses only a handful of times per disturbance period while sign reverses
    # on a large fraction of the steps.
    res, _ = paper_runs
    it, is_ = RUNS.index((speed, "tanh")), RUNS.index((speed, "sign"))
    tv_t, tv_s = res.metrics["rudder_total_variation_rad"][[it, is_]]
    ratio = tv_s / tv_t
    assert ratio >= 50, f"{speed} m/s: TV sign {tv_s:.3f} rad / tanh {tv_t:.3f} rad = {ratio:.1f} (need >= 50)"
    rev_t, rev_s = res.metrics["rudder_reversals"][[it, is_]]
    n_steps = round(res.duration / res.dt)
    assert rev_s > 0.2 * n_steps, f"{speed} m/s: sign reversals {rev_s} of {n_steps} steps"
    periods = res.duration / 20.0
    assert rev_t <= 2 * periods + 10, f"{speed} m/s: tanh reversals {rev_t} (> 2 per disturbance period)"
    e_t, e_s = res.metrics["control_energy"][[it, is_]]
    assert e_s > e_t, f"{speed} m/s: control energy sign {e_s:.4f} <= tanh {e_t:.4f}"


@pytest.mark.parametrize("i", range(len(RUNS)), ids=[f"{s}-{w}" for s, w in RUNS])
def test_reaching_time_within_theoretical_bound(paper_runs, i):
    # analytic: with sigma_dot = -eta sign(sigma) - S^T Delta f and eq. 22 holding, |sigma| falls at
    # a rate >= eta - ||Delta f|| on average; the sinusoidal disturbance averages out over the ~100 s
    # reaching phase and the nonlinearity is small (|v|, |r| stay small), so the band |sigma| <= phi
    # is reached before |sigma0| / eta (measured ~ 5 % earlier: (|sigma0| - phi) / eta).
    res, _ = paper_runs
    assert res.eq22_holds()[i], f"{res.labels[i]}: eq. 22 does not hold for the scenario"
    t_r = res.metrics["reaching_time_s"][i]
    bound = res.metrics["reaching_time_bound_s"][i]
    assert np.isfinite(t_r) and t_r <= bound, f"{res.labels[i]}: reaching {t_r:.2f} s > bound {bound:.2f} s"
    assert t_r >= 0.8 * bound, f"{res.labels[i]}: reaching {t_r:.2f} s implausibly fast vs bound {bound:.2f} s"


@pytest.mark.slow
def test_linear_model_reaching_time_matches_ideal_law(cfg):
    # analytic: on the law's own linear model without disturbance, S^T A_c = 0 gives
    # sigma_dot = -eta sign(sigma_k) + S^T A (x(t) - x_k) over a held step (the second term is the
    # zero-order-hold residue, O(dt), ~1e-5 in sigma over the whole reaching phase), so |sigma|
    # reaches phi after (|sigma0| - phi) / eta to within two steps.
    import dataclasses

    from auvcli.simulate.scenario import DisturbanceProfile

    sim = dataclasses.replace(cfg.section("simulation"), disturbance=DisturbanceProfile(), duration=120.0)
    res, des = run_design_and_simulate(cfg.vehicle.load(), cfg.section("design").spec(), sim, [0.75, 1.5],
                                       ["sign", "sign"], plant="linear")
    law = des.law
    for i in range(2):
        bound = res.metrics["reaching_time_bound_s"][i]
        expect = bound - law.phi[i] / law.eta[i]
        t_r = res.metrics["reaching_time_s"][i]
        assert abs(t_r - expect) <= 2 * res.dt, (
            f"{res.labels[i]}: reaching {t_r:.4f} s, ideal (|sigma0| - phi)/eta = {expect:.4f} s, "
            f"diff {t_r - expect:+.4f} s (tolerance 2 steps)")
        assert t_r <= bound, f"{res.labels[i]}: reaching {t_r:.4f} s > bound {bound:.4f} s"
