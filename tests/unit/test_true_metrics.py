"""The metrics score the TRUE tracking error, not the error the (biased) sensors show the channels.

The heading and depth metrics (:class:`~auvcli.simulate.blocks.TrackingMetrics`,
:class:`~auvcli.simulate.blocks.depth.DepthMetrics`) form ``wrap(psi - psi_d)`` and ``z - z_d`` from the
true state the observers receive; the channels see the measured one. With a constant heading bias b
and depth bias d and no noise, a tanh law in still water drives the MEASURED errors to 0, so the true
ones settle at -b and -d (analytic: psi_m = psi + b -> psi_d gives psi - psi_d = -b; likewise z).
Expected values are labelled *analytic* or *regression*.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from auvcli.autopilot import LoopSetup, coupled_loop, depth_metrics, heading_metrics, step_reference
from auvcli.autopilot.study import ManoeuvreSpec, design_autopilot, feasible_speeds, run_study
from auvcli.config.scenario import load_config
from auvcli.config.sections.design import design_spec
from auvcli.config.sections.dive import dive_design_spec
from auvcli.simulate.blocks.sensors import STREAMS, StateSensor
from auvcli.simulate.loop import run
from auvcli.simulate.sensor_spec import SensorsSpec
from auvcli.vehicle.dynamics import STATE_NAMES

SPEEDS = (0.75, 1.5)
B_HEAD = math.radians(5.0)  # constant heading bias, rad
D_DEPTH = 1.0  # constant depth bias, m
PSI, Z = STATE_NAMES.index("psi"), STATE_NAMES.index("z")


@pytest.fixture(scope="module")
def cfg():
    return load_config(None)


@pytest.fixture(scope="module")
def dive_at(cfg):
    return lambda u: dive_design_spec(cfg, u)


@pytest.fixture(scope="module")
def ap_design(params, cfg, dive_at):
    return design_autopilot(params, SPEEDS, design_spec(cfg), dive_at)


def _wrap(a):
    """The channel's wrap to [-pi, pi) (the same operations)."""
    return np.remainder(a + math.pi, 2 * math.pi) - math.pi


def _hold_loop(params, d, sensors: tuple):
    """Both speeds, tanh, course 0 and depth 10 m held from on target, with the given sensor stage."""
    B = len(SPEEDS)
    psi = step_reference("psi_d", 0.0, [], B, angle=True)
    z = step_reference("z_d", 10.0, [], B)
    loop, x0 = coupled_loop(params, d.trim, d.yaw, d.dive, references=(psi, z),
                            setup=LoopSetup(switching="tanh", trace_every=1, initial_depth=10.0),
                            observers=[heading_metrics(psi, d.yaw, B), depth_metrics(z, B)])
    return dataclasses.replace(loop, sensors=sensors), x0


def _biased_sensors(B: int) -> tuple:
    """A noise-free heading sensor with bias B_HEAD and a depth sensor with bias D_DEPTH (sampled every step)."""
    seeds = np.zeros(B, np.int64)
    return (StateSensor(("psi",), (0.0,), (0.0,), 1000.0, seeds, STREAMS["ahrs"], bias=(B_HEAD,), name="ahrs"),
            StateSensor(("z",), (0.0,), (0.0,), 1000.0, seeds, STREAMS["depth"], bias=(D_DEPTH,), name="depth"))


@pytest.mark.slow
@pytest.mark.parametrize("compiled", [True, False], ids=["fused loop", "numpy loop"])
def test_reported_final_errors_are_the_true_ones_under_a_constant_bias(params, ap_design, compiled):
    loop, x0 = _hold_loop(params, ap_design, _biased_sensors(len(SPEEDS)))
    res = run(loop, x0, dt=0.05, n_steps=4000, compiled=compiled)  # 200 s
    hm, dm, tr = res.outputs["metrics"], res.outputs["depth_metrics"], res.outputs["trace"]
    true_psi = _wrap(tr["x"][-1, :, PSI] - tr["psi_d"][-1])
    true_z = tr["x"][-1, :, Z] - tr["z_d"][-1]
    # analytic: the metrics are the definitions on the true state (the same operations: the same bits)
    np.testing.assert_array_equal(hm["heading_error_final_deg"], np.degrees(true_psi))
    np.testing.assert_array_equal(dm["depth_error_final_m"], true_z)
    # analytic: the channels null the measured errors, so the true ones settle at -b and -d
    np.testing.assert_allclose(tr["yaw.error"][-1], 0.0, atol=1e-3)  # measured heading error, rad
    np.testing.assert_allclose(tr["depth.error"][-1], 0.0, atol=1e-3)  # measured depth error, m
    np.testing.assert_allclose(hm["heading_error_final_deg"], -math.degrees(B_HEAD), atol=0.06)
    np.testing.assert_allclose(dm["depth_error_final_m"], -D_DEPTH, atol=1e-3)
    # analytic: 5 deg and 1 m outside the 0.5 deg and 0.1 m bands at the end: not settled
    assert np.isnan(hm["settling_time_s"]).all() and np.isnan(dm["depth_settling_time_s"]).all()


def test_without_sensors_the_true_error_is_the_channels_error_bit_for_bit(params, ap_design):
    B = len(SPEEDS)
    psi = step_reference("psi_d", 0.0, [(2.0, math.radians(30.0))], B, angle=True)
    z = step_reference("z_d", 10.0, [(2.0, 14.0)], B)
    loop, x0 = coupled_loop(params, ap_design.trim, ap_design.yaw, ap_design.dive, references=(psi, z),
                            setup=LoopSetup(switching="tanh", trace_every=1, initial_depth=10.0),
                            observers=[heading_metrics(psi, ap_design.yaw, B), depth_metrics(z, B)])
    assert loop.sensors == ()
    res = run(loop, x0, dt=0.05, n_steps=800)
    tr = res.outputs["trace"]
    # analytic: without sensors the metrics' error and the channel's error signal are the same bits
    np.testing.assert_array_equal(res.outputs["metrics"]["heading_error_final_deg"], np.degrees(tr["yaw.error"][-1]))
    np.testing.assert_array_equal(res.outputs["depth_metrics"]["depth_error_final_m"], tr["depth.error"][-1])


def test_autopilot_study_reports_the_true_final_errors_with_biased_sensors(params, ap_design):
    sensors = SensorsSpec(heading_bias=math.radians(10.0), depth_bias=2.0)  # std of the per-run draws
    spec = ManoeuvreSpec(duration=100.0, switching=("tanh",), sensors=sensors)
    st = run_study(params, ap_design, spec, variants=("combined",))
    true_psi = np.degrees(_wrap(st.x[-1, :, PSI] - st.psi_d[-1]))
    true_z = st.x[-1, :, Z] - st.z_d[-1]
    # analytic: the study's table is the definitions on the true state (its traces keep every sample)
    np.testing.assert_array_equal(st.runs["heading_error_final_deg"].to_numpy(), true_psi)
    np.testing.assert_array_equal(st.runs["depth_error_final_m"].to_numpy(), true_z)
    # analytic: a 10 deg / 2 m bias std leaves true errors far outside the bands (the sensor-seen ones
    # were within them before this fix)
    assert np.abs(true_psi).max() > 1.0 and np.abs(true_z).max() > 0.2


def test_feasibility_scan_flies_ideal_sensors(params, cfg, dive_at):
    spec = ManoeuvreSpec(duration=120.0)
    biased = dataclasses.replace(spec, sensors=SensorsSpec(heading_bias=math.radians(10.0), depth_bias=2.0))
    ideal = feasible_speeds(params, SPEEDS, design_spec(cfg), dive_at, spec)
    seen = feasible_speeds(params, SPEEDS, design_spec(cfg), dive_at, biased)
    # analytic: a design property does not depend on the sensors: the same table, bit for bit
    assert seen.sensors == "ideal" and ideal.sensors == "ideal"
    assert seen.table.equals(ideal.table)


@pytest.mark.slow
def test_coupled_montecarlo_scores_the_true_errors_with_biased_sensors(cfg, dive_at):
    # analytic: with noise-free sensors whose only error is each run's constant heading bias b_i and depth
    # bias d_i (unfiltered), the channels settle the MEASURED errors where the ideal-sensor runs settle the
    # true ones; so each sample's reported final error is its ideal one minus (b_i, d_i). The biases are the
    # sensors' own draws (seed of sample j: seed * 1_000_003 + j, the generator of the sensor kernels).
    from auvcli.autopilot.montecarlo import run_coupled_montecarlo
    from auvcli.montecarlo.spec import MonteCarloSection
    from auvcli.simulate.blocks.kernels.sensors import normals

    zero = {k: 0.0 for k in ("attitude_noise", "roll_pitch_bias", "rate_noise", "rate_bias", "depth_noise",
                             "dvl_noise", "dvl_bias", "dvl_water_noise", "dvl_water_bias", "position_noise")}
    sensors = SensorsSpec(heading_bias=math.radians(3.0), depth_bias=0.5, filter=False, **zero)
    mc = MonteCarloSection(samples=3, seed=5)
    man = ManoeuvreSpec(duration=200.0, depth_steps=((2.0, 16.0),), course_steps=((2.0, math.radians(30.0)),),
                        switching=("tanh",))
    args = (cfg.vehicle.load(), design_spec(cfg), dive_at, mc)
    ideal = run_coupled_montecarlo(*args, man).to_pandas()
    seen = run_coupled_montecarlo(*args, dataclasses.replace(man, sensors=sensors)).to_pandas()
    seeds = np.array([(5 * 1_000_003 + j) % 2**62 for j in range(3)], np.int64)
    draws = np.zeros((3, 1))
    normals(seeds, 16 * STREAMS["ahrs"] + 2, -1, draws)  # psi: the AHRS's third column
    b = math.radians(3.0) * draws[:, 0]
    normals(seeds, 16 * STREAMS["depth"], -1, draws)
    d = 0.5 * draws[:, 0]
    assert np.abs(b).max() > math.radians(0.5) and np.abs(d).max() > 0.1  # draws large enough to see
    j = seen["sample"].to_numpy(int)  # rows: every law of each sample
    assert (ideal["sample"].to_numpy(int) == j).all()
    np.testing.assert_allclose(seen["heading_error_final_deg"] - ideal["heading_error_final_deg"], -np.degrees(b[j]),
                               atol=0.05)
    np.testing.assert_allclose(seen["depth_error_final_m"] - ideal["depth_error_final_m"], -d[j], atol=5e-3)
    # analytic: the tolerances the summary states are the ones the success rule applies, the sensors' bias
    # allowance (navigation_band) included and given apart
    nav = (1.5, math.radians(9.0))
    res = run_coupled_montecarlo(*args, dataclasses.replace(man, sensors=sensors, navigation_band=nav))
    s, t = res.summary(), res.to_pandas()
    assert s["depth_tolerance_m"] == pytest.approx(man.depth_band + 1.5)
    assert s["heading_tolerance_deg"] == pytest.approx(math.degrees(mc.heading_tolerance) + 9.0)
    assert s["sensor_bias_allowance"] == pytest.approx({"depth_m": 1.5, "heading_deg": 9.0})
    ok_h = (np.abs(t["heading_error_final_deg"]) <= s["heading_tolerance_deg"]) & (
        t["heading_saturation_fraction"] < s["max_saturation_fraction"])
    assert (t["heading_success"] == ok_h).all()


def test_the_flown_bands_grow_by_three_sensor_bias_stds():
    # analytic: an autopilot holds the heading and depth it measures, so its true final error includes the
    # per-run bias draw (std b): the bands of the flown runs are the settling bands + 3 b (99.7 % of the
    # draws); on true signals (--ideal-sensors) and in the feasibility scan the bands are the configured ones
    from auvcli.config.sections.sensors import NAVIGATION_BIAS_FACTOR, autopilot_with_sensors
    from auvcli.resources import configs_dir

    cfg = load_config(configs_dir() / "autopilot.toml")
    sen = cfg.section("sensors")
    man = autopilot_with_sensors(cfg)
    assert NAVIGATION_BIAS_FACTOR == 3.0
    assert man.navigation_band == (3.0 * sen.depth_bias, 3.0 * sen.heading_bias)
    assert man.bands == (man.depth_band + 3.0 * sen.depth_bias, man.heading_band + 3.0 * sen.heading_bias)
    assert math.degrees(man.bands[1]) == pytest.approx(0.5 + 3.0 * 1.0)  # the shipped 0.5 deg, 1 deg heading bias
    ideal = autopilot_with_sensors(cfg, ideal=True)
    assert ideal.sensors is None and ideal.navigation_band == (0.0, 0.0)
