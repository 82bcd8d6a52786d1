"""The equations of the 6-DOF derivative, written once for both executors.

Every function here is plain Python arithmetic on NumPy-compatible values, with no ``if`` on a value
(``np.maximum`` / ``np.sign`` / ``abs`` instead) and loops only over fixed small counts (the rows of
``M^-1``, the strip stations), so the same source runs

- compiled (:mod:`auvcli.vehicle.dynamics_numba` compiles each function, inlined, into
  :func:`~auvcli.vehicle.dynamics_numba.derivative_rows`, on scalars: ``jr``, ``xr``, ``ur_``, ``cr``
  and ``orow`` are int rows of the packed arrays), and
- as plain NumPy on arrays (:meth:`auvcli.vehicle.dynamics.Model.derivative`, the reference the
  trim, the linearisation and the NumPy loop call): the rows are ``Ellipsis``, the coefficient array
  ``C`` is shaped ``(*P, n_coef)``, the stations ``XS`` ``(*P, n_st)``, ``Minv`` / ``MA``
  ``(*P, 6, 6)`` and the state, input and current columns ``(..., *P)``.

The only ``if``s are on structure (which force groups are on, whether there is a current, the number
of inputs), the same for every vehicle. The coefficients are the columns of :data:`COEFS` (the
dimensional coefficients of :func:`auvcli.vehicle.dynamics.compile_model`). Equations: see the
module docstring of :mod:`auvcli.vehicle.dynamics`.
"""

from __future__ import annotations

import numpy as np

from auvcli.vehicle.kinematics import body_from_ned, euler_rates, euler_trig, ned_from_body, safe_cos

#: Floor of u_r in the propeller wake factor epsilon (m/s).
U_MIN = 1e-3
#: Floor of the local cross-flow speed in the strip integrals (m/s).
UCF_MIN = 1e-12
#: Propeller advance coefficient of the model: prop = 0.012 n / u (n in rad/s).
PROP_K = 0.012

#: The columns of the packed coefficient array ``C`` (``Model.C``), in this order.
COEFS = (
    "Xvv", "Xww", "Xvr", "Xwq", "Xvp", "Xqq", "Xrr", "Xpr", "Xpp",
    "Yv", "Yvw", "Yp", "Yr", "Yvq", "Ywp", "Ywr", "Ypq", "Yqr",
    "Zw", "Zvv", "Zq", "Zvp", "Zvr", "Zpp", "Zpr", "Zrr",
    "Kv", "Kvw", "Kp", "Kr", "Kvq", "Kwp", "Kwr", "Kpq", "Kqr",
    "Muw", "Mvv", "Muq", "Mvp", "Mvr", "Mpp", "Mpr", "Mrr",
    "Nv", "Nvw", "Np", "Nr", "Nvq", "Nwp", "Nwr", "Npq", "Nqr",
    "Xrdr", "Xqds", "Xqdb2", "Xvdr", "Xwds", "Xwdb2", "Xdsds", "Xdrdr", "Xqdsn", "Xwdsn",
    "Xdsdsn", "Ydr", "Zds", "Zdb2", "Zqn", "Zwn", "Zdsn", "Kpn", "Kprop", "Kdb2",
    "Mqn", "Mwn", "Mdsn", "Mds", "Mdb2", "Nprop", "Ndr",
    "m", "xg", "yg", "zg", "Ix", "Iy", "Iz", "Ixy", "Iyz", "Ixz", "W", "B", "xb", "yb", "zb",
    "thrust", "Ct1", "cfy", "cfz",
)


def generalized_forces(X, xr, U, us_, Cur, cr, par, jr, flags) -> tuple:
    """tau = the right-hand side of M nu_dot = tau of one vehicle (or an array of them), and the trig.

    Parameters
    ----------
    X, xr : ndarray, int or Ellipsis
        States; the vehicle's state is ``X[xr]`` (12,).
    U, us_ : ndarray, (int or Ellipsis, int)
        Inputs and ``(row, n_inputs)``: the vehicle's inputs are ``U[row]`` (3 or 5).
    Cur, cr : ndarray, int or Ellipsis
        Ocean currents in NED (m/s); ``Cur[cr]`` (3,), read only when ``flags[0]``.
    par : tuple
        ``(C, XS, n_st, Minv, MA)``: coefficients, stations, M^-1 and M_A.
    jr : int or Ellipsis
        The vehicle's row of ``C``, ``XS``, ``Minv`` and ``MA``.
    flags : tuple of 4 bool
        ``(has_current, hydrodynamics, hydrostatics, controls)``.

    Returns
    -------
    tuple
        ``(X, Y, Z, K, M, N)`` in N and N m, then ``(cf, sf, ct, st, cp, sp)``.
    """
    C, XS, nst, Minv, MA = par
    has_cur, hydro, hstat, ctrl = flags
    ur_, nu_in = us_
    u = X[xr, 0]
    v = X[xr, 1]
    w = X[xr, 2]
    p = X[xr, 3]
    q = X[xr, 4]
    r = X[xr, 5]
    cf, sf, ct, st, cp, sp = euler_trig(X, xr)
    ucb = 0.0
    vcb = 0.0
    wcb = 0.0
    if has_cur:  # the velocity relative to the water: the current in NED rotated into the body
        ucb, vcb, wcb = body_from_ned(cf, sf, ct, st, cp, sp, Cur[cr, 0], Cur[cr, 1], Cur[cr, 2])
    ur = u - ucb
    vr = v - vcb
    wr = w - wcb
    FX, FY, FZ, FK, FM, FN = _rigid_body(C, jr, u, v, w, p, q, r)
    if hydro:
        hx, hy, hz, hk, hm, hn = _hydro(C, jr, ur, vr, wr, p, q, r)
        FX = FX + hx
        FY = FY + hy
        FZ = FZ + hz
        FK = FK + hk
        FM = FM + hm
        FN = FN + hn
        sy, sz, sm, sn = _crossflow(C, XS, jr, nst, vr, wr, q, r)
        FY = FY - sy
        FZ = FZ - sz
        FM = FM + sm
        FN = FN - sn
    if hstat:
        gx_, gy_, gz_, gk, gm, gn = _hydrostatics(C, jr, cf, sf, ct, st)
        FX = FX - gx_
        FY = FY + gy_
        FZ = FZ + gz_
        FK = FK - gk
        FM = FM - gm
        FN = FN - gn
    if ctrl:
        tx, ty, tz, tk, tm, tn = _controls(C, jr, U, ur_, nu_in, ur, vr, wr, p, q, r)
        FX = FX + tx
        FY = FY + ty
        FZ = FZ + tz
        FK = FK + tk
        FM = FM + tm
        FN = FN + tn
    if has_cur and hydro:
        ax, ay, az, ak, am, an = _added_mass(MA, jr, p, q, r, ucb, vcb, wcb)
        FX = FX + ax
        FY = FY + ay
        FZ = FZ + az
        FK = FK + ak
        FM = FM + am
        FN = FN + an
    return (FX, FY, FZ, FK, FM, FN), (cf, sf, ct, st, cp, sp)


def derivative(X, xr, U, us_, Cur, cr, par, jr, flags, out, orow) -> None:
    """dx/dt = [M^-1 tau, R_zyx nu_1, T_zyx nu_2] of one vehicle (or an array of them) into ``out[orow]``.

    Parameters as :func:`generalized_forces`, and ``out``, ``orow``: the 12 rates are written to
    ``out[orow, 0:12]`` (Fossen 2021, eqs. 2.18, 2.29 for the kinematic rows).
    """
    tau, trig = generalized_forces(X, xr, U, us_, Cur, cr, par, jr, flags)
    FX, FY, FZ, FK, FM, FN = tau
    cf, sf, ct, st, cp, sp = trig
    Minv = par[3]
    for k in range(6):
        out[orow, k] = (Minv[jr, k, 0] * FX + Minv[jr, k, 1] * FY + Minv[jr, k, 2] * FZ
                        + Minv[jr, k, 3] * FK + Minv[jr, k, 4] * FM + Minv[jr, k, 5] * FN)
    xd, yd, zd = ned_from_body(cf, sf, ct, st, cp, sp, X[xr, 0], X[xr, 1], X[xr, 2])
    out[orow, 6] = xd
    out[orow, 7] = yd
    out[orow, 8] = zd
    phid, thetad, psid = euler_rates(cf, sf, safe_cos(ct), st, X[xr, 3], X[xr, 4], X[xr, 5])
    out[orow, 9] = phid
    out[orow, 10] = thetad
    out[orow, 11] = psid


#: The functions of this module, inlined into the compiled kernels (:mod:`auvcli.vehicle.dynamics_numba`),
#: and the kinematics they call (:mod:`auvcli.vehicle.kinematics`).
TERMS = ("_rigid_body", "_hydro", "_crossflow", "_hydrostatics", "_controls", "_added_mass",
         "generalized_forces", "derivative")
KINEMATICS = ("euler_trig", "body_from_ned", "ned_from_body", "euler_rates", "safe_cos")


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
        ucf = np.maximum(np.sqrt(vx2 + wx2), UCF_MIN)
        dd = (C[jr, 96] * vx2 + C[jr, 97] * wx2) / ucf
        dv = dd * vx
        dw = dd * wx
        sy = sy + dv
        sz = sz + dw
        sm = sm + dw * xx
        sn = sn + dv * xx
    return sy, sz, sm, sn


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


def _controls(C, jr, U, ur_, nu_in, ur, vr, wr, p, q, r):
    # fins, propeller and propulsion (added to X .. N)
    dr = U[ur_, 0]
    ds = U[ur_, 1]
    n = U[ur_, 2]
    db = 0.0
    if nu_in >= 5:
        db = U[ur_, 3] + U[ur_, 4]
    uu = ur * ur
    a = PROP_K * n
    us = np.maximum(ur, U_MIN)
    prop = a / us
    ctv = C[jr, 95] * abs(prop) * prop
    sgn = np.sign(n)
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

