"""Sliding-mode design (eqs. 16-28): invariants, errors, the [design] section and the design stage."""

from __future__ import annotations

import numpy as np
import pytest

from auvcli.config.reader import Table
from auvcli.config.sections.design import DesignSection, model_source, read_design, read_operating_points
from auvcli.control import smc
from auvcli.control.design_stage import design_at_speeds, design_models
from auvcli.control.spec import ANALYTIC, DesignSpec, EtaRule
from auvcli.errors import ConfigError, InfeasibleError, UsageError
from auvcli.linearize import LinearModel
from auvcli.paper import published

POLES = published.PAPER_POLES
PAPER = published.paper_design_spec()


@pytest.fixture(scope="module")
def laws(params, paper_speeds):
    """Numeric-model laws at both paper speeds with the paper's design spec."""
    return design_at_speeds(params, paper_speeds, PAPER)


def _model(A, b, speed=None) -> LinearModel:
    """A yaw-plane LinearModel from (N, 3, 3) A and (N, 3) b."""
    n = len(A)
    sp = np.arange(1, n + 1, dtype=float) if speed is None else np.atleast_1d(np.asarray(speed, float))
    return LinearModel(np.asarray(A, float), np.asarray(b, float)[..., None], ("v", "r", "psi"), ("rudder",),
                       sp, "test")


def _spec(poles=POLES, eta=0.01, phi=0.05) -> DesignSpec:
    return DesignSpec(tuple(poles), EtaRule("constant", eta), phi)


def _random_reachable(rng, n=6):
    """Random reachable yaw-like pairs (psi_dot = r row, rudder in v and r)."""
    A = np.zeros((n, 3, 3))
    A[:, :2, :2] = rng.normal(scale=0.3, size=(n, 2, 2))
    A[:, 2, 1] = 1.0
    b = np.zeros((n, 3))
    b[:, :2] = rng.normal(scale=0.05, size=(n, 2))
    return A, b


# --- invariants of the design ------------------------------------------------------------

def _check_invariants(law, poles):
    p = np.sort(np.asarray(poles))
    for i in range(len(law)):
        ev = np.sort(np.linalg.eigvals(law.Ac[i]).real)
        assert np.abs(np.linalg.eigvals(law.Ac[i]).imag).max() < 1e-8
        assert np.abs(ev - p).max() < 1e-7, f"eig(A_c) {ev} != requested poles {p}"
        # A_c is A - b K by definition (nothing substituted)
        np.testing.assert_allclose(law.Ac[i], law.A[i] - np.outer(law.b[i], law.K[i]), atol=1e-14)
        res = np.abs(law.S[i] @ law.Ac[i]).max()
        assert res < 1e-10 * max(1.0, np.abs(law.Ac[i]).max()), f"S^T A_c = {law.S[i] @ law.Ac[i]}"
        assert abs(np.linalg.norm(law.S[i]) - 1.0) < 1e-12, "|S| must be 1"
        assert law.S[i, 0] > 0, "S[0] must be positive (the paper's sign convention)"
        assert np.isclose(law.S_dot_b[i], law.S[i] @ law.b[i], rtol=1e-14)
        assert np.isclose(law.switching_gain[i], -law.eta[i] / law.S_dot_b[i], rtol=1e-14)


def test_invariants_at_the_paper_speeds(laws):
    """Analytic: eig(A_c) = poles; S^T A_c = 0; |S| = 1; S[0] > 0; g = -eta / S'b > 0."""
    law = laws.law
    _check_invariants(law, POLES)
    assert np.all(law.switching_gain > 0), law.switching_gain
    np.testing.assert_allclose(law.closed_loop_eigenvalues().real, [sorted(POLES, reverse=True)] * 2, atol=1e-7)


@pytest.mark.parametrize("poles", [(0.0, -0.41, -0.42), (-1.0, 0.0, -0.2), (0.0, -2.0, -0.05)])
def test_invariants_for_random_reachable_pairs(poles):
    rng = np.random.default_rng(42)
    A, b = _random_reachable(rng)
    law = smc.design(_model(A, b), _spec(poles))
    _check_invariants(law, poles)


def test_sliding_variable_obeys_the_reaching_law(laws):
    """Analytic (eqs. 17-20 with f = 0, x_d_dot = 0): on the design model, with the tanh law,
    sigma_dot = S^T (A x + b u(x)) = -eta tanh(sigma / phi) exactly (the -K x part cancels
    because S^T A_c = 0)."""
    law = laws.law
    x = np.random.default_rng(2).normal(scale=0.1, size=(50, len(law), 3))
    u = law.rudder(x, "tanh")
    assert u.shape == (50, len(law))
    xdot = np.einsum("nij,knj->kni", law.A, x) + law.b[None] * u[..., None]
    sig_dot = np.einsum("kni,ni->kn", xdot, law.S)
    want = -law.eta * np.tanh(law.sigma(x) / law.phi)
    assert np.abs(sig_dot - want).max() < 1e-12, "sigma_dot != -eta tanh(sigma / phi)"
    us = law.rudder(x, "sign")
    sd = np.einsum("kni,ni->kn", np.einsum("nij,knj->kni", law.A, x) + law.b[None] * us[..., None], law.S)
    np.testing.assert_allclose(sd, -law.eta * np.sign(law.sigma(x)), atol=1e-12)


def test_unreachable_pair_is_infeasible():
    """A decoupled pair (rudder only on v, v independent of r and psi) is not reachable."""
    A = np.array([[-0.1, 0.0, 0.0], [0.0, -0.2, 0.0], [0.0, 1.0, 0.0]])
    with pytest.raises(InfeasibleError, match="impossible|reachable|zero"):
        smc.design(_model([A], [[0.02, 0.0, 0.0]]), _spec())
    with pytest.raises(InfeasibleError):
        smc.design(_model([A], [np.zeros(3)]), _spec())


def test_unreachable_vehicle_through_the_design_stage(params):
    """No rudder authority (every rudder derivative 0) -> b = 0 -> InfeasibleError (CLI exit 3).

    (With only Y_dr = N_dr = 0 the surge drag X_drdr still couples the rudder into v, r through
    the 1e-10 surge-sway mass coupling: reachable in theory, with gains of 1e7.)"""
    q = params.replace(derivatives={"Ydr": 0.0, "Ndr": 0.0, "Xdrdr": 0.0, "Xrdr": 0.0, "Xvdr": 0.0})
    with pytest.raises(InfeasibleError):
        design_at_speeds(q, [0.75], PAPER)


@pytest.mark.parametrize("poles", [(0.0, -0.4), (0.0, -0.4, -0.5, -0.6), (-0.1, -0.41, -0.42), (0.0, 0.41, -0.42),
                                   (0.0, 0.0, -0.4), (0.0, -0.4, -0.4), (0.0, float("nan"), -0.4)])
def test_bad_poles_are_usage_errors(poles):
    with pytest.raises(UsageError, match="poles"):
        smc.validate_poles(poles)


@pytest.mark.parametrize(("kw", "needle"), [({"eta": -0.002}, "eta"), ({"eta": 0.0}, "eta"),
                                            ({"phi": -0.01}, "phi"), ({"phi": float("nan")}, "phi")])
def test_bad_eta_phi_are_usage_errors(kw, needle):
    with pytest.raises(UsageError, match=needle):
        _spec(**kw)


def test_poles_must_fit_the_model(yaw_numeric):
    with pytest.raises(UsageError, match="poles: need 3"):
        smc.design(yaw_numeric, _spec((0.0, -0.4, -0.5, -0.6)))


def test_law_text_is_in_the_eq28_form(laws):
    t = laws.law.law_text(0)
    assert t.startswith("u_rudder = -[") and "tanh([" in t and "x / 0.01)" in t, t
    assert f"{laws.law.switching_gain[0]:.4f}" in t
    assert "sign([" in laws.law.law_text(1, "sign")


# --- the [design] and [operating_points] sections ------------------------------------------

def _read(reader, data: dict):
    return reader(Table(data, "cfg.toml", reader.__name__.removeprefix("read_")), None)


def test_design_section_defaults_are_generic_and_usable(params):
    """An empty [design] gives the section's documented defaults (not declared), and its spec designs."""
    d = _read(read_design, {})
    assert d == DesignSection()
    spec = d.spec()
    assert spec.model.name == "numeric" and spec.plane == "yaw"
    law = design_at_speeds(params, [1.0], spec).law
    _check_invariants(law, spec.poles)
    ops = _read(read_operating_points, {})
    assert len(ops.speeds) >= 1 and all(s > 0 for s in ops.speeds)


def test_shipped_paper_config_declares_the_papers_inputs():
    """regression: configs/paper.toml states the paper's design inputs (section 5) explicitly."""
    from auvcli.config.scenario import load_config
    from auvcli.config.sections.design import design_spec

    spec = design_spec(load_config(None))
    assert spec.source == "[design] section"
    assert (spec.poles, spec.phi, spec.delta_f_bound) == (PAPER.poles, PAPER.phi, PAPER.delta_f_bound)
    assert spec.eta == PAPER.eta and spec.model == PAPER.model


def test_proportional_eta_rule_gives_the_papers_eta():
    """published (section 5): eta = 0.002 at 0.75 m/s and 0.004 at 1.5 m/s, exactly, from one rule."""
    rule = EtaRule("proportional", 0.002, 0.75)
    for s, e in published.PAPER_ETA.items():
        assert float(rule(s)) == e, f"eta at {s} m/s"
    np.testing.assert_allclose(rule(np.array([0.75, 1.5, 3.0])), [0.002, 0.004, 0.008], rtol=1e-15)
    assert rule(np.ones((2, 3))).shape == (2, 3)
    assert rule.text == "eta = 0.002 * u0 / 0.75 m/s"


def test_constant_eta_rule():
    d = _read(read_design, {"eta_rule": "constant", "eta_ref": 0.003})
    rule = d.spec().eta
    assert float(rule(0.75)) == 0.003 and float(rule(1.5)) == 0.003
    np.testing.assert_array_equal(rule([0.5, 2.0]), [0.003, 0.003])
    assert rule.text == "eta = 0.003 (constant)"
    with pytest.raises(UsageError, match="eta rule"):
        EtaRule("quadratic", 0.002)


@pytest.mark.parametrize(
    ("data", "key"),
    [
        ({"poles": [0.0, -0.4]}, "design.poles"),                 # wrong count
        ({"poles": [-0.1, -0.41, -0.42]}, "design.poles"),        # no zero pole
        ({"poles": [0.0, 0.41, -0.42]}, "design.poles"),          # positive pole
        ({"poles": [0.0, -0.4, -0.4]}, "design.poles"),           # repeated
        ({"poles": "0,-0.41,-0.42"}, "design.poles"),             # wrong type
        ({"phi": 0.0}, "design.phi"),
        ({"eta_ref": -0.002}, "design.eta_ref"),
        ({"eta_rule": "quadratic"}, "design.eta_rule"),
        ({"model": "linmod"}, "design.model"),
        ({"delta_f_bound": -1.0}, "design.delta_f_bound"),
        ({"eta": 0.002}, "design.eta"),                           # unknown key
    ],
)
def test_bad_design_section(data, key):
    with pytest.raises(ConfigError) as ei:
        _read(read_design, data)
    assert ei.value.file == "cfg.toml" and ei.value.key == key, (ei.value.file, ei.value.key, str(ei.value))


@pytest.mark.parametrize("data", [{"speeds_mps": []}, {"speeds_mps": [0.75, -1.0]}, {"speeds_mps": [0.75, 0.75]},
                                  {"speeds_mps": 0.75}, {"speed": [1.0]}])
def test_bad_operating_points(data):
    with pytest.raises(ConfigError, match="operating_points"):
        _read(read_operating_points, data)


# --- the design stage ----------------------------------------------------------------------

def test_design_stage_batch_equals_loop(params, laws):
    for i, s in enumerate(laws.speed):
        one = design_at_speeds(params, [s], PAPER)
        np.testing.assert_allclose(one.law.K[0], laws.law.K[i], rtol=1e-10)
        np.testing.assert_allclose(one.law.S[0], laws.law.S[i], rtol=1e-10)
        assert one.law.eta[0] == laws.law.eta[i]


def test_design_stage_models_and_overrides(params):
    spec = PAPER.replace(eta=0.003, phi=0.02, poles=(0.0, -0.3, -0.5), model=ANALYTIC)
    an = design_at_speeds(params, [0.75, 1.5], spec)
    assert an.model == "analytic" and an.trim is not None
    np.testing.assert_array_equal(an.law.eta, [0.003, 0.003])
    assert np.all(an.law.phi == 0.02) and an.eta_rule == "command line"
    _check_invariants(an.law, (0.0, -0.3, -0.5))
    pr = design_at_speeds(None, [0.75], PAPER.replace(model=model_source("printed-eq10")))
    np.testing.assert_array_equal(pr.linear.A[0], published.matrix("eq10.A"))
    np.testing.assert_array_equal(pr.linear.B[0, :, 0], published.vector("eq10.b"))
    assert pr.trim is None
    with pytest.raises(UsageError, match="0.75"):
        design_models(None, [1.5], model_source("printed-eq10"))
    with pytest.raises(UsageError, match="model"):
        model_source("linmod")
    with pytest.raises(UsageError, match="vehicle"):
        design_models(None, [0.75], ANALYTIC)


def test_design_stage_refuses_speeds_without_trim(params):
    with pytest.raises(InfeasibleError, match="rpm"):
        design_at_speeds(params, [2.5], PAPER)


def test_eq22_check_against_the_declared_bound(params):
    """Eq. 22, eta > |S| |Delta f| (|S| = 1): strictly true when eta exceeds the bound; the
    paper's own point (eta = 0.002 = bound at 0.75 m/s) is an equality, which is reported as
    such (the strict condition does not hold), not rounded into a pass."""
    r = design_at_speeds(params, [0.75, 1.5], PAPER)
    assert r.delta_f_bound == 0.002  # published: the paper's declared bound (section 5)
    assert r.eq22_status(0) == "equality" and not r.eq22_holds[0]
    assert r.eq22_status(1) == "holds" and r.eq22_holds[1]
    low = design_at_speeds(params, [1.5], PAPER.replace(eta=0.001))
    assert low.eq22_status(0) == "fails" and low.eq22_margin[0] < 0
    rec = r.record(1)
    for k in ("speed_mps", "poles", "K", "Ac", "S", "S_dot_b", "switching_gain", "eta", "phi",
              "eq22_holds", "delta_f_bound", "model"):
        assert k in rec, k


def test_rows_and_stacks_of_a_remus_law_keep_its_passengers():
    """The REMUS 100's yaw law has the passenger v (A[r, v] = A[psi, v] = 0): a slice of its rows
    (``rows``: the sweep's chunks) and a stack of single-speed laws (``stack_laws``: the study's and the
    autopilot's per-speed designs) keep the passenger and the shared poles and names, and each row field is
    the rows of the originals (analytic: slicing and concatenating rows)."""
    from auvcli.config.scenario import load_config
    from auvcli.config.sections.design import design_spec

    cfg = load_config(None).with_vehicle("remus100")
    law = design_at_speeds(cfg.vehicle.load(), [1.0, 1.5, 2.0], design_spec(cfg)).law
    assert law.passengers == ("v",)
    part = law.rows(slice(1, 3))
    back = smc.stack_laws([law.index(0), part])
    for got in (part, back, law.index(2)):
        assert (got.passengers, got.states, got.plane, got.input_name) == \
            (law.passengers, law.states, law.plane, law.input_name)
        np.testing.assert_array_equal(got.poles, law.poles)
    for k in smc.ROW_FIELDS:
        np.testing.assert_array_equal(getattr(part, k), getattr(law, k)[1:3], err_msg=k)
        np.testing.assert_array_equal(getattr(back, k), getattr(law, k), err_msg=k)
    assert "passengers" in back.record(1) and back.passenger_text(1)
