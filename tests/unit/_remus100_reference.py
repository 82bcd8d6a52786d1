"""A second computation of the REMUS 100 equations, in matrix form, for the checks (not a test module).

Written from the published equations (Fossen 2021, sec. 8.4.2 and ch. 3, 6; MSS ``remus100.m`` and
its library: spheroid.m, imlay61.m, m2c.m, Dmtrx.m, coeffLiftDrag.m, forceLiftDrag.m,
crossFlowDrag.m, gRvect.m, Hmtrx.m, Smtrx.m, Rzyx.m, Tzyx.m) and reading the vehicle file with
``tomllib`` itself: no code of ``auvcli.vehicle.remus100*`` and no numbers from it. The matrices are
built whole (M, C(nu_r), D, g) and the state derivative is
``[nu_c_dot + M^-1 (tau + tau_liftdrag + tau_crossflow - C nu_r - D nu_r - g), J(eta) nu]``.

Where the model departs from remus100.m on purpose (see :mod:`auvcli.vehicle.remus100`) this does
the same: no input saturation, full nu_c_dot = -(omega x v_c) for a constant NED current, one
constant cross-flow drag coefficient. The strips use remus100.m's literal form (local heave flow
w + x q, pitch moment -sum x dZ), which the model writes as w - x q and +sum x dZ: equal because
the strip midpoints are symmetric about the CO.
"""

from __future__ import annotations

import math
import tomllib
from pathlib import Path

import numpy as np

from auvcli.resources import configs_dir

FILE = configs_dir() / "vehicles" / "remus100.toml"


def data(path: Path = FILE) -> dict:
    """The vehicle file's tables, as read by tomllib."""
    with open(path, "rb") as fh:
        return tomllib.load(fh)


def Smtrx(a) -> np.ndarray:
    """S(a) with S(a) b = a x b (Smtrx.m)."""
    return np.array([[0.0, -a[2], a[1]], [a[2], 0.0, -a[0]], [-a[1], a[0], 0.0]])


def Hmtrx(r) -> np.ndarray:
    """H(r) = [I S(r)^T; 0 I] (Hmtrx.m)."""
    H = np.eye(6)
    H[:3, 3:] = Smtrx(r).T
    return H


def m2c(M: np.ndarray, nu: np.ndarray) -> np.ndarray:
    """C(nu) from a 6x6 inertia matrix (m2c.m, Fossen 2021, Theorem 3.2)."""
    M = 0.5 * (M + M.T)
    a = M[:3, :3] @ nu[:3] + M[:3, 3:] @ nu[3:]
    b = M[3:, :3] @ nu[:3] + M[3:, 3:] @ nu[3:]
    C = np.zeros((6, 6))
    C[:3, 3:] = -Smtrx(a)
    C[3:, :3] = -Smtrx(a)
    C[3:, 3:] = -Smtrx(b)
    return C


def Rzyx(phi, theta, psi) -> np.ndarray:
    cphi, sphi, cth, sth, cpsi, spsi = (math.cos(phi), math.sin(phi), math.cos(theta), math.sin(theta),
                                        math.cos(psi), math.sin(psi))
    return np.array([
        [cpsi * cth, -spsi * cphi + cpsi * sth * sphi, spsi * sphi + cpsi * cphi * sth],
        [spsi * cth, cpsi * cphi + sphi * sth * spsi, -cpsi * sphi + sth * spsi * cphi],
        [-sth, cth * sphi, cth * cphi]])


def Tzyx(phi, theta) -> np.ndarray:
    cphi, sphi, cth, tth = math.cos(phi), math.sin(phi), math.cos(theta), math.tan(theta)
    return np.array([[1.0, sphi * tth, cphi * tth], [0.0, cphi, -sphi], [0.0, sphi / cth, cphi / cth]])


class Reference:
    """The REMUS 100 of the vehicle file in matrix form, at water density ``rho``."""

    def __init__(self, d: dict, rho: float = 1026.0) -> None:
        h, dm, ld, pr, fi = d["hull"], d["damping"], d["lift_drag"], d["propeller"], d["fins"]
        self.rho = rho
        self.L, self.D = h["length_m"], h["diameter_m"]
        a, b = h["spheroid_scale"] * self.L / 2, h["spheroid_scale"] * self.D / 2
        self.a, self.b = a, b
        self.r_bg, self.r_bb = np.array(h["cg_m"]), np.array(h["cb_m"])
        # spheroid.m: rigid body about the CG, moved to the CO
        m = 4 / 3 * math.pi * h["mass_density_kg_m3"] * a * b**2
        self.m, self.Ig = m, np.diag([0.4 * m * b**2, 0.2 * m * (a**2 + b**2), 0.2 * m * (a**2 + b**2)])
        H = Hmtrx(self.r_bg)
        self.H = H
        self.MRB = H.T @ np.diag([m, m, m, *np.diag(self.Ig)]) @ H
        # imlay61.m: Lamb's k-factors of the displaced water
        mw = 4 / 3 * math.pi * rho * a * b**2
        e = math.sqrt(1 - (b / a) ** 2)
        al = 2 * (1 - e**2) / e**3 * (0.5 * math.log((1 + e) / (1 - e)) - e)
        be = 1 / e**2 - (1 - e**2) / (2 * e**3) * math.log((1 + e) / (1 - e))
        k1, k2 = al / (2 - al), be / (2 - be)
        kp = e**4 * (be - al) / ((2 - e**2) * (2 * e**2 - (2 - e**2) * (be - al)))
        Iyw = 0.2 * mw * (a**2 + b**2)
        self.MA = np.diag([mw * k1, mw * k2, mw * k2, h["roll_added_inertia_ratio"] * 0.4 * mw * b**2,
                           kp * Iyw, kp * Iyw])
        self.M = self.MRB + self.MA
        self.W = m * h["gravity_m_s2"]
        self.B = h["buoyancy_ratio"] * self.W
        # Dmtrx.m for a submerged vehicle
        M = self.M
        gm = self.r_bg[2] - self.r_bb[2]
        w4, w5 = math.sqrt(self.W * gm / M[3, 3]), math.sqrt(self.W * gm / M[4, 4])
        T2 = dm["sway_time_constant_s"]
        self.D0 = np.diag([M[0, 0] / dm["surge_time_constant_s"], M[1, 1] / T2, M[2, 2] / T2,
                           M[3, 3] * 2 * dm["roll_damping_ratio"] * w4, M[4, 4] * 2 * dm["pitch_damping_ratio"] * w5,
                           M[5, 5] / dm["yaw_time_constant_s"]])
        self.decay = dm["surge_damping_decay_s_m"]
        self.sway_decay = dm["sway_damping_decay_s_m"]
        self.S = ld["planform_fraction"] * self.L * self.D
        self.CD_0 = ld["hull_drag_coefficient"] * math.pi * b**2 / self.S
        self.e_osw = ld["oswald_efficiency"]
        self.Cd2 = d["crossflow"]["drag_coefficient"]
        self.pr, self.fi = pr, fi

    def liftdrag(self, alpha: float, U_r: float) -> np.ndarray:
        """forceLiftDrag.m with coeffLiftDrag.m (linear lift, sigma = 0), span D, area S."""
        AR = self.D**2 / self.S
        CL = math.pi * AR / (1 + math.sqrt(1 + (AR / 2) ** 2)) * alpha
        CD = self.CD_0 + CL**2 / (math.pi * self.e_osw * AR)
        Fd, Fl = 0.5 * self.rho * U_r**2 * self.S * CD, 0.5 * self.rho * U_r**2 * self.S * CL
        return np.array([math.cos(alpha) * -Fd - math.sin(alpha) * -Fl, 0, math.sin(alpha) * -Fd
                         + math.cos(alpha) * -Fl, 0, 0, 0])

    def crossflow(self, nu_r: np.ndarray) -> np.ndarray:
        """crossFlowDrag.m: 20 strips at their midpoints, draft T = D."""
        n, dx, T = 20, self.L / 20, self.D
        Yh = Zh = Mh = Nh = 0.0
        for i in range(1, n + 1):
            xL = -self.L / 2 + (i - 0.5) * dx
            Uh = abs(nu_r[1] + xL * nu_r[5]) * (nu_r[1] + xL * nu_r[5])
            Uv = abs(nu_r[2] + xL * nu_r[4]) * (nu_r[2] + xL * nu_r[4])
            Yh -= 0.5 * self.rho * T * self.Cd2 * Uh * dx
            Zh -= 0.5 * self.rho * T * self.Cd2 * Uv * dx
            Mh -= 0.5 * self.rho * T * self.Cd2 * xL * Uv * dx
            Nh -= 0.5 * self.rho * T * self.Cd2 * xL * Uh * dx
        return np.array([0, Yh, Zh, 0, Mh, Nh])

    def tau(self, nu_r: np.ndarray, ui: np.ndarray) -> np.ndarray:
        """Propeller and fins of remus100.m (n in rad/s here, rps inside)."""
        pr, fi, rho = self.pr, self.fi, self.rho
        dr, ds, n = ui[0], ui[1], ui[2] / (2 * math.pi)
        U_r = float(np.linalg.norm(nu_r[:3]))
        Dp, Va = pr["diameter_m"], (1 - pr["wake_fraction"]) * U_r
        if n > 0:
            Xp = rho * Dp**4 * (pr["kt0"] * abs(n) * n + (pr["kt_max"] - pr["kt0"]) / pr["ja_max"] * (Va / Dp) * abs(n))
            Kp = rho * Dp**5 * (pr["kq0"] * abs(n) * n + (pr["kq_max"] - pr["kq0"]) / pr["ja_max"] * (Va / Dp) * abs(n))
        else:
            Xp = rho * Dp**4 * pr["kt0"] * abs(n) * n
            Kp = rho * Dp**5 * pr["kq0"] * abs(n) * n
        U_rh2, U_rv2 = nu_r[0] ** 2 + nu_r[1] ** 2, nu_r[0] ** 2 + nu_r[2] ** 2
        Ar, As = fi["rudder_area_m2"] * fi["rudder_lift_coefficient"], fi["stern_plane_area_m2"] * \
            fi["stern_plane_lift_coefficient"]
        X_r, X_s = -0.5 * rho * U_rh2 * Ar * dr**2, -0.5 * rho * U_rv2 * As * ds**2
        Y_r, Z_s = -0.5 * rho * U_rh2 * Ar * dr, -0.5 * rho * U_rv2 * As * ds
        return np.array([(1 - pr["thrust_deduction"]) * Xp + X_r + X_s, Y_r, Z_s, pr["roll_torque_scale"] * Kp,
                         -fi["stern_plane_x_m"] * Z_s, fi["rudder_x_m"] * Y_r])

    def g(self, R: np.ndarray) -> np.ndarray:
        """gRvect.m."""
        W, B, rg, rb = self.W, self.B, self.r_bg, self.r_bb
        return np.array([-(W - B) * R[2, 0], -(W - B) * R[2, 1], -(W - B) * R[2, 2],
                         -(rg[1] * W - rb[1] * B) * R[2, 2] + (rg[2] * W - rb[2] * B) * R[2, 1],
                         -(rg[2] * W - rb[2] * B) * R[2, 0] + (rg[0] * W - rb[0] * B) * R[2, 2],
                         -(rg[0] * W - rb[0] * B) * R[2, 1] + (rg[1] * W - rb[1] * B) * R[2, 0]])

    def C(self, nu_r: np.ndarray) -> np.ndarray:
        """C_RB(nu_2) (spheroid.m) + C_A(nu_r) (imlay61.m) with remus100.m's zeroed entries."""
        w = nu_r[3:]
        CRB_CG = np.zeros((6, 6))
        CRB_CG[:3, :3] = self.m * Smtrx(w)
        CRB_CG[3:, 3:] = -Smtrx(self.Ig @ w)
        CA = m2c(self.MA, nu_r)
        for i, j in ((4, 2), (4, 0), (5, 0), (5, 1)):
            CA[i, j] = CA[j, i] = 0.0
        return self.H.T @ CRB_CG @ self.H + CA

    def xdot(self, x: np.ndarray, ui: np.ndarray, v_c_ned=(0.0, 0.0, 0.0), *, damping: bool = True,
             hydrostatics: bool = True, controls: bool = True) -> np.ndarray:
        """dx/dt of one vehicle."""
        nu = x[:6]
        R = Rzyx(*x[9:12])
        v_c = R.T @ np.asarray(v_c_ned, float)
        nu_c = np.r_[v_c, 0, 0, 0]
        Dnu_c = np.r_[-np.cross(nu[3:], v_c), 0, 0, 0]
        nu_r = nu - nu_c
        U_r = float(np.linalg.norm(nu_r[:3]))
        f = -self.C(nu_r) @ nu_r
        if damping:
            Dm = self.D0.copy()
            Dm[0, 0] *= math.exp(-self.decay * U_r)
            Dm[1, 1] *= math.exp(-self.sway_decay * U_r)
            f += self.liftdrag(math.atan2(nu_r[2], nu_r[0]), U_r) + self.crossflow(nu_r) - Dm @ nu_r
        if hydrostatics:
            f -= self.g(R)
        if controls:
            f += self.tau(nu_r, ui)
        J = np.zeros((6, 6))
        J[:3, :3], J[3:, 3:] = R, Tzyx(x[9], x[10])
        return np.r_[Dnu_c + np.linalg.solve(self.M, f), J @ nu]
