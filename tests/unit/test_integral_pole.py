"""The ismc integral pole against the held-surface condition (:mod:`auvcli.control.integral`).

The plant: a yaw plane (v, r, psi) whose yaw moment does not depend on sway (A[r, v] = 0), with the
REMUS 100's numbers at 1.5 m/s before its sway decay was corrected (a_v = -0.052, a_vr = -0.74, a_rr = -1.0,
b = (0.128, -0.793)), and the example mission's poles -0.41, -0.42. Its sway is a passenger
(:mod:`auvcli.control.passenger`): the laws are designed on (r, psi). The held-surface rule is tested on
the full design of all of (v, r, psi, z) (:func:`_full`), the design the passenger rule replaces.
"""

from __future__ import annotations

import dataclasses
import types

import numpy as np
import pytest

from auvcli.control import laws, smc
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
    """The augmented design at exactly ``pole`` (no rule), as design_law makes it (sway a passenger)."""
    from auvcli.control.design_stage import design_on

    spec = dataclasses.replace(_spec(), poles=(*POLES, pole))
    return design_on(laws.augmented(_yaw(a_v), "psi"), None, spec)


def _full(pole: float, a_v: float = A_V):
    """The augmented design on all of (v, r, psi, z) at exactly ``pole`` (the sway designed on too)."""
    aug = laws.augmented(_yaw(a_v), "psi")
    law = smc._place(aug.A, aug.B[..., 0], np.array((*POLES, pole)), np.array([0.05]), np.array([0.01]),
                     aug.speed, aug.states, "rudder", "yaw")
    return types.SimpleNamespace(law=law)


def test_held_zeros_are_the_zeros_of_the_surface_transfer_function():
    # analytic: S^T (sI - A)^{-1} b = det(sI - A + b S^T) / det(sI - A) - 1, so the zeros are the roots of
    # poly(A - b S^T) - poly(A) (an independent route to the same numbers)
    law = _full(-0.17).law
    A, b, S = law.A[0, :3, :3], law.b[0, :3], law.S[0, :3]
    num = np.poly(A - np.outer(b, S)) - np.poly(A)
    expect = np.sort_complex(np.roots(np.trim_zeros(num, "f")))
    assert np.allclose(np.sort_complex(held_zeros(A, b, S)), expect, atol=1e-9)


@pytest.mark.parametrize("pole", [-0.17, -0.1, -0.05, -0.02])
def test_product_of_held_zeros_is_the_harmonic_sum_rule(pole):
    # analytic (module docstring): with A[r, v] = 0 the product of the two held zeros is
    # P (sum 1/|p_i| - 1/|a_v|), P = prod |p_i| over -0.41, -0.42 and the integral pole (the full design)
    law = _full(pole).law
    z = held_zeros(law.A[0, :3, :3], law.b[0, :3], law.S[0, :3])
    p = np.array([0.41, 0.42, -pole])
    assert np.prod(z).real == pytest.approx(np.prod(p) * (np.sum(1 / p) - 1 / abs(A_V)), rel=1e-7)
    # analytic: a zero in the right half plane exactly when the product is negative (1/|a_v| > sum 1/|p|)
    assert (np.max(z.real) > 0) == (1 / abs(A_V) > np.sum(1 / p))


def test_requested_pole_kept_when_the_condition_holds():
    # analytic: the sway is a passenger (S_v = 0); on (r, psi, z) with poles (0, p_1, p_I) the sigma numerator
    # b_r (S_r s^2 + S_psi s + s_z) = (S^T b)(s - p_1)(s - p_I), S^T b = b_r S_r, so the held zero is
    # -S_psi / S_r = p_1 + p_I = -0.46 <= -0.05: the design is the requested one
    ld = _ismc(-0.05)
    assert ld.tuning.integral_pole == -0.05 and not ld.replaced
    assert held_margin(ld.design.law, 3) <= 0
    assert np.array_equal(ld.design.law.K, _fixed(-0.05).law.K)  # the same arithmetic, bit for bit
    assert "integral_pole_asked" not in ld.record() and not any("re-placed" in x for x in ld.lines())


def test_passenger_keeps_the_mission_pole_and_is_not_a_held_zero_that_counts():
    # analytic: designed on (r, psi, z) with the fastest pole -0.42 dropped (poles 0, -0.41, -0.17), the
    # held zero on (r, psi) is -S_psi / S_r = p_1 + p_I = -0.58 <= -0.17: the requested pole is kept. On all
    # of (v, r, psi) the sway mode a_v = -0.052 is a held zero too (S_v = 0 leaves it free): counted, it
    # would exceed -0.17
    ld = _ismc(-0.17)
    law = ld.design.law
    assert ld.tuning.integral_pole == -0.17 and not ld.replaced and law.passengers == ("v",)
    assert law.S[0, 0] == 0.0 and law.K[0, 0] == 0.0
    z_f = held_zeros(law.A[0, 1:3, 1:3], law.b[0, 1:3], law.S[0, 1:3])
    assert z_f[0].real == pytest.approx(-law.S[0, 2] / law.S[0, 1], rel=1e-9) == pytest.approx(-0.58, rel=1e-9)
    z_all = held_zeros(law.A[0, :3, :3], law.b[0, :3], law.S[0, :3])
    assert np.any(np.isclose(z_all.real, A_V, atol=1e-9)) and np.max(z_all.real) > -0.17
    # analytic: block triangular closed loop: 0, -0.41, -0.17 placed, a_v left as it is
    ev = np.sort(np.linalg.eigvals(law.Ac[0]).real)
    assert np.allclose(ev, [-0.41, -0.17, A_V, 0.0], atol=1e-9)


def test_fast_sway_mode_keeps_the_mission_pole():
    # analytic: on the full design, a_v = -0.3: sum 1/|p| = 10.7 s > 1/|a_v| = 3.3 s, no zero in the right
    # half plane; the held zeros (no slower than -0.17) keep the requested pole
    pole, _ = integral_pole(lambda p: _full(p, a_v=-0.3), -0.17, 3)
    assert pole == -0.17


def test_rhp_held_zero_re_places_the_pole_at_the_unobservable_sway_mode():
    # analytic (full design): at -0.17 one held zero is +0.21 1/s (1/|a_v| = 19.2 s > 10.7 s); the rule
    # re-places p_I at the boundary max Re z = p_I, which with A[r, v] = 0 is p_I = a_v: there the surface
    # drops v (S_v = 0, the sway mode is left where it is) and a_v itself is a held zero
    bad = _full(-0.17).law
    assert np.max(held_zeros(bad.A[0, :3, :3], bad.b[0, :3], bad.S[0, :3]).real) == pytest.approx(0.206, abs=2e-3)
    pole, d = integral_pole(_full, -0.17, 3)
    assert pole == pytest.approx(A_V, rel=1e-9)
    assert float(d.law.poles[-1]) == pole
    assert held_margin(d.law, 3) <= 0
    assert abs(d.law.S[0, 0]) < 1e-9
    assert held_margin(_full(pole * (1 + 1e-6)).law, 3) > 0  # the fastest that holds


def test_re_placed_pole_is_recorded():
    # regression (2026-12-24): a plane whose held zero fails at -0.17 (A[r, v] = 0.05: no passenger, the
    # full design) re-places the pole (measured -0.0439 1/s), and the record and the lines say so
    A = np.array([[[A_V, A_VR, 0.0], [0.05, A_RR, 0.0], [0.0, 1.0, 0.0]]])
    lm = LinearModel(A, np.array([[[B_V], [B_R], [0.0]]]), ("v", "r", "psi"), ("rudder",), np.array([1.5]), "t")
    ld = laws.design_law("ismc", lm, None, _spec(), laws.LawTuning(integral_pole=-0.17))
    assert ld.replaced and ld.asked_pole == -0.17 and -0.17 < ld.tuning.integral_pole < 0
    assert held_margin(ld.design.law, 3) <= 0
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


def test_remus_follow_design_keeps_the_paced_yaw_integral_pole_on_r_psi(remus_params):
    # analytic: the REMUS 100's yaw plane has A[r, v] = A[psi, v] = 0 (no Munk moment): the sway is a
    # passenger, the laws act on (r, psi), whose one open-loop mode is a_rr; the pace s = |a_rr| / 0.42
    # (auvcli.control.pace) scales the asked poles and the asked -0.17; on (r, psi, z) with poles
    # (0, -0.41 s, -0.17 s) (the fastest, -0.42 s, dropped) the held zero -c S_psi / S_r (c = A[psi, r] =
    # cos(theta_trim)) is p_1 + p_I, faster than p_I, so that pole is kept, and the balance layer's lambda is
    # it (the slowest placed)
    from auvcli.mission.run import _designs
    from auvcli.mission.spec import AutopilotSpec

    ap = AutopilotSpec()
    out = _designs(remus_params, np.array([1.5]), ap, ("smc", "ismc"), None)
    ld, layers = out[6]["ismc"][0], out[-1]
    law = ld.design.law
    assert abs(law.A[0, 1, 0]) < 1e-12 and abs(law.A[0, 2, 0]) < 1e-12 and law.passengers == ("v",)
    assert law.S[0, 0] == 0.0 and law.K[0, 0] == 0.0
    s = abs(float(law.A[0, 1, 1])) / 0.42
    assert ap.yaw_laws.integral_pole == -0.17 and not ld.replaced
    assert ld.tuning.integral_pole == pytest.approx(-0.17 * s, rel=1e-9)
    c = float(law.A[0, 2, 1])
    assert -c * law.S[0, 2] / law.S[0, 1] == pytest.approx(-(0.41 + 0.17) * s, rel=1e-9)
    assert layers["ismc", "yaw"].lam == pytest.approx(0.17 * s, rel=1e-9)
    assert not out[6]["ismc"][1].replaced  # depth (paced): held zeros -1.04 +- 0.47j <= -0.28, kept


@pytest.mark.slow
def test_remus_example_mission_finishes_with_ismc():
    # regression (2026-12-24, this branch): with the corrected sway decay and the sway designed as a
    # passenger, measured 2547.8 s, cross-track RMS 0.761 m, z_e 0.0324 m, rudder TV 6.97 rad, 8.6 s at the
    # limit (before the passenger rule: p_I re-placed at the sway mode -0.0006 1/s, phi = 84.6, y_e 2.66 m).
    # Bounds: about 2x the measured values
    from auvcli.api.studies import follow
    from auvcli.config.scenario import load_config

    m = follow(None, load_config(None).with_vehicle("remus100"), laws=("ismc",)).to_pandas()
    assert m["finished"].all()
    assert (m["cross_track_rms_m"] < 1.6).all() and (m["vertical_track_rms_m"] < 0.07).all()
    assert (m["rudder_total_variation_rad"] < 14.0).all() and (m["rudder_time_at_limit_s"] < 20.0).all()
