"""The force groups of the 6-DOF derivative kernel (:func:`auvcli.vehicle.dynamics_numba.derivative_rows`),
one vehicle at a time on scalars, inlined into it (numba IR).

The same equations as :mod:`auvcli.vehicle.dynamics` (the NumPy reference; the tests check the two
agree), in the same order of operations as the kernel before it was split into these units.
Coefficients are the columns of :data:`auvcli.vehicle.dynamics_numba.COEFS` in row ``jr`` of ``C``.
"""

from __future__ import annotations

import numba
import numpy as np

from auvcli.vehicle.dynamics import U_MIN, UCF_MIN

_inline = numba.njit(inline="always", fastmath=False)


@_inline
def _rigid_body(C, jr, u, v, w, p, q, r):
    # -C_RB(nu) nu (Fossen 2021, eq. 3.63): (X, Y, Z, K, M, N)
    m = C[jr, 79]
    xg = C[jr, 80]
    yg = C[jr, 81]
    zg = C[jr, 82]
    c1 = q * w - r * v
    c2 = r * u - p * w
    c3 = p * v - q * u
    d1 = q * zg - r * yg
    d2 = r * xg - p * zg
    d3 = p * yg - q * xg
    e1 = q * d3 - r * d2
    e2 = r * d1 - p * d3
    e3 = p * d2 - q * d1
    f1 = yg * c3 - zg * c2
    f2 = zg * c1 - xg * c3
    f3 = xg * c2 - yg * c1
    h1 = C[jr, 83] * p - C[jr, 86] * q - C[jr, 88] * r
    h2 = -C[jr, 86] * p + C[jr, 84] * q - C[jr, 87] * r
    h3 = -C[jr, 88] * p - C[jr, 87] * q + C[jr, 85] * r
    g1 = q * h3 - r * h2
    g2 = r * h1 - p * h3
    g3 = p * h2 - q * h1
    return -m * (c1 + e1), -m * (c2 + e2), -m * (c3 + e3), -(m * f1 + g1), -(m * f2 + g2), -(m * f3 + g3)


@_inline
def _hydro(C, jr, ur, vr, wr, p, q, r):
    # the hydrodynamic derivative terms on the velocity relative to the water (added to X .. N)
    pp = p * p
    qq = q * q
    rr = r * r
    pq = p * q
    pr = p * r
    qr = q * r
    vv = vr * vr
    ww = wr * wr
    uv = ur * vr
    uw = ur * wr
    vw = vr * wr
    return ((C[jr, 0] * vv + C[jr, 1] * ww + C[jr, 2] * vr * r + C[jr, 3] * wr * q + C[jr, 4] * vr * p
             + C[jr, 5] * qq + C[jr, 6] * rr + C[jr, 7] * pr + C[jr, 8] * pp),
            (C[jr, 9] * uv + C[jr, 10] * vw + C[jr, 11] * ur * p + C[jr, 12] * ur * r + C[jr, 13] * vr * q
             + C[jr, 14] * wr * p + C[jr, 15] * wr * r + C[jr, 16] * pq + C[jr, 17] * qr),
            (C[jr, 18] * uw + C[jr, 19] * vv + C[jr, 20] * ur * q + C[jr, 21] * vr * p + C[jr, 22] * vr * r
             + C[jr, 23] * pp + C[jr, 24] * pr + C[jr, 25] * rr),
            (C[jr, 26] * uv + C[jr, 27] * vw + C[jr, 28] * ur * p + C[jr, 29] * ur * r + C[jr, 30] * vr * q
             + C[jr, 31] * wr * p + C[jr, 32] * wr * r + C[jr, 33] * pq + C[jr, 34] * qr),
            (C[jr, 35] * uw + C[jr, 36] * vv + C[jr, 37] * ur * q + C[jr, 38] * vr * p + C[jr, 39] * vr * r
             + C[jr, 40] * pp + C[jr, 41] * pr + C[jr, 42] * rr),
            (C[jr, 43] * uv + C[jr, 44] * vw + C[jr, 45] * ur * p + C[jr, 46] * ur * r + C[jr, 47] * vr * q
             + C[jr, 48] * wr * p + C[jr, 49] * wr * r + C[jr, 50] * pq + C[jr, 51] * qr))


@_inline
def _crossflow(C, XS, jr, nst, vr, wr, q, r):
    # strip theory over the hull: sums (Y, Z, M, N) of the station integrands (subtracted / added)
    sy = 0.0
    sz = 0.0
    sm = 0.0
    sn = 0.0
    for s in range(nst):
        xx = XS[jr, s]
        vx = vr + xx * r
        wx = wr - xx * q
        vx2 = vx * vx
        wx2 = wx * wx
        ucf = np.sqrt(vx2 + wx2)
        if ucf < UCF_MIN:
            ucf = UCF_MIN
        dd = (C[jr, 96] * vx2 + C[jr, 97] * wx2) / ucf
        dv = dd * vx
        dw = dd * wx
        sy += dv
        sz += dw
        sm += dw * xx
        sn += dv * xx
    return sy, sz, sm, sn


@_inline
def _hydrostatics(C, jr, cf, sf, ct, st):
    # g(eta), the terms subtracted from X, added to Y, Z, subtracted from K, M, N
    W = C[jr, 89]
    Bb = C[jr, 90]
    wb = W - Bb
    gx = C[jr, 80] * W - C[jr, 91] * Bb
    gy = C[jr, 81] * W - C[jr, 92] * Bb
    gz = C[jr, 82] * W - C[jr, 93] * Bb
    return (wb * st, wb * ct * sf, wb * ct * cf, -gy * ct * cf + gz * ct * sf, gz * st + gx * ct * cf,
            -gx * ct * sf - gy * st)


@_inline
def _controls(C, jr, U, ur_, nu_in, ur, vr, wr, p, q, r):
    # fins, propeller and propulsion (added to X .. N)
    dr = U[ur_, 0]
    ds = U[ur_, 1]
    n = U[ur_, 2]
    db = 0.0
    if nu_in >= 5:
        db = U[ur_, 3] + U[ur_, 4]
    uu = ur * ur
    a = 0.012 * n
    us = ur if ur > U_MIN else U_MIN
    prop = a / us
    ctv = C[jr, 95] * abs(prop) * prop
    sgn = 1.0 if n > 0 else (-1.0 if n < 0 else 0.0)
    eps = -1.0 + sgn * (np.sqrt(abs(ctv) + 1.0) - 1.0) / (np.sqrt(C[jr, 95] + 1.0) - 1.0)
    return ((C[jr, 52] * ur * r * dr + (C[jr, 53] * ds + C[jr, 54] * db) * ur * q
             + C[jr, 55] * ur * vr * dr + (C[jr, 56] * ds + C[jr, 57] * db) * ur * wr
             + (C[jr, 58] * ds * ds + C[jr, 59] * dr * dr) * uu
             + (C[jr, 60] * ur * q * ds + C[jr, 61] * ur * wr * ds + C[jr, 62] * uu * ds * ds) * eps
             + C[jr, 94] * (a * abs(a) - ur * abs(ur))),
            C[jr, 63] * uu * dr,
            (C[jr, 64] * ds + C[jr, 65] * db) * uu + (C[jr, 66] * ur * q + C[jr, 67] * ur * wr
                                                      + C[jr, 68] * uu * ds) * eps,
            C[jr, 69] * ur * p * eps + C[jr, 70] * uu + C[jr, 71] * uu * db,
            (C[jr, 72] * ur * q + C[jr, 73] * ur * wr + C[jr, 74] * uu * ds) * eps + (
                C[jr, 75] * ds + C[jr, 76] * db) * uu,
            C[jr, 77] * uu + C[jr, 78] * uu * dr)


@_inline
def _added_mass(MA, jr, p, q, r, ucb, vcb, wcb):
    # M_A acting on the relative acceleration: M_A [-(omega x v_c,body), 0] (added to tau)
    a1 = -(q * wcb - r * vcb)
    a2 = -(r * ucb - p * wcb)
    a3 = -(p * vcb - q * ucb)
    return (MA[jr, 0, 0] * a1 + MA[jr, 0, 1] * a2 + MA[jr, 0, 2] * a3,
            MA[jr, 1, 0] * a1 + MA[jr, 1, 1] * a2 + MA[jr, 1, 2] * a3,
            MA[jr, 2, 0] * a1 + MA[jr, 2, 1] * a2 + MA[jr, 2, 2] * a3,
            MA[jr, 3, 0] * a1 + MA[jr, 3, 1] * a2 + MA[jr, 3, 2] * a3,
            MA[jr, 4, 0] * a1 + MA[jr, 4, 1] * a2 + MA[jr, 4, 2] * a3,
            MA[jr, 5, 0] * a1 + MA[jr, 5, 1] * a2 + MA[jr, 5, 2] * a3)

