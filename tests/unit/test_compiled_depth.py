"""The compiled form of DepthMetrics (auvcli.simulate.compiled) against the NumPy block, the reference.

The coupled yaw + depth autopilot loop (auvcli.autopilot.build.coupled_loop: two sliding-mode
channels on different states, saturated rudder and stern plane, step references, heading and
depth metrics, recorder) flies on the compiled loop with no fallback, and equals the NumPy loop:
the compiled loop repeats the NumPy loop's operations in the same order, so every depth and
heading metric agrees within 1e-12 relative (NaN where NumPy gives NaN) and every state and
signal within 1e-12 of its series' peak (analytic: same arithmetic, only libm vs NumPy's
tanh/sin/cos may differ by an ulp; no tolerance to tune).
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from _close import frames_close, series_close  # tests/unit/_close.py (pytest puts this folder on sys.path)

from auvcli.autopilot import LoopSetup, coupled_loop, depth_metrics, heading_metrics, step_reference
from auvcli.autopilot.study import ManoeuvreSpec, design_autopilot, run_study
from auvcli.config.scenario import load_config
from auvcli.config.sections.design import design_spec
from auvcli.config.sections.dive import dive_design_spec
from auvcli.simulate import compiled
from auvcli.simulate import loop as engine_loop
from auvcli.simulate.blocks.depth import DEPTH_METRIC_KEYS
from auvcli.simulate.law_channels import take_rows as _take
from auvcli.vehicle.plant import numba_available

pytestmark = pytest.mark.skipif(not numba_available(), reason="numba not installed")

RTOL = 1e-12
DT = 0.05
N_STEPS = 400  # 20 s


@pytest.fixture(scope="module")
def ap_design(params):
    cfg = load_config(None)
    return design_autopilot(params, (0.75, 1.5), design_spec(cfg), lambda u: dive_design_spec(cfg, u))


def _series_close(a, b, name):
    series_close(a, b, name, RTOL)


def _metrics_close(a: dict, b: dict):
    assert list(a) == list(b)
    for k in a:
        x, y = np.asarray(a[k], float), np.asarray(b[k], float)
        assert np.asarray(a[k]).dtype == np.asarray(b[k]).dtype, k
        assert np.array_equal(np.isnan(x), np.isnan(y)) and np.array_equal(np.isinf(x), np.isinf(y)), k
        f = np.isfinite(x)
        np.testing.assert_allclose(y[f], x[f], rtol=RTOL, atol=0.0, err_msg=k)


# (speed index, switching, course steps, depth steps, current NED m/s)
RUNS = [
    (0, "tanh", [(2.0, math.radians(30.0))], [(2.0, 20.0)], (0.0, 0.0, 0.0)),  # both steps at once
    (1, "sign", [(2.0, math.radians(30.0))], [(2.0, 20.0)], (0.0, 0.2, 0.0)),  # ... in a cross current
    (0, "sign", [(3.0, math.radians(-45.0))], [], (0.0, 0.0, 0.0)),  # depth command never changes
    (1, "tanh", [], [(1.0, 14.0), (6.0, 4.0)], (0.0, 0.0, 0.02)),  # two depth changes (up last)
]


def _loop(params, d):
    idx = np.array([r[0] for r in RUNS])
    B = len(RUNS)
    on = np.zeros(B, bool)
    yaw, dive = _take(d.yaw, idx, on), _take(d.dive, idx, on)
    tp = d.trim.select(idx)
    course = step_reference("psi_d", 0.0, [r[2] for r in RUNS], B, angle=True)
    depth = step_reference("z_d", 10.0, [r[3] for r in RUNS], B)
    obs = [heading_metrics(course, yaw, B), depth_metrics(depth, B, settling_band=0.1)]
    setup = LoopSetup(switching=[r[1] for r in RUNS], current_ned=np.array([r[4] for r in RUNS]), trace_every=1,
                      initial_depth=10.0)
    return coupled_loop(params, tp, yaw, dive, references=[course, depth], setup=setup, observers=obs)


@pytest.fixture(scope="module")
def flown(params, ap_design):
    cl, x0 = _loop(params, ap_design)
    x0[[0, 3], 2] += 0.3  # heave 0.3 m/s off trim at t = 0: the stern plane saturates in runs 0 and 3
    ref = engine_loop.run(cl, x0, dt=DT, n_steps=N_STEPS, compiled=False)
    compiled._NOTICES.clear()
    fast = engine_loop.run(cl, x0, dt=DT, n_steps=N_STEPS)
    return cl, ref, fast


def test_coupled_autopilot_loop_has_a_compiled_form(flown, capsys):
    """Every block of the autopilot loop (two channels, saturating actuator, step references,
    heading and depth metrics, recorder) is compiled: no fallback notice, the compiled backend ran."""
    cl, _, fast = flown
    assert compiled._unsupported(cl) is None
    compiled._NOTICES.clear()
    r = engine_loop.run(cl, np.asarray(fast.outputs["trace"]["x"][0]), dt=DT, n_steps=3)
    assert r.backend == fast.backend == "numba-compiled-loop"
    assert "no compiled form" not in capsys.readouterr().err
    assert not any("no compiled form" in n for n in compiled._NOTICES)


def test_depth_metrics_equal_the_numpy_block(flown):
    """Each depth metric within 1e-12 relative of the NumPy DepthMetrics, NaN where it is NaN
    (analytic: the same accumulator updates in the same order)."""
    _, ref, fast = flown
    a, b = ref.outputs["depth_metrics"], fast.outputs["depth_metrics"]
    assert tuple(a) == DEPTH_METRIC_KEYS
    _metrics_close(a, b)
    _metrics_close(ref.outputs["metrics"], fast.outputs["metrics"])  # the heading metrics too
    # what the comparison exercised (each would be a different value if the compiled update were wrong)
    sat = a["stern_plane_saturation_fraction"]
    assert np.all(sat[[0, 3]] > 0) and np.all(sat[[1, 2]] == 0)  # the stern plane hit its limit (runs 0, 3)
    assert np.isnan(a["depth_settling_time_s"]).any()  # a 10 m step is not settled after 20 s
    assert np.isfinite(a["depth_settling_time_s"]).any()  # ... the turn-only run stays in its band
    assert a["stern_plane_reversals"][2] > 100  # regression: the sign law chatters the stern plane
    assert np.all(a["stern_plane_energy"] > 0) and np.all(a["stern_plane_total_variation_rad"] > 0)
    # analytic: with no depth change (run 2) the overshoot is max |e| over the whole run
    assert a["depth_overshoot_m"][2] == a["depth_error_max_m"][2]
    # analytic: run 3's last change is 10 m upwards (e > 0 is too deep), so its overshoot is
    # max(0, -e) after t = 6 s, below its max |e| there
    assert 0 <= a["depth_overshoot_m"][3] < a["depth_error_max_m"][3]


def test_states_and_signals_equal_the_numpy_loop(flown):
    """States, commands, references and both channels' signals within 1e-12 of each series'
    peak (analytic, as above)."""
    _, ref, fast = flown
    tr, tf = ref.outputs["trace"], fast.outputs["trace"]
    assert list(tr) == list(tf)
    for key in tr:
        _series_close(tr[key], tf[key], key)
    np.testing.assert_array_equal(fast.x, tf["x"][-1])
    z = tr["x"][:, :, 8]
    assert np.ptp(z[:, 0]) > 1.0 and np.ptp(tr["x"][:, 0, 11]) > math.radians(5)  # it dived and turned


def _spy(monkeypatch) -> list:
    """Backends of the compiled runs from now on (compiled_runner hands out compiled.run_compiled)."""
    seen: list = []
    real = compiled.run_compiled

    def spy(*a, **kw):
        r = real(*a, **kw)
        seen.append(r.backend)
        return r

    monkeypatch.setattr(compiled, "run_compiled", spy)
    return seen


@pytest.mark.slow
def test_run_study_on_the_compiled_loop_equals_the_numpy_loop(params, ap_design, monkeypatch):
    """The study's own builder (run_study: every variant incl. channels off and the study
    currents, sign and tanh, both speeds) with a commanded propeller ramp: the per-run metrics
    table and the traces equal those of the NumPy loop (analytic, as above)."""
    u_trim = float(ap_design.trim.inputs[0, 2])
    spec = ManoeuvreSpec(duration=15.0, depth_steps=((2.0, 18.0),), course_steps=((2.0, math.radians(30.0)),),
                         propeller="commanded", propeller_speed=1.2 * u_trim, propeller_time=4.0)
    compiled._NOTICES.clear()
    seen = _spy(monkeypatch)
    fast = run_study(params, ap_design, spec)
    assert seen == ["numba-compiled-loop"] and not any("no compiled form" in n for n in compiled._NOTICES)
    monkeypatch.setattr(engine_loop, "COMPILED_LOOPS", [])
    ref = run_study(params, ap_design, spec)
    assert len(ref.runs) == 2 * 2 * 7
    frames_close(ref.runs, fast.runs, RTOL)
    for f in ("x", "act", "psi_d", "z_d"):
        _series_close(getattr(ref, f), getattr(fast, f), f)
    prop = ref.act[:, 0, 2]
    assert prop[-1] == pytest.approx(1.2 * u_trim) and prop[0] == pytest.approx(u_trim)  # analytic: the ramp


def test_coupled_montecarlo_on_the_compiled_loop_equals_the_numpy_loop(params, monkeypatch):
    """The coupled Monte Carlo (random vehicles: per-run model parameters, random currents and
    heading errors, divergence flagged) flies compiled and its per-sample table equals the NumPy
    loop's within 1e-12 relative (analytic, as above)."""
    from auvcli.autopilot.montecarlo import run_coupled_montecarlo
    from auvcli.montecarlo.spec import MonteCarloSection

    cfg = load_config(None)
    args = (params, design_spec(cfg), lambda u: dive_design_spec(cfg, u), MonteCarloSection(samples=3, seed=5),
            ManoeuvreSpec(duration=12.0, depth_steps=((2.0, 16.0),), course_steps=((2.0, math.radians(30.0)),)))
    compiled._NOTICES.clear()
    seen = _spy(monkeypatch)
    fast = run_coupled_montecarlo(*args).to_pandas()
    assert seen == ["numba-compiled-loop"] and not any("no compiled form" in n for n in compiled._NOTICES)
    monkeypatch.setattr(engine_loop, "COMPILED_LOOPS", [])
    ref = run_coupled_montecarlo(*args).to_pandas()
    assert len(ref) == 6
    assert ref["stern_plane_total_variation_rad"].min() > 0  # the depth channel worked in every run
    frames_close(ref, fast, RTOL)
