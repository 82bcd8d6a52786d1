"""The equations of the REMUS 100 model, written once, for the NumPy and the numba executors.

Source: Fossen (2021), *Handbook of Marine Craft Hydrodynamics and Motion Control*, 2nd ed.,
sec. 8.4.2, as implemented in the MSS toolbox (``CRAFT/AUV/models/remus100.m``, the version whose
last revision entry is 2025-04-25, with ``spheroid.m``, ``imlay61.m``, ``m2c.m``, ``Dmtrx.m``, ``forceLiftDrag.m``,
``coeffLiftDrag.m``, ``crossFlowDrag.m``, ``gRvect.m``), parameters after Prestero (2001) and
Allen et al. (2000). The equations, on the velocity relative to the water ``nu_r = nu - nu_c``::

    M nu_r_dot = tau(nu_r, u) + tau_liftdrag + tau_crossflow - C(nu_r) nu_r - D nu_r - g(eta)
    nu_dot = nu_r_dot + nu_c_dot,   nu_c_dot = [-(omega x v_c,body), 0]   (constant NED current)
    eta_dot = diag(R_zyx, T_zyx) nu

:meth:`auvcli.vehicle.remus100.Remus100Model.derivative` runs these functions as plain NumPy on arrays
(row ``jr = Ellipsis``, coefficients ``C[..., k]`` broadcast against the states);
:func:`auvcli.vehicle.dynamics_numba.jit_terms` compiles them (:data:`TERMS`, as every registered model's)
into the scalar and SoA rows of :func:`auvcli.vehicle.dynamics_numba.rows_of`, on one vehicle's scalars
(``jr`` an int row). No Python ``if`` on values; the only loop is over the fixed :data:`NSTRIP` strips.

Inputs are in auvcli's convention, the NPS AUV II's, shared by every model: a positive rudder
turns the vehicle to port (negative yaw acceleration), a positive stern plane pitches the nose
down. MSS ``remus100.m`` has the opposite rudder sign (``delta_r > 0`` turns to starboard), so
:func:`forces` reads the rudder as ``delta_r,MSS = -delta_r`` (once, where the inputs
are read); the stern plane and the propeller are passed through.

Coefficients are the columns :data:`COEFS` of the packed array ``C`` (built by
:func:`auvcli.vehicle.remus100.compile_model`); a force group switched off has its
coefficients zeroed there, so the equations carry no switches.
"""

from __future__ import annotations

import math

import numpy as np

from auvcli.vehicle.kinematics import body_from_ned, euler_rates, euler_trig, ned_from_body, safe_cos

#: Packed coefficient columns (SI): rigid body (inertia about the CG), added-mass diagonal, linear
#: damping diagonal and the surge and sway decay rates, weight/buoyancy and r_B, lift/drag, cross-flow,
#: propeller, fins, then M^-1 row by row (36 columns).
COEFS: tuple[str, ...] = (
    "m", "xg", "yg", "zg", "Ixg", "Iyg", "Izg",
    "A11", "A22", "A33", "A44", "A55", "A66",
    "D11", "D22", "D33", "D44", "D55", "D66", "surge_decay", "sway_decay",
    "W", "B", "xb", "yb", "zb",
    "qS", "CD0", "CLa", "kind",
    "qcf", "L",
    "rhoD4", "rhoD5", "Dp", "wake", "tdf", "KT0", "KTs", "KQ0", "KQs", "Kscale",
    "qAr", "qAs", "xr", "xs",
) + tuple(f"Minv{i}{j}" for i in range(6) for j in range(6))

(I_M, I_XG, I_YG, I_ZG, I_IX, I_IY, I_IZ,
 I_A11, I_A22, I_A33, I_A44, I_A55, I_A66,
 I_D11, I_D22, I_D33, I_D44, I_D55, I_D66, I_DECAY, I_SDECAY,
 I_W, I_B, I_XB, I_YB, I_ZB,
 I_QS, I_CD0, I_CLA, I_KIND,
 I_QCF, I_L,
 I_RD4, I_RD5, I_DP, I_WAKE, I_TDF, I_KT0, I_KTS, I_KQ0, I_KQS, I_KSCALE,
 I_QAR, I_QAS, I_XR, I_XS, I_MINV) = range(47)

#: Number of cross-flow strips over [-L/2, L/2], evaluated at their midpoints (MSS crossFlowDrag.m).
NSTRIP = 20
#: Revolutions per radian: the propeller law is in rev/s, the input in rad/s.
REV_PER_RAD = 1.0 / (2.0 * math.pi)


def coriolis(C, jr, ur, vr, wr, p, q, r) -> tuple:
    """-C(nu_r) nu_r. Rigid body in the linear-velocity-independent form about the CG moved to the CO (spheroid.m):
    f = m omega x (v_r + omega x r_G), moment r_G x f + omega x (I_g omega)."""
    m = C[jr, I_M]
    xg = C[jr, I_XG]
    yg = C[jr, I_YG]
    zg = C[jr, I_ZG]
    ug = ur + q * zg - r * yg
    vg = vr + r * xg - p * zg
    wg = wr + p * yg - q * xg
    fx = m * (q * wg - r * vg)
    fy = m * (r * ug - p * wg)
    fz = m * (p * vg - q * ug)
    hx = C[jr, I_IX] * p
    hy = C[jr, I_IY] * q
    hz = C[jr, I_IZ] * r
    kx = yg * fz - zg * fy + q * hz - r * hy
    ky = zg * fx - xg * fz + r * hx - p * hz
    kz = xg * fy - yg * fx + p * hy - q * hx
    # Added mass: m2c(M_A, nu_r) with remus100.m's zeroed entries C_A(5,1), (5,3), (6,1), (6,2)
    # and their transposes (heave-pitch and Munk couplings); the rest, row by row.
    a2 = C[jr, I_A22] * vr
    a3 = C[jr, I_A33] * wr
    b1 = C[jr, I_A44] * p
    b2 = C[jr, I_A55] * q
    b3 = C[jr, I_A66] * r
    return (-fx, -(fy - a3 * p), -(fz + a2 * p), -(kx + a3 * vr - a2 * wr + b3 * q - b2 * r),
            -(ky - b3 * p + b1 * r), -(kz + b2 * p - b1 * q))


def damping(C, jr, Ur, ur, vr, wr, p, q, r) -> tuple:
    """-D nu_r (Dmtrx.m; D11 and D22 decay as exp(-3 U_r), remus100.m) + lift/drag of the hull (forceLiftDrag.m with
    coeffLiftDrag.m, sigma = 0) + cross-flow drag by strip theory (crossFlowDrag.m)."""
    alpha = np.arctan2(wr, ur)
    cl = C[jr, I_CLA] * alpha
    cd = C[jr, I_CD0] + C[jr, I_KIND] * cl * cl
    dyn = C[jr, I_QS] * Ur * Ur
    ca = np.cos(alpha)
    sa = np.sin(alpha)
    X = -C[jr, I_D11] * np.exp(-C[jr, I_DECAY] * Ur) * ur - ca * dyn * cd + sa * dyn * cl
    Z = -C[jr, I_D33] * wr - sa * dyn * cd - ca * dyn * cl
    Y = -C[jr, I_D22] * np.exp(-C[jr, I_SDECAY] * Ur) * vr
    M = -C[jr, I_D55] * q
    N = -C[jr, I_D66] * r
    L = C[jr, I_L]
    k = C[jr, I_QCF]
    for i in range(NSTRIP):
        xs = L * ((i + 0.5) / NSTRIP - 0.5)
        vx = vr + xs * r          # local sway flow
        wx = wr - xs * q          # local heave flow
        dy = k * np.abs(vx) * vx
        dz = k * np.abs(wx) * wx
        Y = Y - dy
        Z = Z - dz
        M = M + xs * dz
        N = N - xs * dy
    return X, Y, Z, -C[jr, I_D44] * p, M, N


def restoring(C, jr, cf, sf, ct, st) -> tuple:
    """-g(eta) (gRvect.m) with R31 = -sin(theta), R32 = cos(theta) sin(phi), R33 = cos(theta) cos(phi)"""
    W = C[jr, I_W]
    B = C[jr, I_B]
    r31 = -st
    r32 = ct * sf
    r33 = ct * cf
    gx = C[jr, I_XG] * W - C[jr, I_XB] * B
    gy = C[jr, I_YG] * W - C[jr, I_YB] * B
    gz = C[jr, I_ZG] * W - C[jr, I_ZB] * B
    wb = W - B
    return (wb * r31, wb * r32, wb * r33, gy * r33 - gz * r32, gz * r31 - gx * r33, gx * r32 - gy * r31)


def controls(C, jr, Ur, ur, vr, wr, dr, ds, n) -> tuple:
    """tau of remus100.m: rudder and stern-plane lift and drag, propeller thrust and roll torque (linear K_T(J_a),
    K_Q(J_a) for forward thrust, the J_a = 0 values when braking)."""
    urh2 = ur * ur + vr * vr
    urv2 = ur * ur + wr * wr
    yr = -C[jr, I_QAR] * urh2 * dr
    zs = -C[jr, I_QAS] * urv2 * ds
    nr = n * REV_PER_RAD
    an = np.abs(nr)
    fwd = np.maximum(np.sign(nr), 0.0)
    # advance speed from the through-water speed U_r (the propeller sees the water); remus100.m takes
    # Va = 0.944 U with U over ground: the same in zero current (README "Deliberate differences")
    va = C[jr, I_WAKE] * Ur / C[jr, I_DP]
    xp = C[jr, I_RD4] * (C[jr, I_KT0] * an * nr + C[jr, I_KTS] * va * an * fwd)
    kp = C[jr, I_RD5] * (C[jr, I_KQ0] * an * nr + C[jr, I_KQS] * va * an * fwd)
    return (C[jr, I_TDF] * xp + yr * dr + zs * ds, yr, zs, C[jr, I_KSCALE] * kp,
            -C[jr, I_XS] * zs, C[jr, I_XR] * yr)


def forces(C, jr, X, xr, U, ui, cn, ce, cd) -> tuple:
    """tau (6) of M nu_r_dot = tau, the current in BODY (3) and the sines and cosines (6); the state is X[xr], the
    inputs U[ui], the current (cn, ce, cd) in NED"""
    cf, sf, ct, st, cp, sp = euler_trig(X, xr)
    uc, vc, wc = body_from_ned(cf, sf, ct, st, cp, sp, cn, ce, cd)
    ur = X[xr, 0] - uc
    vr = X[xr, 1] - vc
    wr = X[xr, 2] - wc
    p = X[xr, 3]
    q = X[xr, 4]
    r = X[xr, 5]
    Ur = np.sqrt(ur * ur + vr * vr + wr * wr)
    c = coriolis(C, jr, ur, vr, wr, p, q, r)
    d = damping(C, jr, Ur, ur, vr, wr, p, q, r)
    g = restoring(C, jr, cf, sf, ct, st)
    # auvcli's input convention (the NPS AUV II's, every model): +rudder turns to port (r_dot < 0);
    # remus100.m's +rudder turns to starboard, so the rudder is read negated, here only. The stern
    # plane's conventions agree (+delta_s pitches the nose down, q_dot < 0, in both).
    t = controls(C, jr, Ur, ur, vr, wr, -U[ui, 0], U[ui, 1], U[ui, 2])
    tau = (c[0] + d[0] + g[0] + t[0], c[1] + d[1] + g[1] + t[1], c[2] + d[2] + g[2] + t[2],
           c[3] + d[3] + g[3] + t[3], c[4] + d[4] + g[4] + t[4], c[5] + d[5] + g[5] + t[5])
    return tau, (uc, vc, wc), (cf, sf, ct, st, cp, sp)


def minv_row(C, jr, i, t) -> float:
    """The minv_row row kernel (see the module docstring)."""
    k = I_MINV + 6 * i
    return (C[jr, k] * t[0] + C[jr, k + 1] * t[1] + C[jr, k + 2] * t[2] + C[jr, k + 3] * t[3]
            + C[jr, k + 4] * t[4] + C[jr, k + 5] * t[5])


def derivative_row(C, jr, X, xr, U, ui, cn, ce, cd) -> tuple:
    """dx/dt (12): nu_dot = M^-1 tau + nu_c_dot, eta_dot = J(eta) nu"""
    tau, cb, tr = forces(C, jr, X, xr, U, ui, cn, ce, cd)
    p = X[xr, 3]
    q = X[xr, 4]
    r = X[xr, 5]
    u = X[xr, 0]
    v = X[xr, 1]
    w = X[xr, 2]
    xd, yd, zd = ned_from_body(tr[0], tr[1], tr[2], tr[3], tr[4], tr[5], u, v, w)
    phid, thetad, psid = euler_rates(tr[0], tr[1], safe_cos(tr[2]), tr[3], p, q, r)
    return (minv_row(C, jr, 0, tau) - (q * cb[2] - r * cb[1]),
            minv_row(C, jr, 1, tau) - (r * cb[0] - p * cb[2]),
            minv_row(C, jr, 2, tau) - (p * cb[1] - q * cb[0]),
            minv_row(C, jr, 3, tau), minv_row(C, jr, 4, tau), minv_row(C, jr, 5, tau),
            xd, yd, zd, phid, thetad, psid)


def derivative(X, xr, U, us_, Cur, cr, par, jr, flags, out, orow) -> None:
    """:func:`derivative_row` in the row signature of :func:`auvcli.vehicle.dynamics_terms.derivative`.

    ``us_ = (row, n_inputs)`` (the first 3 inputs read), ``par = (C, XS, n_st, Minv, MA)`` (only ``C``
    read: the force groups are folded into it), ``flags[0]``: whether ``Cur[cr]`` (NED, m/s) is read
    (the other flags are those of the NPS AUV II's groups: unused). Writes ``out[orow, 0:12]``.
    """
    cn = 0.0
    ce = 0.0
    cd = 0.0
    if flags[0]:
        cn = Cur[cr, 0]
        ce = Cur[cr, 1]
        cd = Cur[cr, 2]
    d = derivative_row(par[0], jr, X, xr, U, us_[0], cn, ce, cd)
    for k in range(12):
        out[orow, k] = d[k]


#: The functions compiled into the rows (:func:`auvcli.vehicle.dynamics_numba.jit_terms`), and the kinematics
#: they call (:mod:`auvcli.vehicle.kinematics`).
TERMS = ("coriolis", "damping", "restoring", "controls", "forces", "minv_row", "derivative_row", "derivative")
KINEMATICS = ("euler_trig", "body_from_ned", "ned_from_body", "euler_rates", "safe_cos")
