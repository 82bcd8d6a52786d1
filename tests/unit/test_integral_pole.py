"""The ismc integral pole against the held-surface condition (:mod:`auvcli.control.integral`).

The plant: a yaw plane (v, r, psi) whose yaw moment does not depend on sway (A[r, v] = 0), with the
REMUS 100's numbers at 1.5 m/s rounded (from its linearisation: a_v = -0.052, a_vr = -0.74, a_rr = -1.0,
b = (0.128, -0.793)), and the example mission's poles -0.41, -0.42.
"""

from __future__ import annotations

import dataclasses
import types

import numpy as np
import pytest

from auvcli.control import laws
from auvcli.control.integral import held_margin, held_zeros, integral_pole
from auvcli.control.spec import DesignSpec, EtaRule
from auvcli.errors import InfeasibleError
from auvcli.linearize import LinearModel

A_V, A_VR, A_RR, B_V, B_R = -0.052, -0.74, -1.0, 0.128, -0.793
POLES = (0.0, -0.41, -0.42)


def _yaw(a_v: float = A_V) -> LinearModel:
    A = np.array([[[a_v, A_VR, 0.0], [0.0, A_RR, 0.0], [0.0, 1.0, 0.0]]])
    return LinearModel(A, np.array([[[B_V], [B_R], [0.0]]]), ("v", "r", "psi"), ("rudder",), np.array([1.5]), "test")


def _spec() -> DesignSpec:
    return DesignSpec(POLES, EtaRule("constant", 0.05), 0.01, 0.0, plane="yaw")


def _ismc(pole: float, a_v: float = A_V) -> laws.LawDesign:
    return laws.design_law("ismc", _yaw(a_v), None, _spec(), laws.LawTuning(integral_pole=pole))


def _fixed(pole: float, a_v: float = A_V):
    """The augmented design at exactly ``pole`` (no rule), as design_law made it before the rule."""
    from auvcli.control.design_stage import design_on

    spec = dataclasses.replace(_spec(), poles=(*POLES, pole))
    return design_on(laws.augmented(_yaw(a_v), "psi"), None, spec)


def test_held_zeros_are_the_zeros_of_the_surface_transfer_function():
    # analytic: S^T (sI - A)^{-1} b = det(sI - A + b S^T) / det(sI - A) - 1, so the zeros are the roots of
    # poly(A - b S^T) - poly(A) (an independent route to the same numbers)
    law = _fixed(-0.17).law
    A, b, S = law.A[0, :3, :3], law.b[0, :3], law.S[0, :3]
    num = np.poly(A - np.outer(b, S)) - np.poly(A)
    expect = np.sort_complex(np.roots(np.trim_zeros(num, "f")))
    assert np.allclose(np.sort_complex(held_zeros(A, b, S)), expect, atol=1e-9)


@pytest.mark.parametrize("pole", [-0.17, -0.1, -0.05, -0.02])
def test_product_of_held_zeros_is_the_harmonic_sum_rule(pole):
    # analytic (module docstring): with A[r, v] = 0 the product of the two held zeros is
    # P (sum 1/|p_i| - 1/|a_v|), P = prod |p_i| over -0.41, -0.42 and the integral pole
    law = _fixed(pole).law
    z = held_zeros(law.A[0, :3, :3], law.b[0, :3], law.S[0, :3])
    p = np.array([0.41, 0.42, -pole])
    assert np.prod(z).real == pytest.approx(np.prod(p) * (np.sum(1 / p) - 1 / abs(A_V)), rel=1e-7)
    # analytic: a zero in the right half plane exactly when the product is negative (1/|a_v| > sum 1/|p|)
    assert (np.max(z.real) > 0) == (1 / abs(A_V) > np.sum(1 / p))


def test_requested_pole_kept_when_the_condition_holds():
    # analytic: at -0.05 the held zeros are -0.82 and -0.058 (<= -0.05); the design is the requested one
    ld = _ismc(-0.05)
    assert ld.tuning.integral_pole == -0.05 and not ld.replaced
    assert held_margin(ld.design.law, 3) <= 0
    assert np.array_equal(ld.design.law.K, _fixed(-0.05).law.K)  # the same arithmetic, bit for bit
    assert "integral_pole_asked" not in ld.record() and not any("re-placed" in x for x in ld.lines())


def test_fast_sway_mode_keeps_the_mission_pole():
    # analytic: a_v = -0.3: sum 1/|p| = 10.7 s > 1/|a_v| = 3.3 s, no zero in the right half plane; the
    # held zeros (no slower than -0.17) keep the requested pole
    ld = _ismc(-0.17, a_v=-0.3)
    assert ld.tuning.integral_pole == -0.17 and not ld.replaced


def test_rhp_held_zero_re_places_the_pole_at_the_unobservable_sway_mode():
    # analytic: at -0.17 one held zero is +0.21 1/s (1/|a_v| = 19.2 s > 10.7 s); the rule re-places p_I
    # at the boundary max Re z = p_I, which with A[r, v] = 0 is p_I = a_v: there the surface drops v
    # (S_v = 0, the sway mode is left where it is) and a_v itself is a held zero
    bad = _fixed(-0.17).law
    assert np.max(held_zeros(bad.A[0, :3, :3], bad.b[0, :3], bad.S[0, :3]).real) == pytest.approx(0.206, abs=2e-3)
    ld = _ismc(-0.17)
    assert ld.replaced and ld.asked_pole == -0.17
    assert ld.tuning.integral_pole == pytest.approx(A_V, rel=1e-9)
    assert float(ld.design.law.poles[-1]) == ld.tuning.integral_pole
    assert held_margin(ld.design.law, 3) <= 0
    assert abs(ld.design.law.S[0, 0]) < 1e-9
    assert held_margin(_fixed(ld.tuning.integral_pole * (1 + 1e-6)).law, 3) > 0  # the fastest that holds
    assert ld.record()["integral_pole_asked"] == -0.17
    assert ld.record()["integral_pole"] == ld.tuning.integral_pole
    assert any("re-placed from -0.17" in x for x in ld.lines())


def test_no_pole_satisfies_the_condition_is_infeasible():
    # regression: a design whose held zeros never get faster than p_I (a fake: zeros pinned at +1) exits 3
    def fake(p):
        A = np.array([[[1.0, 0.0], [0.0, -1.0]]])
        law = types.SimpleNamespace(A=A, b=np.array([[0.0, 1.0]]), S=np.array([[1.0, 1.0]]), poles=np.array([0.0, p]))
        return types.SimpleNamespace(law=law)

    with pytest.raises(InfeasibleError, match="no integral pole"):
        integral_pole(fake, -0.1, 2)


@pytest.fixture(scope="module")
def remus_params():
    from auvcli.config import vehicles
    from auvcli.config.scenario import configs_dir
    from auvcli.vehicle import models

    entry = models.get("remus100")
    return vehicles.load("remus100", configs_dir() / entry.file, entry.water_density)


def test_remus_follow_design_re_places_the_yaw_integral_pole_and_its_boundary_layer(remus_params):
    # analytic: the REMUS 100's yaw plane has A[r, v] ~ 0, so the re-placed pole is its own sway mode
    # A[v, v] (-0.052 1/s), and the balance rule's phi = eta / lambda uses that pole (the slowest asked)
    from auvcli.mission.run import _designs
    from auvcli.mission.spec import AutopilotSpec

    ap = AutopilotSpec()
    out = _designs(remus_params, np.array([1.5]), ap, ("smc", "ismc"), None)
    ld, layers = out[6]["ismc"][0], out[-1]
    a_v = float(ld.design.law.A[0, 0, 0])
    assert abs(ld.design.law.A[0, 1, 0]) < 1e-12 and a_v == pytest.approx(-0.052, abs=1e-3)
    assert ld.asked_pole == ap.yaw_laws.integral_pole == -0.17
    assert ld.tuning.integral_pole == pytest.approx(a_v, rel=1e-9)
    assert layers["ismc", "yaw"].lam == pytest.approx(abs(a_v), rel=1e-9)
    assert not out[6]["ismc"][1].replaced  # depth (paced): held zeros -1.04 +- 0.47j <= -0.28, kept


def test_remus_example_mission_finishes_with_ismc():
    # regression (2026-12-24, this branch): before the rule ismc ran out of time (cross-track RMS 8.49 m,
    # rudder TV 72 rad, at the limit 41 % of the time); measured now 2569 s, 2.22 m, z_e 0.032 m, 3.49 rad.
    # Bounds: about 2x the measured values
    from auvcli.api.studies import follow
    from auvcli.config.scenario import load_config

    m = follow(None, load_config(None).with_vehicle("remus100"), laws=("ismc",)).to_pandas()
    assert m["finished"].all()
    assert (m["cross_track_rms_m"] < 4.5).all() and (m["vertical_track_rms_m"] < 0.07).all()
    assert (m["rudder_total_variation_rad"] < 7.0).all()
