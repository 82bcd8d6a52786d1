"""A branch-free sin / cos that a compiler can vectorise (no SVML needed).

numba without Intel's SVML calls the C library's ``sin`` / ``cos`` one value at a time, and such a
call stops LLVM from vectorising the loop around it. :func:`sin` and :func:`cos` here are plain
arithmetic (no ``if`` on a value, no call) so a loop over vehicles that inlines them vectorises:

- reduction by pi/2 after Cody and Waite (1980), in three parts of 33 bits each (fdlibm's
  ``__ieee754_rem_pio2`` medium-argument constants): ``k = rint(x 2/pi)`` (the 1.5 2^52 rounding trick)
  and ``r = ((x - k P1) - k P2) - k P3``; each product is exact for ``|k| < 2^20``, i.e. ``|x| < 1.6e6``;
- on ``|r| <= pi/4`` the minimax polynomials of fdlibm's ``__kernel_sin`` / ``__kernel_cos``
  (FreeBSD ``k_sin.c``, ``k_cos.c``: polynomial error below 2^-58), the quadrant chosen by ``k mod 4``.

Documented error (measured by ``tests/test_sincos.py`` against ``np.sin`` / ``np.cos`` on 10^6 points):
at most 1 ulp of the correctly rounded value for ``|x| <= 1e5`` (the range the tests cover); beyond
``1.6e6`` the reduction loses accuracy (not for angles of a vehicle: those stay within a few turns).
NaN and +-inf give NaN. Written for compiled code on scalars (numba; the loop of
:func:`auvcli.vehicle.dynamics_numba.derivative_rows_soa`), where the conditional expressions become selects.
"""

from __future__ import annotations

import numpy as np

_TWO_OVER_PI = 6.36619772367581382433e-01
_P1 = 1.57079632673412561417e+00  # first 33 bits of pi/2
_P2 = 6.07710050630396597660e-11  # next 33 bits
_P3 = 2.02226624871116645580e-21  # next 33 bits
_P3T = 8.47842766036889956997e-32  # pi/2 - P1 - P2 - P3
_ROUND = 6755399441055744.0  # 1.5 2^52: (y + _ROUND) - _ROUND = rint(y) for |y| < 2^51

_S1 = -1.66666666666666324348e-01
_S2 = 8.33333333332248946124e-03
_S3 = -1.98412698298579493134e-04
_S4 = 2.75573137070700676789e-06
_S5 = -2.50507602534068634195e-08
_S6 = 1.58969099521155010221e-10

_C1 = 4.16666666666666019037e-02
_C2 = -1.38888888888741095749e-03
_C3 = 2.48015872894767294178e-05
_C4 = -2.75573143513906633035e-07
_C5 = 2.08757232129817482790e-09
_C6 = -1.13596475577881948265e-11


def _reduce(x):
    # (r, rr, k): x = k pi/2 + r + rr, |r| <= pi/4 (+ rounding), rr the tail of the reduction
    k = (x * _TWO_OVER_PI + _ROUND) - _ROUND
    a = x - k * _P1
    b = a - k * _P2
    w = k * _P3
    r0 = b - w
    # the low part lost in b - w and the last constant's tail (fdlibm's y[1])
    rr = ((b - r0) - w) - k * _P3T
    r = r0 + rr
    return r, (r0 - r) + rr, k


def _ksin(x, y):
    # FreeBSD k_sin.c: sin(x + y), |x| <= pi/4, y the tail
    z = x * x
    w = z * z
    r = _S2 + z * (_S3 + z * _S4) + z * w * (_S5 + z * _S6)
    v = z * x
    return x - ((z * (0.5 * y - v * r) - y) - v * _S1)


def _kcos(x, y):
    # FreeBSD k_cos.c: cos(x + y), |x| <= pi/4, y the tail
    z = x * x
    w = z * z
    r = z * (_C1 + z * (_C2 + z * _C3)) + w * w * (_C4 + z * (_C5 + z * _C6))
    hz = 0.5 * z
    w = 1.0 - hz
    return w + (((1.0 - w) - hz) + (z * r - x * y))


def sincos(x: float) -> tuple[float, float]:
    """``(sin(x), cos(x))``, branch-free (see the module docstring for the method and the error).

    Parameters
    ----------
    x : float
        Angle (rad).

    Returns
    -------
    tuple
        ``(sin(x), cos(x))``.
    """
    r, rr, k = _reduce(x)
    s = _ksin(r, rr)
    c = _kcos(r, rr)
    q = k - 4.0 * np.floor(k * 0.25)  # k mod 4 in 0 .. 3 (exact: k is an integer)
    odd = q == 1.0 or q == 3.0  # a select, not a branch, once compiled (both sides are computed)
    sv = c if odd else s
    cv = s if odd else c
    ss = -1.0 if q >= 2.0 else 1.0  # sin: s, c, -s, -c
    cs = -1.0 if q == 1.0 or q == 2.0 else 1.0  # cos: c, -s, -c, s
    return ss * sv, cs * cv


def sin(x: float) -> float:
    """sin(x) by :func:`sincos`."""
    return sincos(x)[0]


def cos(x: float) -> float:
    """cos(x) by :func:`sincos`."""
    return sincos(x)[1]
