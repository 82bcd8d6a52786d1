"""Passenger states (auvcli.control.passenger): a plane whose sway does not reach its heading is designed on
(r, psi), the sway mode left where it is.

The plant: a yaw plane (v, r, psi) with A[r, v] = A[psi, v] = 0, the corrected REMUS 100's numbers at 1.5 m/s
rounded (its linearisation: a_v = -0.0006, a_vr = -0.74, a_rr = -1.0, b = (0.128, -0.793)).
"""

from __future__ import annotations

import numpy as np
import pytest

from auvcli.control import passenger, smc
from auvcli.control.pid import place_with_integrator
from auvcli.control.spec import DesignSpec, EtaRule
from auvcli.linearize import LinearModel

A_V, A_VR, A_RR, B_V, B_R = -0.0006, -0.74, -1.0, 0.128, -0.793
POLES = (0.0, -0.41, -0.42)


def _A(a_v: float = A_V, a_rv: float = 0.0) -> np.ndarray:
    return np.array([[[a_v, A_VR, 0.0], [a_rv, A_RR, 0.0], [0.0, 1.0, 0.0]]])


def _yaw(a_v: float = A_V, a_rv: float = 0.0) -> LinearModel:
    return LinearModel(_A(a_v, a_rv), np.array([[[B_V], [B_R], [0.0]]]), ("v", "r", "psi"), ("rudder",),
                       np.array([1.5]), "test")


def _spec(poles=POLES) -> DesignSpec:
    return DesignSpec(poles, EtaRule("constant", 0.05), 0.01, 0.0, plane="yaw")


def test_split_finds_the_sway_that_does_not_reach_the_heading():
    # analytic: psi <- r (A[psi, r] = 1), r <- nothing else; v moves neither: F = (r, psi), P = (v), mode a_v
    cut = passenger.split(_A(), passenger.tracked_of(("v", "r", "psi")))
    assert cut.feed == (1, 2) and cut.passengers == (0,)
    assert cut.modes[0, 0] == pytest.approx(A_V)
    # analytic: a Munk moment (A[r, v] != 0, the NPS AUV II) makes v a feeding state: no split
    assert passenger.split(_A(a_rv=-0.3), (2,)) is None
    # analytic: an unstable passenger mode cannot be left alone: the full design
    assert passenger.split(_A(a_v=+0.01), (2,)) is None
    # analytic: a numerical linearisation's 1e-21 counts as 0 (relative to max |A| = 1)
    assert passenger.split(_A(a_rv=2e-21), (2,)) is not None


def test_placed_poles_drop_the_fastest_and_keep_pairs():
    # analytic (module docstring): the n_P fastest non-zero requested poles are dropped, the 0 kept
    assert passenger.placed_poles((0.0, -0.41, -0.42), 1).tolist() == [0.0, -0.41]
    assert np.allclose(passenger.placed_poles((-0.5, -0.3 + 0.2j, -0.3 - 0.2j, -0.05), 1),
                       [-0.3 + 0.2j, -0.3 - 0.2j, -0.05])
    assert passenger.placed_poles((-0.3 + 0.2j, -0.3 - 0.2j, -0.05), 1) is None  # would split the pair


def test_sliding_design_on_r_psi_leaves_the_sway_mode():
    law = smc.design(_yaw(), _spec())
    assert law.passengers == ("v",) and law.K[0, 0] == 0.0 and law.S[0, 0] == 0.0
    # analytic: on (r, psi) with poles (0, -0.41): a_rr - b_r k_r = -0.41, k_psi = 0; S^T A_c = 0 gives
    # S_psi = 0.41 S_r; S^T b = S_r b_r
    assert law.K[0, 1] == pytest.approx((A_RR + 0.41) / B_R, rel=1e-9) and abs(law.K[0, 2]) < 1e-12
    assert law.S[0, 2] / law.S[0, 1] == pytest.approx(0.41, rel=1e-9)
    assert law.S_dot_b[0] == pytest.approx(law.S[0, 1] * B_R, rel=1e-12)
    # analytic: the closed loop is block triangular: poles 0, -0.41 and the sway mode a_v left as it is
    assert np.allclose(np.sort(np.linalg.eigvals(law.Ac[0]).real), [-0.41, A_V, 0.0], atol=1e-9)
    assert np.abs(law.S[0] @ law.Ac[0]).max() < 1e-12           # the surface of the full plane
    assert law.record()["passengers"] == ["v"]
    assert law.passenger_text().startswith("passenger v ") and "-0.0006 1/s" in law.passenger_text()


def test_the_full_design_it_replaces_loses_its_switching_authority():
    # analytic (passenger docstring): on all of (v, r, psi) the sigma numerator's constant term gives
    # -S_psi b_r a_v = (S^T b) * 0.41 * 0.42: S^T b -> 0 as a_v -> 0 (g = eta / |S^T b| -> inf)
    p = np.array(POLES)
    full = smc._place(_A(), np.array([[B_V, B_R, 0.0]]), p, np.array([0.05]), np.array([0.01]), np.array([1.5]),
                      ("v", "r", "psi"), "rudder", "yaw")
    assert full.S_dot_b[0] * 0.41 * 0.42 == pytest.approx(-full.S[0, 2] * B_R * A_V, rel=1e-6)
    assert abs(full.switching_gain[0]) > 100 * abs(smc.design(_yaw(), _spec()).switching_gain[0])


def test_a_coupled_plane_is_designed_as_before_bit_for_bit():
    # regression: with A[r, v] != 0 the design is the full one (the same arithmetic, the same bits)
    lm = _yaw(a_rv=-0.3)
    law = smc.design(lm, _spec())
    full = smc._place(lm.A, lm.B[..., 0], np.array(POLES), np.array([0.05]), np.array([0.01]), lm.speed,
                      lm.states, "rudder", "yaw")
    assert law.passengers == () and np.array_equal(law.K, full.K) and np.array_equal(law.S, full.S)
    assert "passengers" not in law.record() and law.passenger_text() == ""


def test_heading_pid_on_r_psi_leaves_the_sway_mode():
    poles = (-0.5, -0.3 + 0.2j, -0.3 - 0.2j, -0.05)
    pid = place_with_integrator(_A(), np.array([B_V, B_R, 0.0]), poles, "psi", ("v", "r", "psi"))
    assert pid.passengers == ("v",) and pid.K[0, 0] == 0.0
    # analytic: on (r, psi, xi) with u = -k_r r - k_psi psi - k_i xi the characteristic polynomial is
    # s^3 + (-a_rr + b_r k_r) s^2 + b_r k_psi s + b_r k_i = (s^2 + 0.6 s + 0.13)(s + 0.05)
    c = np.poly([-0.3 + 0.2j, -0.3 - 0.2j, -0.05]).real
    assert pid.K[0, 1] == pytest.approx((c[1] + A_RR) / B_R, rel=1e-9)
    assert pid.K[0, 2] == pytest.approx(c[2] / B_R, rel=1e-9)
    assert pid.ki[0] == pytest.approx(c[3] / B_R, rel=1e-9)
    # analytic: closed loop = the three kept poles and the sway mode
    want = np.sort_complex(np.array([A_V, -0.3 + 0.2j, -0.3 - 0.2j, -0.05]))
    assert np.allclose(pid.closed_loop_poles()[0], want, atol=1e-9)
