"""The vehicle-model registry (auvcli.vehicle.models) and the REMUS 100 as a plant of the one loop.

Each registered model: its shipped file loads through its config-layer reader and is recognised as
its own; the registry's compiled kernel and packed rows compute the model's NumPy derivative; the
trim, the numeric linearisation and the compiled closed loop run on it with no per-vehicle case.
Expected values are *analytic* (the same equations on two executors agree to rounding; a trim
zeroes the derivative) unless labelled otherwise.
"""

from __future__ import annotations

import types

import numpy as np
import pytest
from _yaw import loop_of, yaw_runs

from auvcli.config import vehicles
from auvcli.config.scenario import load_config
from auvcli.control.design_stage import design_at_speeds
from auvcli.errors import UsageError
from auvcli.linearize import numeric
from auvcli.resources import configs_dir
from auvcli.simulate import loop as engine_loop
from auvcli.simulate.scenario import CourseProfile
from auvcli.trim import trim
from auvcli.vehicle import models
from auvcli.vehicle.plant import numba_available

MODEL_NAMES = tuple(models.MODELS)


def _params(name: str):
    m = models.get(name)
    return vehicles.load(name, configs_dir() / m.file, m.water_density)


def test_registry_lists_both_models_nps_first():
    # analytic: the two models; the NPS AUV II stays the default
    assert MODEL_NAMES == ("nps_auv_ii", "remus100") and models.DEFAULT == "nps_auv_ii"


@pytest.mark.parametrize("name", MODEL_NAMES)
def test_shipped_file_is_recognised_and_dispatched(name):
    path = configs_dir() / models.get(name).file
    assert vehicles.model_of_file(path) == name
    p = _params(name)
    assert models.for_params(p).name == name
    cm = models.compile_model(p)
    assert models.for_model(cm).name == name


def test_unknown_model_is_one_usage_line():
    with pytest.raises(UsageError, match="nps_auv_ii, remus100"):
        models.get("orca")


def test_remus_has_no_analytic_linearisation():
    models.get("nps_auv_ii").check_analytic("yaw")  # analytic: the paper's eqs. 7-9
    with pytest.raises(UsageError, match="REMUS 100.*linearize --method numeric"):
        models.get("remus100").check_analytic("yaw")


@pytest.mark.skipif(not numba_available(), reason="numba not installed")
@pytest.mark.parametrize("name", MODEL_NAMES)
def test_registry_kernel_is_the_models_derivative(name):
    p = _params(name)
    cm = models.compile_model(p)
    rng = np.random.default_rng(3)
    x = np.zeros((16, 12))
    x[:, 0] = rng.uniform(0.5, 2.0, 16)
    x[:, 1:6] = rng.uniform(-0.2, 0.2, (16, 5))
    x[:, 9:] = rng.uniform(-0.5, 0.5, (16, 3))
    u = np.column_stack([rng.uniform(-0.3, 0.3, (16, 2)), rng.uniform(30.0, 120.0, 16)])
    ref = cm.derivative(x, u)
    fast = models.for_model(cm).compiled(cm)(x, u)
    # analytic: one set of term functions on two executors (NumPy arrays, numba scalars): rounding only
    np.testing.assert_allclose(fast, ref, rtol=1e-11, atol=1e-11 * np.abs(ref).max())
    C, XS, Minv, MA = models.for_model(cm).pack(cm)
    assert C.ndim == 2 and Minv.shape[-2:] == (6, 6)


def test_every_models_terms_stamp_its_compiled_rows():
    """analytic (auvcli.jitcache): the compiled rows of every model are cached under the sources that
    dynamics_numba.py imports, transitively; each registered model's terms must be among them, or an edit
    to its equations would fly stale machine code. And the plant kernels the loop calls exist under the
    registry's names (no per-vehicle case in the plant block)."""
    import importlib
    from pathlib import Path

    from auvcli import jitcache
    from auvcli.simulate.blocks.kernels import plant as kp
    from auvcli.vehicle import dynamics_numba

    files = set(jitcache.source_files(str(Path(dynamics_numba.__file__).resolve())))
    for m in models.MODELS.values():
        assert Path(importlib.import_module(m.terms).__file__).resolve() in files, m.terms
        soa, scalar = (getattr(kp, name) for name in m.loop_kernels)
        assert {soa.py_func.__name__, scalar.py_func.__name__} == set(m.loop_kernels)


@pytest.mark.parametrize("speed", [1.0, 1.5, 2.0])
def test_remus_trim_and_numeric_linearisation(speed):
    p = _params("remus100")
    tp = trim(p, speed)
    cm = models.compile_model(p)
    # analytic: a trim is an equilibrium of the body-frame velocities
    assert np.abs(cm.derivative(tp.state, tp.inputs)[:, :6]).max() < 1e-9
    lm = numeric(p, tp).yaw()
    # analytic: psi is the integral of r (row psi = [0, cos(phi)/cos(theta), 0] ~ [0, 1, 0])
    np.testing.assert_allclose(lm.A[0, 2], [0.0, 1.0, 0.0], atol=1e-3)
    # analytic (auvcli's convention, the NPS AUV II's, for every model: remus100.m's rudder is read
    # negated): positive rudder turns to port, r_dot < 0 (tests/unit/test_input_convention.py)
    assert lm.B[0, 1, 0] < 0


@pytest.fixture(scope="module")
def remus_runs():
    cfg = load_config(None).with_vehicle("remus100")
    params = cfg.vehicle.load()
    des = design_at_speeds(params, [1.5], cfg.section("design").spec())
    runs = yaw_runs(params, des.trim, des.law, ["tanh"], course=CourseProfile((2.0,), (np.radians(10.0),)))
    return types.SimpleNamespace(params=params, des=des, runs=runs)


@pytest.mark.skipif(not numba_available(), reason="numba not installed")
def test_remus_compiled_loop_flies_the_remus_rows(remus_runs):
    dt, n = 0.05, 400
    loop, x0 = loop_of(remus_runs.runs, backend="auto", trace_every=1)
    fast = engine_loop.run(loop, x0, dt=dt, n_steps=n)
    assert fast.backend == "numba-compiled-loop"  # the fused loop ran (not a silent fallback)
    kern = engine_loop.run(loop, x0, dt=dt, n_steps=n, compiled=False)
    np_loop, _ = loop_of(remus_runs.runs, backend="numpy", trace_every=1)
    ref = engine_loop.run(np_loop, x0, dt=dt, n_steps=n, compiled=False)
    # analytic: the fused loop repeats the NumPy loop's operations on the same kernel: rounding only
    np.testing.assert_allclose(fast.x, kern.x, rtol=1e-12, atol=1e-12)
    # analytic: the REMUS 100's NumPy equations (Remus100Model.derivative) against its numba rows
    np.testing.assert_allclose(fast.x, ref.x, rtol=1e-9, atol=1e-9)
    psi = fast.x[0, 11]
    # regression-free sanity: the vehicle turned towards the 10 deg course (not the NPS AUV II's equations)
    assert 0.5 * np.radians(10.0) < psi < 1.5 * np.radians(10.0)


@pytest.mark.skipif(not numba_available(), reason="numba not installed")
def test_remus_batch_can_fly_the_soa_rows_with_the_scalar_bits(remus_runs, monkeypatch):
    """analytic: with its registry entry's loop_soa on, at B >= SOA_MIN_BATCH the REMUS 100's loop runs its SoA
    rows (the same templates and terms as the NPS AUV II's); they repeat the scalar rows' IEEE operations, so
    the states are bit for bit those of its scalar rows (the shipped entry's choice)."""
    import dataclasses

    from auvcli.simulate.blocks import plant as bp

    B = bp.SOA_MIN_BATCH
    runs = yaw_runs(remus_runs.params, remus_runs.des.trim, remus_runs.des.law, ["tanh"] * B,
                    index=np.zeros(B, int), initial_heading=np.linspace(0.0, 0.3, B),
                    course=CourseProfile((2.0,), (np.radians(10.0),)))
    loop, x0 = loop_of(runs, backend="auto")
    assert not models.get("remus100").loop_soa
    scalar = engine_loop.run(loop, x0, dt=0.05, n_steps=200)
    monkeypatch.setitem(models.MODELS, "remus100", dataclasses.replace(models.get("remus100"), loop_soa=True))
    soa = engine_loop.run(loop, x0, dt=0.05, n_steps=200)
    assert soa.backend == scalar.backend == "numba-compiled-loop"
    np.testing.assert_array_equal(soa.x, scalar.x)
    assert np.ptp(soa.x[:, 11]) > 0.1  # the runs differ (their initial headings): a batch, not one run


def test_remus_montecarlo_spread_is_its_own():
    from auvcli.montecarlo.sampling import draw
    from auvcli.vehicle.remus100 import SPREAD

    p = _params("remus100")
    spec = load_config(None).section("montecarlo")
    s = draw(p, spec, n=6, seed=4)
    assert s.params.batch_shape == (6,)
    for name, group in SPREAD:  # analytic: each parameter is its nominal times its drawn factor
        f = s.factors[name].to_numpy()
        np.testing.assert_array_equal(getattr(s.params, name), getattr(p, name) * f)
        assert np.all(np.abs(f - 1.0) <= spec.spread_of(group) + 1e-15)  # uniform +-spread
    assert p.buoyancy_ratio == 1.0 and np.all(s.params.buoyancy_ratio == 1.0)  # analytic: stays neutral
    # analytic: sample i depends on (seed, i) only
    tail = draw(p, spec, n=2, seed=4, start=4)
    np.testing.assert_array_equal(tail.factors.to_numpy(), s.factors.to_numpy()[4:])
    cm = models.compile_model(s.params)  # the batch compiles; the mass follows the density factor
    m = cm.M_RB[:, 0, 0]
    np.testing.assert_allclose(m / models.compile_model(p).M_RB[0, 0], s.factors["mass_density"].to_numpy(),
                               rtol=1e-12)


def test_water_density_rule(tmp_path):
    # analytic (the rule of Config.with_vehicle / [vehicle]): the config's rho for the config's own model,
    # else the model's default (the density its data assume)
    paper = load_config(None)
    assert paper.vehicle.water_density == 1000.0
    assert paper.with_vehicle("remus100").vehicle.water_density == 1026.0
    assert paper.with_vehicle("nps_auv_ii").vehicle.water_density == 1000.0
    cfg = tmp_path / "r.toml"
    cfg.write_text('[vehicle]\nmodel = "remus100"\n')
    own = load_config(cfg)
    assert own.vehicle.model == "remus100" and own.vehicle.water_density == 1026.0
    assert own.with_vehicle("nps_auv_ii").vehicle.water_density == 1000.0
    cfg.write_text('[vehicle]\nmodel = "remus100"\nwater_density_kg_m3 = 1020.0\n')
    assert load_config(cfg).vehicle.load().water_density == 1020.0
