"""REMUS 100 straight, level trim at 1.5-2 m/s against values derived independently.

The trim is solved numerically on the model (scipy ``fsolve`` on u_dot, v_dot, w_dot, p_dot,
q_dot, r_dot and z_dot for the propeller speed, stern plane, rudder, pitch, roll, heave and sway
velocity) and compared with the analytic trim of the published equations:

* with no rotation, zero fins and theta = 0 every term of Z, M, Y, N vanishes (the hull is
  symmetric and r_G lies on the z axis), so delta_s = delta_r = theta = w = v = 0;
* X = 0 is a quadratic in the propeller speed n (rev/s):
  (1 - t) rho D_p^4 (K_T0 n^2 + (K_Tmax - K_T0)/J_amax (V_a/D_p) n) = 1/2 rho U^2 S C_D0 + D_11 e^{-3U} U;
* the propeller torque K_prop/10 is held by the restoring moment: sin(phi) = K / (z_G W).

Published figure: "The maximum speed of 2.5 m/s is obtained when the propeller runs at 1525 rpm
in zero currents" (MSS remus100.m header; Fossen 2021, sec. 8.4.2). Prestero (2001) flew the
vehicle near 1.5 m/s, but a speed-rpm pair from his thesis could not be read in the sources
available here, so none is asserted (and the calibrated MSS model gives ~2.5 m/s at 1500 rpm).
"""

from __future__ import annotations

import math

import _remus100_reference as ref  # tests/unit is on sys.path (pytest rootdir-relative import)
import numpy as np
import pytest
from scipy.optimize import fsolve

from auvcli.config.remus_file import load_remus100
from auvcli.vehicle.remus100 import compile_model

RPM = math.pi / 30.0
RES = [0, 1, 2, 3, 4, 5, 8]   # u_dot v_dot w_dot p_dot q_dot r_dot z_dot


@pytest.fixture(scope="module")
def model():
    return compile_model(load_remus100(ref.FILE))


@pytest.fixture(scope="module")
def reference():
    return ref.Reference(ref.data())


def _state(U, th, ph, w, v):
    x = np.zeros(12)
    x[[0, 1, 2, 9, 10]] = [U, v, w, ph, th]
    return x


def trim_at_speed(model, U):
    """(n rad/s, delta_s, delta_r, theta, phi, w, v) of straight level flight at surge speed U."""
    def res(z):
        n, ds, dr, th, ph, w, v = z
        return model.derivative(_state(U, th, ph, w, v), [dr, ds, n])[RES]
    z, info, ok, msg = fsolve(res, [1200 * RPM, 0.05, -0.05, 0.03, 0.03, 0.02, 0.01], full_output=True, xtol=1e-13)
    assert ok == 1, msg
    return z


def analytic_trim(reference, U):
    """The propeller speed (rad/s) and roll angle of the analytic trim (module docstring)."""
    pr, rho = reference.pr, reference.rho
    Dp, t = pr["diameter_m"], pr["thrust_deduction"]
    a = (1 - t) * rho * Dp**4 * pr["kt0"]
    b = (1 - t) * rho * Dp**4 * (pr["kt_max"] - pr["kt0"]) / pr["ja_max"] * (1 - pr["wake_fraction"]) * U / Dp
    c = 0.5 * rho * U**2 * reference.S * reference.CD_0 + reference.D0[0, 0] * math.exp(-reference.decay * U) * U
    n = (-b + math.sqrt(b * b + 4 * a * c)) / (2 * a)                      # rev/s
    K = pr["roll_torque_scale"] * rho * Dp**5 * (pr["kq0"] * n * n + (pr["kq_max"] - pr["kq0"]) / pr["ja_max"]
                                                 * (1 - pr["wake_fraction"]) * U / Dp * n)
    return 2 * math.pi * n, math.asin(K / (reference.r_bg[2] * reference.W))


@pytest.mark.parametrize("U", [1.5, 1.75, 2.0])
def test_trim_matches_analytic(model, reference, U):
    n, ds, dr, th, ph, w, v = trim_at_speed(model, U)
    n_a, ph_a = analytic_trim(reference, U)
    # analytic: the quadratic's root and asin(K / z_G W), to the solver's tolerance
    assert n == pytest.approx(n_a, rel=1e-9)
    assert ph == pytest.approx(ph_a, rel=1e-7)
    # analytic: the symmetric trim, to the solver's tolerance
    np.testing.assert_allclose([ds, dr, th, w, v], 0.0, atol=1e-9)
    # analytic: sanity of the numbers themselves (positive thrust, below the 1525 rpm limit, ~1 deg roll)
    assert 800 * RPM < n < 1525 * RPM and 0 < ph < math.radians(3)


def test_speed_at_1525_rpm_is_published(model):
    # published: 2.5 m/s at 1525 rpm in zero current (remus100.m header), within 3 % (measured 2.54)
    def res(z):
        U, ds, dr, th, ph, w, v = z
        return model.derivative(_state(U, th, ph, w, v), [dr, ds, 1525 * RPM])[RES]
    z, info, ok, msg = fsolve(res, [2.0, 0.0, 0.0, 0.0, 0.02, 0.0, 0.0], full_output=True, xtol=1e-12)
    assert ok == 1, msg
    assert z[0] == pytest.approx(2.5, rel=0.03)


def test_ja_max_is_the_published_full_speed_advance_ratio(reference):
    # published: Ja_max = 0.944 * 2.5 / (0.14 * 1525/60) = 0.6632 (remus100.m), to its 4 digits
    pr = reference.pr
    ja = (1 - pr["wake_fraction"]) * 2.5 / (pr["diameter_m"] * 1525 / 60)
    assert pr["ja_max"] == pytest.approx(ja, abs=5e-5)
