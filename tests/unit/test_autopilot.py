"""The coupled autopilot on the 6-DOF model: depth design, builder, depth metrics, nonlinear manoeuvres.

Expected values are labelled: *analytic* (derivation), *published* (none: the paper has no diving
plane) or *regression* (pinned from this implementation, with the reason it is what it is).
"""

from __future__ import annotations

import dataclasses
import math
import types

import numpy as np
import pytest

from auvcli.autopilot import LoopSetup, coupled_channels, coupled_loop, depth_metrics, heading_metrics, step_reference
from auvcli.autopilot.design import glide
from auvcli.autopilot.study import ManoeuvreSpec, design_autopilot, feasible_speeds, run_study
from auvcli.config.scenario import load_config
from auvcli.config.sections.design import design_spec
from auvcli.config.sections.dive import dive_design_spec
from auvcli.simulate.loop import run

SPEEDS = (0.75, 1.5)


@pytest.fixture(scope="module")
def cfg():
    return load_config(None)


@pytest.fixture(scope="module")
def dive_at(cfg):
    return lambda u: dive_design_spec(cfg, u)


@pytest.fixture(scope="module")
def ap_design(params, cfg, dive_at):
    return design_autopilot(params, SPEEDS, design_spec(cfg), dive_at)


@pytest.fixture(scope="module")
def study(params, ap_design):
    """Every variant, sign and tanh, both speeds, 300 s (the [autopilot] defaults)."""
    return run_study(params, ap_design, ManoeuvreSpec())


@pytest.fixture(scope="module")
def long_tanh(params, ap_design):
    """tanh, 600 s: still water and the two study currents (horizontal 0.2 m/s, vertical 0.02 m/s)."""
    spec = ManoeuvreSpec(duration=600.0, switching=("tanh",))
    return run_study(params, ap_design, spec, variants=("combined", "combined, current 1", "combined, current 2"))


# --- linear depth design ------------------------------------------------------------------------

def test_depth_design_places_the_poles_and_s_is_the_left_null_vector(ap_design):
    """Analytic: Ackermann places the poles exactly (to rounding); S^T A_c = 0, |S| = 1, S[0] = S_w > 0. The
    placed poles are the asked ones paced on the plane (auvcli.control.pace: never slower than the vehicle's
    own modes); the NPS AUV II's diving plane is as fast as asked to 0.2 % (regression: s = 1.0018)."""
    from auvcli.control.pace import acted_on, pace_factor

    d = ap_design
    for i, u in enumerate(d.speed):
        placed = np.sort(np.array(d.dive_specs[i].poles))
        asked = np.sort([0.0, -0.15, -0.2, -0.3]) * u / 0.75
        s = pace_factor(acted_on(types.SimpleNamespace(A=d.dive.A[i:i + 1], states=d.dive.states)), asked)
        assert 1.0 <= s < 1.005
        np.testing.assert_allclose(placed, asked * s, rtol=1e-14)
        ev = np.linalg.eigvals(d.dive.Ac[i])
        np.testing.assert_allclose(np.sort(ev.real), placed, atol=1e-9)
        np.testing.assert_allclose(ev.imag, 0.0, atol=1e-9)
        S = d.dive.S[i]
        assert abs(np.linalg.norm(S) - 1) < 1e-12 and S[0] > 0
        np.testing.assert_allclose(S @ d.dive.Ac[i], 0.0, atol=1e-12)
        assert d.dive.K[i, -1] == pytest.approx(0.0, abs=1e-12)  # the zero pole is z's own integrator


def test_glide_rate_is_eta_over_s_z(ap_design):
    """Analytic: S^T A_c = 0 gives sigma_dot = S^T b g s = -eta s; in the glide x_dot = rate e_z, so
    S_z rate = -eta s with s = -sign(S_z): rate = eta / |S_z| (descent positive)."""
    d = ap_design
    for i in range(len(d.speed)):
        rate, _, _ = glide(d.dive, i)
        assert rate == pytest.approx(d.dive.eta[i] / abs(d.dive.S[i, -1]), rel=1e-10)
        up, _, _ = glide(d.dive, i, -1.0)
        assert up == pytest.approx(-rate, rel=1e-12)  # analytic: linear in s


# --- builder --------------------------------------------------------------------------------------

def test_channels_by_name_and_off_channel_commands_trim(params, ap_design):
    """A law with K = 0 and g = 0 commands exactly the trim input (analytic: u = u_trim - 0 + 0)."""
    d = ap_design
    ch = coupled_channels(params, d.trim, d.yaw, d.dive, switching="tanh")
    assert [c.name for c in ch] == ["yaw", "depth"] and [c.slot for c in ch] == [0, 1]
    assert ch[1].states == ("w", "q", "theta", "z") and ch[1].tracked() == (None, None, None, "z_d")
    np.testing.assert_array_equal(ch[1].gains.u_trim, d.trim.inputs[:, 1])
    np.testing.assert_array_equal(ch[1].gains.trim[:, 2], d.trim.state[:, 10])  # theta trim by name
    off = dataclasses.replace(d.dive, K=np.zeros_like(d.dive.K), switching_gain=np.zeros(2))
    B = 2
    refs = (step_reference("psi_d", 0.0, [], B, angle=True), step_reference("z_d", 10.0, [(0.0, 30.0)], B))
    loop, x0 = coupled_loop(params, d.trim, None, off, references=refs,
                            setup=LoopSetup(trace_every=1, initial_depth=10.0))
    assert [c.name for c in loop.channels] == ["depth"]
    res = run(loop, x0, dt=0.05, n_steps=20)
    np.testing.assert_array_equal(res.outputs["trace"]["cmd"][:, :, :2],
                                  np.broadcast_to(d.trim.inputs[:, :2], (21, 2, 2)))


@pytest.mark.slow
def test_propeller_commanded_and_bad_modes(params, ap_design):
    from auvcli.errors import UsageError
    from auvcli.simulate.blocks import RampReference

    d = ap_design
    ch = coupled_channels(params, d.trim, d.yaw, d.dive, propeller="commanded")
    assert ch[-1].slot == 2 and ch[-1].reference == "propeller"
    refs = (step_reference("psi_d", 0.0, [], 2, angle=True), step_reference("z_d", 10.0, [], 2),
            RampReference("propeller", d.trim.inputs[:, 2], d.trim.inputs[:, 2] * 1.1, 1.0, 0.0))
    loop, x0 = coupled_loop(params, d.trim, d.yaw, d.dive, references=refs,
                            setup=LoopSetup(propeller="commanded", trace_every=1, initial_depth=10.0))
    tr = run(loop, x0, dt=0.05, n_steps=40).outputs["trace"]
    np.testing.assert_allclose(tr["act"][-1, :, 2], d.trim.inputs[:, 2] * 1.1, rtol=1e-15)  # analytic: copied
    with pytest.raises(UsageError, match="propeller"):
        coupled_channels(params, d.trim, d.yaw, d.dive, propeller="max")
    with pytest.raises(UsageError, match="switching"):
        coupled_channels(params, d.trim, d.yaw, d.dive, switching="smooth")


@pytest.mark.slow
def test_depth_metrics_match_the_trace(params, ap_design):
    """The streaming depth metrics equal the same definitions evaluated on the recorded trace."""
    d = ap_design
    B = 2
    z = step_reference("z_d", 10.0, [(2.0, 14.0)], B)
    psi = step_reference("psi_d", 0.0, [], B, angle=True)
    loop, x0 = coupled_loop(params, d.trim, d.yaw, d.dive, references=(psi, z),
                            setup=LoopSetup(switching=["sign", "tanh"], trace_every=1, initial_depth=10.0),
                            observers=[depth_metrics(z, B), heading_metrics(psi, d.yaw, B)])
    dt, n = 0.05, 1200
    res = run(loop, x0, dt=dt, n_steps=n)
    m, tr = res.outputs["depth_metrics"], res.outputs["trace"]
    t, e = tr["t"], tr["x"][:, :, 8] - tr["z_d"]
    after = t >= 2.0
    np.testing.assert_allclose(m["depth_error_final_m"], e[-1], rtol=0, atol=0)
    np.testing.assert_allclose(m["depth_error_max_m"], np.abs(e[after]).max(axis=0), rtol=1e-15)
    np.testing.assert_allclose(m["depth_overshoot_m"], np.maximum((e[after]).max(axis=0), 0.0), rtol=1e-15)
    ds = tr["act"][:, :, 1]
    np.testing.assert_allclose(m["stern_plane_total_variation_rad"], np.abs(np.diff(ds, axis=0)).sum(axis=0),
                               rtol=1e-12)
    np.testing.assert_allclose(m["stern_plane_energy"], (ds[:-1] ** 2).sum(axis=0) * dt, rtol=1e-12)
    np.testing.assert_allclose(m["pitch_max_deg"], np.degrees(np.abs(tr["x"][:, :, 10]).max(axis=0)), rtol=1e-15)
    assert m["stern_plane_total_variation_rad"][0] > 10 * m["stern_plane_total_variation_rad"][1]  # sign chatters


# --- nonlinear coupled manoeuvres -------------------------------------------------------------------

@pytest.mark.parametrize("speed", SPEEDS)
@pytest.mark.parametrize("law", ["sign", "tanh"])
def test_combined_manoeuvre_settles_within_the_bands(study, speed, law):
    """Issue 14 (acceptance): 10 m depth step and 30 deg course step together; after settling the
    depth is within 0.1 m and the heading within 0.5 deg of the command."""
    v = lambda k: study.value(speed, law, "combined", k)  # noqa: E731
    assert math.isfinite(v("depth_settling_time_s")) and v("depth_settling_time_s") < 250.0
    assert math.isfinite(v("heading_settling_time_s")) and v("heading_settling_time_s") < 200.0
    assert abs(v("depth_error_final_m")) <= 0.1
    assert abs(v("heading_error_final_deg")) <= 0.5
    assert v("stern_plane_saturation_fraction") == 0.0  # regression: the glide needs < 12 deg of 20


def test_no_steady_depth_offset_with_tanh_in_still_water(long_tanh):
    """Analytic: in still water the trim is an equilibrium of the closed loop at z = z_d (e = 0 gives
    u = u_trim), and the linearised loop is stable, so the offset decays to 0; after 600 s what is
    left is the decaying transient (regression: ~2e-6 m at 0.75 m/s): bound 1e-3 m."""
    for u in SPEEDS:
        assert abs(long_tanh.value(u, "tanh", "combined", "depth_error_final_m")) < 1e-3
        assert abs(long_tanh.value(u, "tanh", "combined", "heading_error_final_deg")) < 1e-3


def test_constant_current_effect(long_tanh):
    """What a constant current does (water-relative velocity feedback).

    Horizontal 0.2 m/s (current 1): no depth or heading offset (analytic: a uniform horizontal current
    is a Galilean shift of the water; the hydrodynamics and the fed-back velocities are relative to
    it). Vertical 0.02 m/s downward (current 2): holding depth needs a steady climb through the water,
    which the sliding surface holds only with a depth offset (the law has no integrator). Regression
    (pinned, 600 s): +0.610 m at 0.75 m/s and +0.312 m at 1.5 m/s (deeper; ~ 1 / u0), heading unaffected."""
    for u in SPEEDS:
        assert abs(long_tanh.value(u, "tanh", "combined, current 1", "depth_error_final_m")) < 1e-3
        assert abs(long_tanh.value(u, "tanh", "combined, current 1", "heading_error_final_deg")) < 1e-3
        assert abs(long_tanh.value(u, "tanh", "combined, current 2", "heading_error_final_deg")) < 1e-3
    assert long_tanh.value(0.75, "tanh", "combined, current 2", "depth_error_final_m") == pytest.approx(0.6099,
                                                                                                       rel=0.02)
    assert long_tanh.value(1.5, "tanh", "combined, current 2", "depth_error_final_m") == pytest.approx(0.3122,
                                                                                                      rel=0.02)


def test_cross_coupling_with_and_without_the_other_channel(study):
    """Regression (pinned, tanh): the 30 deg turn sinks the vehicle by 0.029 m (0.75 m/s) / 0.111 m (1.5 m/s)
    with the stern plane at trim, and the depth channel keeps it within 0.004 m; the 10 m depth change
    turns the vehicle by < 0.002 deg without the yaw channel; roll in the turn 0.058 / 0.165 deg."""
    z_off = [study.value(u, "tanh", "turn, depth off", "depth_error_max_m") for u in SPEEDS]
    z_on = [study.value(u, "tanh", "turn", "depth_error_max_m") for u in SPEEDS]
    np.testing.assert_allclose(z_off, [0.0291, 0.1107], rtol=0.05)
    assert max(z_on) < 0.005 and all(a < b / 5 for a, b in zip(z_on, z_off, strict=True))
    psi_off = [study.value(u, "tanh", "depth change, yaw off", "heading_overshoot_deg") for u in SPEEDS]
    assert max(psi_off) < 0.002
    roll = [study.value(u, "tanh", "turn", "roll_max_deg") for u in SPEEDS]
    np.testing.assert_allclose(roll, [0.0583, 0.1651], rtol=0.05)


def test_feasible_speed_range(params, cfg, dive_at):
    """Regression: with eta proportional to u0 and the fin force ~ u0^2 the descent glide needs a
    stern plane ~ 1/u0; below ~0.7 m/s it saturates (0.6 m/s: 23 deg by the linear glide estimate)
    and the 10 m step does not settle; 0.75 and 1.5 m/s are feasible."""
    f = feasible_speeds(params, [0.6, 0.75, 1.5], design_spec(cfg), dive_at, ManoeuvreSpec(duration=300.0))
    df = f.to_pandas()
    assert df["feasible"].tolist() == [False, True, True]
    assert "saturated" in df["reason"][0] or "not settled" in df["reason"][0]
    assert f.feasible_range == (0.75, 1.5)
    # analytic: 1.5 is the grid's last speed and feasible, so it is no limit: the text says ">=" and why
    assert f.range_text() == ("0.75 - 1.5 m/s (1.5 is the scan grid's last speed ([autopilot] "
                              "feasibility_speeds_mps): feasible there, the limit lies beyond)")


def test_feasible_range_text_marks_only_the_grid_ends_it_reaches():
    """analytic: an end of the feasible block that is not the grid's end is a found limit (no mark)."""
    import pandas as pd

    from auvcli.autopilot.feasibility import Feasibility

    def text(ok):
        return Feasibility(pd.DataFrame({"speed_mps": [0.5, 1.0, 1.5, 2.0], "feasible": ok}), 10.0).range_text()

    assert text([False, True, True, False]) == "1 - 1.5 m/s"
    assert text([True, True, False, False]).startswith("0.5 - 1 m/s (0.5 is the scan grid's first speed")
    assert text([False, False, False, False]) == "none"


def test_both_planes_are_designed_at_one_trim_solved_once(params, cfg, dive_at, monkeypatch):
    """analytic: the yaw and the depth law at a speed linearise the same straight-and-level trim,
    so design_autopilot solves it once (one trim call for the yaw plane's speeds, none for the
    depth laws), and each depth law equals the depth law designed on its own at that speed
    (its own trim solve) to the trim solver's tolerance."""
    import auvcli.control.spec as spec_mod
    from auvcli.control.design_stage import design_at_speeds

    calls = []
    real = spec_mod.trim

    def counting(*a, **k):
        calls.append(np.atleast_1d(a[1]).tolist())
        return real(*a, **k)

    monkeypatch.setattr(spec_mod, "trim", counting)
    speeds = [0.75, 1.5]
    des = design_autopilot(params, speeds, design_spec(cfg), dive_at)
    assert calls == [speeds]
    monkeypatch.setattr(spec_mod, "trim", real)
    from auvcli.control.pace import pace_spec

    for k, u in enumerate(speeds):
        first = design_at_speeds(params, [u], dive_at(u))
        alone = design_at_speeds(params, [u], pace_spec(dive_at(u), first.linear)[0]).law  # paced as the autopilot
        np.testing.assert_allclose(des.dive.K[k], alone.K[0], rtol=1e-9, atol=1e-12)
        np.testing.assert_allclose(des.dive.S[k], alone.S[0], rtol=1e-9, atol=1e-12)


def test_a_trim_at_other_speeds_is_refused(params, cfg):
    """analytic: a trim solved at other speeds cannot stand in for the design's (ValueError)."""
    from auvcli.control.design_stage import design_at_speeds
    from auvcli.trim import trim

    tp = trim(params, [1.0])
    with pytest.raises(ValueError, match="trim_points are at"):
        design_at_speeds(params, [0.75], design_spec(cfg), trim_points=tp)


def test_a_model_source_with_the_three_argument_build_still_designs(params, cfg):
    """regression: ModelSource is documented as "subclass and override build"; a source written
    for build(params, speeds, plane) keeps working (trim_points is passed only when given)."""
    from auvcli.control.design_stage import design_at_speeds
    from auvcli.control.spec import NUMERIC, ModelSource

    @dataclasses.dataclass(frozen=True)
    class Old(ModelSource):
        def build(self, params, speeds, plane="yaw"):
            return NUMERIC.build(params, speeds, plane)

    spec = dataclasses.replace(design_spec(cfg), model=Old("old"))
    res = design_at_speeds(params, [0.75], spec)
    ref = design_at_speeds(params, [0.75], design_spec(cfg))
    np.testing.assert_array_equal(res.law.K, ref.law.K)
