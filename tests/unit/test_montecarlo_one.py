"""The one Monte Carlo (issue 23 item 4): one success rule per manoeuvre kind, one per-sample trim,
and the coupled autopilot flown through the same chunked pipeline as the yaw autopilot."""

from __future__ import annotations

import math

import numpy as np
import pytest

from auvcli.autopilot.spec import ManoeuvreSpec
from auvcli.config.scenario import load_config
from auvcli.config.sections.design import design_spec
from auvcli.config.sections.dive import dive_design_spec
from auvcli.distributed import Executor
from auvcli.montecarlo.run import TRIM_RESIDUAL_TOL, success_of, trim_samples
from auvcli.montecarlo.sampling import draw
from auvcli.montecarlo.spec import MonteCarloSection
from auvcli.montecarlo.success import depth_success, heading_success
from auvcli.trim import trim


def test_heading_rule():
    # analytic: success = |final error| <= tolerance (0.5 deg) AND saturation < the limit (0.2); NaN fails.
    spec = MonteCarloSection(heading_tolerance=math.radians(0.5), max_saturation_fraction=0.2)
    err = np.array([0.1, -0.49, 0.51, 0.0, 0.2, np.nan, -0.6])
    sat = np.array([0.0, 0.19, 0.0, 0.2, 0.5, 0.0, 0.0])
    assert heading_success(err, sat, spec).tolist() == [True, True, False, False, False, False, False]
    # analytic: the yaw Monte Carlo's rule is this one (the same answers on the same metrics)
    assert success_of({"heading_error_final_deg": err, "saturation_fraction": sat}, spec).tolist() == \
        heading_success(err, sat, spec).tolist()


def test_depth_rule():
    # analytic: success = |final depth error| <= the band (0.25 m) AND stern-plane saturation < the limit; NaN fails.
    spec = MonteCarloSection(max_saturation_fraction=0.2)
    err = np.array([0.1, -0.25, 0.26, 0.0, np.nan])
    sat = np.array([0.0, 0.1, 0.0, 0.2, 0.0])
    assert depth_success(err, sat, 0.25, spec).tolist() == [True, True, False, False, False]


class _OffEquilibrium:
    """A model whose nominal-trim residual is zero except for one sample (the trim check's input)."""

    def __init__(self, bad: int, n: int):
        self.bad, self.n = bad, n

    def derivative(self, x, u):
        d = np.zeros((self.n, 12))
        d[self.bad, 0] = 1e-3
        return d


def test_per_sample_trim_trims_only_the_samples_off_equilibrium():
    # analytic: the nominal trim is kept where it is an equilibrium; only sample 1 (residual 1e-3 >
    # TRIM_RESIDUAL_TOL) is trimmed, on its own (the trim of that vehicle alone), so a sample's trim
    # does not depend on the other samples of its chunk.
    cfg = load_config(None)
    params = cfg.vehicle.load()
    spec = MonteCarloSection(samples=3, seed=2)
    samples = draw(params, spec)
    nominal = trim(params, np.array([spec.speed]))
    x, u, trimmed, residual = trim_samples(samples, nominal, spec.speed, _OffEquilibrium(1, 3))
    assert trimmed == 1 and residual == pytest.approx(1e-3) and residual > TRIM_RESIDUAL_TOL
    for i in (0, 2):
        np.testing.assert_array_equal(x[i], nominal.state[0])
        np.testing.assert_array_equal(u[i], nominal.inputs[0])
    own = trim(samples.params.select([1]), np.array([spec.speed]))
    np.testing.assert_array_equal(x[1], own.state[0])
    np.testing.assert_array_equal(u[1], own.inputs[0])


@pytest.fixture(scope="module")
def coupled_args():
    cfg = load_config(None)
    return (cfg.vehicle.load(), design_spec(cfg), lambda u: dive_design_spec(cfg, u),
            MonteCarloSection(samples=3, seed=5),
            ManoeuvreSpec(duration=12.0, depth_steps=((2.0, 16.0),), course_steps=((2.0, math.radians(30.0)),)))


def test_coupled_montecarlo_is_the_chunked_pipeline(coupled_args):
    # analytic: per-sample streams, per-sample trims and independent runs -> the coupled Monte Carlo
    # gives the same bytes in chunks of one sample as in one batch; its success columns are the
    # heading and depth rules applied to its own metrics.
    from auvcli.autopilot.montecarlo import run_coupled_montecarlo

    one = run_coupled_montecarlo(*coupled_args)
    split = run_coupled_montecarlo(*coupled_args, executor=Executor(chunk_size=1))
    assert split.to_pandas().to_csv() == one.to_pandas().to_csv()
    assert split.summary() == one.summary()
    df, spec, man = one.to_pandas(), coupled_args[3], coupled_args[4]
    assert len(df) == 6 and df["heading_error_final_deg"].notna().all()
    np.testing.assert_array_equal(df["heading_success"], heading_success(
        df["heading_error_final_deg"], df["heading_saturation_fraction"], spec))
    np.testing.assert_array_equal(df["depth_success"], depth_success(
        df["depth_error_final_m"], df["stern_plane_saturation_fraction"], man.depth_band, spec))


def test_study_samples_fly_from_the_one_per_sample_trim(monkeypatch):
    # analytic: the design study's per-point Monte Carlo trims its samples with the Monte Carlo's
    # one per-sample trim (once per designed point, nominal + samples, at the point's speed).
    import dataclasses

    from auvcli.montecarlo import run as mcrun
    from auvcli.study.run import run_study
    from auvcli.study.spec import StudySection

    calls = []
    real = mcrun.trim_samples

    def spy(samples, nominal, speed, model):
        calls.append((len(samples), float(speed)))
        return real(samples, nominal, speed, model)

    monkeypatch.setattr(mcrun, "trim_samples", spy)
    cfg = load_config(None)
    man = dataclasses.replace(cfg.section("simulation"), duration=6.0, dt=0.1)
    study = StudySection(pole_sets=((0.0, -0.41, -0.42), (0.0, -0.8, -0.9)), eta=(0.004,), phi=(0.02,),
                         speeds=(1.0,), mc_samples=2, mc_seed=5)
    res = run_study(cfg.vehicle.load(), study, design_spec(cfg), man, cfg.section("montecarlo"))
    assert calls == [(3, 1.0), (3, 1.0)], calls
    assert len(res.table) == 2 and (res.table["mc_samples"] == 2).all()
