"""The sliding-mode laws of :mod:`auvcli.control.laws` (issue 24 item 3) against their own equations.

The plant of the analytic tests is a double integrator psi_dot = r, r_dot = u + d(t) (states named as
the yaw plane's so the channel tracks psi_d = 0), designed through the one design path
(:func:`auvcli.control.laws.design_law`) and flown by the law's own kernel, sample-and-hold every h,
the plant integrated exactly between samples (u held, d integrated in closed form).
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from auvcli.control import laws
from auvcli.control.spec import DesignSpec, EtaRule
from auvcli.linearize import LinearModel
from auvcli.simulate.blocks import FixedGains, SlidingModeChannel
from auvcli.simulate.blocks.laws import SlidingLawChannel
from auvcli.simulate.kernel import KernelContext
from auvcli.simulate.law_channels import law_channel

C = 2.0  # the surface's pole: sigma ~ C psi + r
A_D, W_D = 0.5, 2.0  # d(t) = a sin(w t): |d_dot| <= a w = 1 rad/s (L_u)
D0 = 0.3  # constant disturbance, input units


def _model() -> LinearModel:
    A = np.array([[[0.0, 1.0], [0.0, 0.0]]])
    return LinearModel(A, np.array([[[0.0], [1.0]]]), ("psi", "r"), ("rudder",), np.array([1.0]), "test")


def _spec(eta: float = 1.0, phi: float = 0.05) -> DesignSpec:
    return DesignSpec((0.0, -C), EtaRule("constant", eta), phi, 0.0, plane="yaw")


def _channel(ld: laws.LawDesign, **over) -> object:
    law = ld.plane_law()
    gains = FixedGains(law.K.copy(), law.S.copy(), law.switching_gain.copy(), law.phi.copy(), np.zeros(1),
                       np.zeros((1, 2)))
    base = SlidingModeChannel(("psi", "r"), gains, np.zeros(1, np.int64), np.zeros(1), law.eta.copy(), 0)
    ch = law_channel(ld, base)
    return dataclasses.replace(ch, **over) if over else ch


def _fly(ch, d, T: float, h: float, x0=(1.0, 0.0)) -> dict:
    """Fly channel ``ch`` on the double integrator; ``d(t0, h)`` gives the disturbance's exact
    contribution (to r, to psi) over a sample. Per sample: t, psi, r, u, sigma."""
    kctx = KernelContext(1, h, int(round(T / h)), ("psi", "r"), None, np.array([x0]), np.zeros((1, 3)),
                         names=["psi_d"])
    k = ch.kernel(kctx)
    V, io, CW = np.zeros(len(kctx.names)), np.zeros((3, 3)), np.zeros((1, 3))
    sig = kctx.names.index(f"{ch.name}.sigma")
    x = np.array([x0], float)
    n = int(round(T / h))
    out = {k_: np.empty(n) for k_ in ("t", "psi", "r", "u", "sigma")}
    for s in range(n):
        t = s * h
        k.step(*k.data, 0, t, x, 0, V, io, CW)
        u = io[0, 0]
        out["t"][s], out["psi"][s], out["r"][s], out["u"][s], out["sigma"][s] = t, x[0, 0], x[0, 1], u, V[sig]
        dr, dpsi = d(t, h)  # exact: u held over the sample
        x[0] = (x[0, 0] + x[0, 1] * h + u * h * h / 2 + dpsi, x[0, 1] + u * h + dr)
    return out


def _sine(t0: float, h: float) -> tuple[float, float]:
    """d = a sin(w t) integrated over [t0, t0 + h]: into r, and twice into psi."""
    c0, s0, c1, s1 = math.cos(W_D * t0), math.sin(W_D * t0), math.cos(W_D * (t0 + h)), math.sin(W_D * (t0 + h))
    return A_D / W_D * (c0 - c1), A_D / W_D * (h * c0 - (s1 - s0) / W_D)


def _constant(t0: float, h: float) -> tuple[float, float]:
    return D0 * h, D0 * h * h / 2


# --- super-twisting ---------------------------------------------------------------------------

def _sta(rate_bound: float = A_D * W_D) -> laws.LawDesign:
    return laws.design_law("sta", _model(), None, _spec(), laws.LawTuning(rate_bound=rate_bound))


def test_sta_gains_satisfy_the_moreno_osorio_condition():
    # analytic: k1 = c1 L^(1/2), k2 = m (L + 2 L^2 / k1^2) with m > 1: condition MO holds with margin
    # (m - 1) (L + 2 L^2 / k1^2); L = |S^T b| L_u on the design model
    ld = _sta()
    L = abs(ld.design.law.S_dot_b[0]) * A_D * W_D
    assert ld.L[0] == pytest.approx(L, rel=1e-15)
    mg = laws.sta_margins(ld.k1, ld.k2, ld.L)
    t = laws.LawTuning()
    assert mg["mo"][0] == pytest.approx((t.k2_margin - 1) * (L + 2 * L ** 2 / ld.k1[0] ** 2), rel=1e-12)
    assert mg["necessary"][0] > mg["mo"][0] > 0
    _, gamma = laws.sta_lyapunov(ld.k1[0], ld.k2[0], ld.L[0])
    assert gamma > 0
    # and fails for k2 just below the bound (the determinant of Q(L) changes sign there)
    k2_bad = 0.99 * (L + 2 * L ** 2 / ld.k1[0] ** 2)
    assert laws.sta_lyapunov(ld.k1[0], k2_bad, L)[1] < 0
    assert math.isinf(laws.sta_time_bound(ld.k1[0], k2_bad, L, 1.0, 0.0))
    # analytic: the channel's per-row gains are the design's: k1, k2 and 1 / (S^T b) (no integral terms)
    ex = ld.extras_rows()
    assert ex["k1"].tolist() == ld.k1.tolist() and ex["k2"].tolist() == ld.k2.tolist()
    assert ex["inv_sb"].tolist() == (1.0 / ld.design.law.S_dot_b).tolist() and not ex["k_z"].any()


def test_sta_reaches_sigma_and_sigma_dot_zero_within_the_lyapunov_bound():
    # analytic (Moreno & Osorio 2012, constant from P of the module docstring of auvcli.control.laws):
    # with |Delta_dot| <= L, sigma = sigma_dot = 0 after at most T = 2 V(zeta_0)^(1/2) / gamma, and stays.
    # Sampled every h with the implicit law, in the band the command is -sigma_k / h and the unknown
    # disturbance moves sigma by h Delta over a sample: |sigma| <= h max|Delta| (+ O(h^2)), and
    # |sigma_k+1 - sigma_k| / h = |Delta_k - Delta_k-1| <= h L (analytic, SlidingLawChannel docstring).
    ld = _sta()
    h = 1e-3
    S0, Sb = ld.design.law.S[0, 0], ld.design.law.S_dot_b[0]
    T = laws.sta_time_bound(ld.k1[0], ld.k2[0], ld.L[0], S0 * 1.0, 0.0)
    assert 0.5 < T < 200.0, T
    out = _fly(_channel(ld), _sine, T + 5.0, h)
    s = out["sigma"]
    after = out["t"] >= T
    band = 1.05 * h * abs(Sb) * A_D
    assert np.abs(s[after]).max() < band, (np.abs(s[after]).max(), band)
    assert np.abs(np.diff(s[after]) / h).max() < 1.05 * h * ld.L[0] + 1e-9  # sigma_dot = 0 to O(h)
    reached = out["t"][np.flatnonzero(np.abs(s) >= band)[-1] + 1]
    assert reached < T  # the bound holds (it is conservative: reached well before T)
    assert abs(s[0]) > 0.5  # it started away from the surface


def test_sta_with_k2_below_the_disturbance_rate_does_not_hold_sigma_zero():
    # analytic: k2 > L is necessary: v can follow -Delta only at the rate k2, and Delta's rate reaches L;
    # with k2 = 0.3 L sigma leaves 0 every half period of d (|sigma| well above the 1e-5 of the gains
    # that satisfy the condition)
    ld = _sta()
    ch = _channel(ld, k2=np.array([0.3 * ld.L[0]]))
    out = _fly(ch, _sine, 30.0, 1e-3)
    late = out["t"] > 15.0
    assert np.abs(out["sigma"][late]).max() > 1e-3, np.abs(out["sigma"][late]).max()


def test_sta_kernel_is_the_implicit_law_on_hand_samples():
    # analytic (SlidingLawChannel docstring): p = sigma + h v; |p| <= h^2 k2: sigma~ = 0, s = p / (h^2 k2);
    # else s = sign p, w = (-h k1 + (h^2 k1^2 + 4 (|p| - h^2 k2))^(1/2)) / 2, sigma~ = s w^2;
    # u = -K e + (sigma~ - sigma) / (h S^T b); v += -h k2 s. Samples: far from the surface, then in the
    # band |p| <= h^2 k2.
    ld = _sta()
    law = ld.plane_law()
    K, S, Sb = law.K[0], law.S[0], law.S_dot_b[0]
    k1, k2 = ld.k1[0], ld.k2[0]
    h = 0.05
    ch = _channel(ld)
    kctx = KernelContext(1, h, 10, ("psi", "r"), None, np.zeros((1, 2)), np.zeros((1, 3)), names=["psi_d"])
    k = ch.kernel(kctx)
    V, io, CW = np.zeros(len(kctx.names)), np.zeros((3, 3)), np.zeros((1, 3))
    v = 0.0
    for x in ([0.3, -0.1], [-0.02, 0.01], [1e-6, -2e-6]):
        X = np.array([x])
        k.step(*k.data, 0, 0.0, X, 0, V, io, CW)
        e = np.array(x)
        sigma = S @ e
        p = sigma + h * v
        if abs(p) <= h * h * k2:
            st, s = 0.0, p / (h * h * k2)
        else:
            s = math.copysign(1.0, p)
            w = (-h * k1 + math.sqrt(h * h * k1 * k1 + 4 * (abs(p) - h * h * k2))) / 2
            st = s * w * w
        want = -K @ e + (st - sigma) / (h * Sb)
        assert io[0, 0] == pytest.approx(want, rel=1e-9, abs=1e-12)  # cancellation in (sigma~ - sigma) / h
        v = v - h * k2 * s
        assert k.data[-1][0, 5] == pytest.approx(v, rel=1e-9, abs=1e-12)
    assert abs(st) == 0.0  # the last sample was in the band (the branch is covered)


# --- integral sliding mode -------------------------------------------------------------------------

def test_ismc_has_no_offset_where_the_boundary_layer_law_keeps_one():
    # analytic: smc at equilibrium (r = 0): g tanh(sigma / phi) = -d, sigma = S_0 psi, so
    # psi_ss = phi artanh(-d / g) / S_0 (~ -phi d / (g S_0)); ismc: z_dot = psi = 0 at any equilibrium
    spec = _spec(eta=1.0, phi=0.05)
    smc = laws.design_law("smc", _model(), None, spec)
    ismc = laws.design_law("ismc", _model(), None, spec, laws.LawTuning(integral_pole=-0.5))
    g, S0 = smc.design.law.switching_gain[0], smc.design.law.S[0, 0]
    want = 0.05 * math.atanh(-D0 / g) / S0
    o_smc = _fly(_channel(smc), _constant, 40.0, 0.01)
    o_ismc = _fly(_channel(ismc), _constant, 40.0, 0.01)
    assert o_smc["psi"][-1] == pytest.approx(want, rel=1e-3)
    assert abs(want) > 5e-3  # the offset the integral removes is real
    assert abs(o_ismc["psi"][-1]) < 1e-3 * abs(want), o_ismc["psi"][-1]


def test_ismc_kernel_is_its_equations_on_hand_samples():
    # analytic: sigma = S^T e + s_z z, u = -K^T e - k_z z + g tanh(sigma / phi), z_{k+1} = z_k + psi_k h
    # while |sigma| < 3 phi (held in the reaching phase: the last sample, far from the surface)
    ismc = laws.design_law("ismc", _model(), None, _spec(eta=1.0, phi=0.05), laws.LawTuning(integral_pole=-0.5))
    law = ismc.design.law
    K, S, g, phi = law.K[0], law.S[0], law.switching_gain[0], law.phi[0]
    assert law.states == ("psi", "r", "int_psi")
    h = 0.1
    ch = _channel(ismc)
    kctx = KernelContext(1, h, 10, ("psi", "r"), None, np.zeros((1, 2)), np.zeros((1, 3)), names=["psi_d"])
    k = ch.kernel(kctx)
    V, io, CW = np.zeros(len(kctx.names)), np.zeros((3, 3)), np.zeros((1, 3))
    z = 0.0
    held = 0
    for x in ([0.04, -0.05], [0.06, 0.02], [-0.01, 0.0], [0.3, -0.1], [0.05, -0.02]):
        k.step(*k.data, 0, 0.0, np.array([x]), 0, V, io, CW)
        ea = np.array([*x, z])
        want = -K @ ea + g * math.tanh((S @ ea) / phi)
        assert io[0, 0] == pytest.approx(want, rel=1e-12, abs=1e-15)
        if abs(S @ ea) < 3 * phi:
            z += x[0] * h
        else:
            held += 1
    assert k.data[2][0, 9] == pytest.approx(z, rel=1e-12)  # the kernel's integrator (run[:, 9])
    assert held == 1 and abs(S[2] * z) > 1e-4  # both branches ran, and the integral acts in the law


# --- registry and selection ----------------------------------------------------------------------

def test_all_expands_to_every_law_and_unknown_names_are_one_line():
    from auvcli.errors import UsageError
    from auvcli.mission.run import LAWS
    from auvcli.mission.spec import check_laws

    assert laws.expand("all") == laws.LAWS == LAWS == ("smc", "ismc", "sta", "pid")
    assert check_laws("all", LAWS) == list(LAWS)
    assert check_laws("sta,pid", LAWS) == ["sta", "pid"]
    with pytest.raises(UsageError, match="--laws"):
        check_laws("smc,bogus", LAWS)
    for typo in ("smc,", ",pid", "smc,,pid", ""):  # an empty item is refused in one line, not dropped
        with pytest.raises(UsageError, match="--laws: .*an empty item") as ei:
            check_laws(typo, LAWS)
        assert "\n" not in str(ei.value)
    with pytest.raises(UsageError, match="law"):
        SlidingLawChannel(None, "nope", *([np.zeros(1)] * 4))


@pytest.mark.slow
@pytest.mark.parametrize("law", ["ismc", "sta"])
def test_follow_compiled_loop_equals_numpy_loop(params, law):
    # regression (1e-12): the law's kernel flown by the fused compiled loop and by the NumPy loop's
    # adapter gives the same trajectory (one definition of the equations, two schedulers)
    from auvcli.mission.run import follow_loops
    from auvcli.mission.spec import AutopilotSpec, GuidanceSpec, MissionSpec
    from auvcli.simulate.loop import run

    ms = [MissionSpec(((0.0, 0.0, 5.0), (200.0, 50.0, 12.0), (300.0, 200.0, 8.0)), 10.0, 1.5, None, 200.0,
                      guidance=GuidanceSpec("alos"), autopilot=AutopilotSpec(record_every=0.05))]
    fl = follow_loops(params, ms, laws=[law], heading_offset=0.4)
    outs = [run(fl.loops[law], fl.x0, dt=fl.dt, n_steps=1200, compiled=c) for c in (True, False)]
    assert "compiled" in outs[0].backend and "compiled" not in outs[1].backend
    np.testing.assert_allclose(outs[0].x, outs[1].x, rtol=0, atol=1e-10)
    a, b = outs[0].outputs["trace"], outs[1].outputs["trace"]
    np.testing.assert_allclose(a["cmd"], b["cmd"], rtol=0, atol=1e-12)
    assert np.ptp(a["cmd"][:, 0, 0]) > 1e-2  # the rudder works (the comparison is not vacuous)


# --- configuration ------------------------------------------------------------------------------

MISSION = """
[mission]
waypoints = [[0, 0, 5], [100, 0, 5], [100, 100, 20]]
speed_mps = 1.5
[mission.autopilot]
"""


@pytest.mark.parametrize("extra, needles", [
    ("yaw_integral_pole = 0.1", ("mission.autopilot.yaw_integral_pole", "< 0")),
    ("depth_disturbance_rate_bound_radps = 0", ("mission.autopilot.depth_disturbance_rate_bound_radps", "> 0")),
    ("sta_k2_margin = 1.0", ("mission.autopilot.sta_k2_margin", "> 1")),
])
def test_bad_autopilot_law_keys_are_one_line(tmp_path, extra, needles):
    from auvcli.config.sections.mission import load_mission
    from auvcli.errors import ConfigError

    p = tmp_path / "m.toml"
    p.write_text(MISSION + extra + "\n")
    with pytest.raises(ConfigError) as ei:
        load_mission(p)
    msg = str(ei.value)
    assert "\n" not in msg and "m.toml" in msg and all(n in msg for n in needles), msg


def test_autopilot_law_keys_reach_the_designs(tmp_path):
    # analytic: L = |S^T b| L_u with the stated L_u; the ISMC's extra pole is a closed-loop eigenvalue
    from auvcli.config.sections.mission import load_mission

    p = tmp_path / "m.toml"
    p.write_text(MISSION + "yaw_disturbance_rate_bound_radps = 0.2\ndepth_integral_pole = -0.07\n"
                 "sta_k1_factor = 2.0\n")
    ap = load_mission(p).autopilot
    assert ap.yaw_laws == laws.LawTuning(-0.17, 0.2, 2.0, laws.DEFAULT_K2_MARGIN)  # the mission's default pole
    assert ap.depth_laws.integral_pole == -0.07 and ap.depth_laws.k1_factor == 2.0
    sta = laws.design_law("sta", _model(), None, _spec(), ap.yaw_laws)
    assert sta.L[0] == pytest.approx(abs(sta.design.law.S_dot_b[0]) * 0.2, rel=1e-15)
    assert sta.k1[0] == pytest.approx(2.0 * math.sqrt(sta.L[0]), rel=1e-15)
    ismc = laws.design_law("ismc", _model(), None, _spec(), ap.depth_laws)
    assert np.min(np.abs(ismc.design.law.closed_loop_eigenvalues()[0] + 0.07)) < 1e-9


@pytest.mark.parametrize("text, needle", [
    ('law = "pid"', "design.law"),
    ("disturbance_rate_bound_radps = -1", "design.disturbance_rate_bound_radps"),
])
def test_design_law_keys(tmp_path, text, needle):
    from auvcli.config.scenario import load_config
    from auvcli.errors import ConfigError
    from auvcli.resources import configs_dir

    vehicle = configs_dir() / "vehicles" / "nps_auv_ii.toml"
    p = tmp_path / "c.toml"
    p.write_text(f'[vehicle]\nfile = "{vehicle}"\n[design]\n{text}\n')
    with pytest.raises(ConfigError) as ei:
        load_config(p)
    msg = str(ei.value)
    assert "\n" not in msg and "c.toml" in msg and needle in msg, msg
    p.write_text(f'[vehicle]\nfile = "{vehicle}"\n[design]\nlaw = "sta"\nsta_k1_factor = 3\n')
    sec = load_config(p).section("design")
    assert sec.law == "sta" and sec.tuning.k1_factor == 3.0


def test_ismc_depth_has_no_offset_in_a_vertical_current_where_smc_keeps_one(params):
    # analytic: a constant 0.1 m/s vertical current is a constant disturbance on the z row of the depth
    # plane; at an equilibrium of the ismc depth law z_int_dot = e_z = 0 (bound 0.05 m, the issue's
    # target, after 250 s on a level leg), while the boundary-layer law keeps an offset until ALOS's vertical
    # estimate (its pitch feed-forward, adaptation gain 0.001) has converged (regression: 0.68 m with the leg's
    # elevation alone, 0.10 m after 200-250 s with pi_v + alpha_hat; > 0.05 m asserted)
    from auvcli.mission.spec import CurrentSpec, GaussMarkovSpec, GuidanceSpec, MissionSpec

    cur = CurrentSpec("constant", GaussMarkovSpec(0.0), GaussMarkovSpec(0.0), GaussMarkovSpec(0.1))
    m = MissionSpec(((0.0, 0.0, 10.0), (1000.0, 0.0, 10.0)), 10.0, 1.5, None, 250.0, GuidanceSpec("alos"),
                    transient=0.0, current=cur)
    from auvcli.mission.run import run_follow

    r = run_follow(params, [m], laws=("smc", "ismc"))
    vt = r.refs["los.vertical_track"]
    last = r.t > 200.0
    e_smc = np.abs(vt[last, r.run_index("smc", 0)]).max()
    e_ismc = np.abs(vt[last, r.run_index("ismc", 0)]).max()
    assert e_ismc < 0.05, e_ismc
    assert e_smc > 0.05, e_smc
    assert r.designs["ismc"]["depth"]["law"] == "ismc"  # the run's JSON names its law


@pytest.mark.slow
def test_autopilot_study_flies_the_new_laws_beside_the_paper_law(params):
    # One batch mixes laws per run (one SlidingLawChannel per plane). regression (1e-12): its tanh runs are
    # the runs of a tanh-only batch; analytic: with a 0.1 m/s vertical current (a constant disturbance on the
    # z row) the ismc depth step settles with no offset (< 0.05 m, the target; the band 0.1 m is
    # reached), the boundary-layer law keeps one (> 0.3 m measured 1.85 m)
    from auvcli.autopilot.study import design_autopilot, run_study
    from auvcli.config.scenario import load_config
    from auvcli.config.sections.design import design_spec
    from auvcli.config.sections.dive import dive_design_spec
    from auvcli.resources import configs_dir

    cfg = load_config(configs_dir() / "autopilot.toml")
    spec = dataclasses.replace(cfg.section("autopilot"), speeds=(1.5,), current_ned=(0.0, 0.0, 0.1))
    design = design_autopilot(params, spec.speeds, design_spec(cfg), lambda u: dive_design_spec(cfg, u))
    mixed = run_study(params, design, dataclasses.replace(spec, switching=("tanh", "ismc", "sta")),
                      variants=("depth change",)).runs
    alone = run_study(params, design, dataclasses.replace(spec, switching=("tanh",)), variants=("depth change",)).runs
    cols = ["depth_error_final_m", "stern_plane_total_variation_rad", "heading_error_final_deg"]
    np.testing.assert_allclose(mixed[mixed.switching == "tanh"][cols].to_numpy(float), alone[cols].to_numpy(float),
                               rtol=0, atol=1e-12)
    row = mixed.set_index("switching")
    assert abs(row.loc["ismc", "depth_error_final_m"]) < 0.05
    assert np.isfinite(row.loc["ismc", "depth_settling_time_s"])
    assert abs(row.loc["tanh", "depth_error_final_m"]) > 0.3


@pytest.mark.parametrize("law", ["ismc", "sta"])
def test_study_flies_the_design_law_at_every_point(tmp_path, law):
    # regression: [design] law reaches every point of the study (its JSON names it); the points still
    # settle (feasible) with the law's own channel, and their metrics differ from the paper law's
    import sys
    from pathlib import Path

    sys.path.insert(0, str(Path(__file__).parent))
    from test_scaleout_sweep_study import STUDY

    from auvcli.config.scenario import load_config
    from auvcli.config.sections.design import design_spec
    from auvcli.study.run import run_study

    p = tmp_path / "study.toml"
    p.write_text(STUDY)
    cfg = load_config(p)
    args = (cfg.vehicle.load(), cfg.section("study"), design_spec(cfg), cfg.section("simulation"),
            cfg.section("montecarlo"))
    base = run_study(*args).to_pandas()
    got = run_study(*args, law=law)
    t = got.to_pandas()
    assert got.summary()["design"]["law"] == law
    assert t["feasible"].sum() >= 1
    both = t["feasible"] & base["feasible"]
    assert not np.allclose(t.loc[both, "rudder_total_variation_rad"], base.loc[both, "rudder_total_variation_rad"])
    from auvcli.report.study_report import render

    page = render(got, got.summary(), {})
    assert f"({law}) on the " in page.split("</h1>")[0]  # the law in the header, then the vehicle
    assert ("come from <code>[design] disturbance_rate_bound_radps" in page) == (law == "sta")


def test_a_per_plane_pair_flies_one_law_in_each_plane(params):
    # analytic: "sta/ismc" is the yaw plane of sta and the depth plane of ismc: the yaw channel of its loop is
    # the yaw channel of the sta loop, the depth channel that of the ismc loop (same blocks, same gains),
    # and its design record takes each plane from its own law
    from auvcli.errors import UsageError
    from auvcli.mission.run import LAWS, follow_loops
    from auvcli.mission.spec import AutopilotSpec, GuidanceSpec, MissionSpec, check_laws

    assert check_laws("sta/ismc,pid", LAWS) == ["sta/ismc", "pid"]
    for bad in ("sta/sta", "pid/smc", "sta/ismc/smc", "sta/"):
        with pytest.raises(UsageError, match="per-plane pair") as ei:
            check_laws(bad, LAWS)
        assert "\n" not in str(ei.value)
    ms = [MissionSpec(((0.0, 0.0, 5.0), (200.0, 50.0, 12.0)), 10.0, 1.5, None, 50.0, guidance=GuidanceSpec("alos"),
                      autopilot=AutopilotSpec())]
    fl = follow_loops(params, ms, laws=["sta", "ismc", "sta/ismc"])
    pair, sta, ismc = (fl.loops[k].channels for k in ("sta/ismc", "sta", "ismc"))
    assert tuple(np.atleast_1d(pair[0].law)) == ("sta",) and tuple(np.atleast_1d(pair[1].law)) == ("ismc",)
    for mine, theirs in ((pair[0], sta[0]), (pair[1], ismc[1])):
        for key in ("k1", "k2", "surface_ki", "inv_sb"):
            assert np.array_equal(getattr(mine, key), getattr(theirs, key)), key
        assert np.array_equal(mine.base.gains.K, theirs.base.gains.K)
        assert np.array_equal(mine.base.gains.S, theirs.base.gains.S)
    assert not np.array_equal(pair[0].base.gains.K, ismc[0].base.gains.K)  # not the ismc yaw plane


def test_autopilot_switching_all_flies_every_law(tmp_path):
    # analytic: [autopilot] switching = "all" is every law autopilot flies, as follow --laws all
    from auvcli.config.scenario import load_config
    from auvcli.config.sections.autopilot import AUTOPILOT_LAWS
    from auvcli.resources import configs_dir

    p = tmp_path / "a.toml"
    vehicle = (configs_dir() / "vehicles" / "nps_auv_ii.toml").as_posix()
    p.write_text(f'[vehicle]\nfile = "{vehicle}"\n[autopilot]\nswitching = "all"\n')
    assert load_config(p).section("autopilot").switching == AUTOPILOT_LAWS == ("tanh", "sign", "ismc", "sta")
