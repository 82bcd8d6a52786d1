"""The REMUS 100 AUV (Fossen 2021, sec. 8.4.2; MSS ``remus100.m``; after Prestero 2001), batched NumPy.

Same state and input layout as :mod:`auvcli.vehicle.dynamics`: ``x`` = (u v w p q r x y z phi theta
psi), SI, NED, zyx Euler angles; ``u`` = (rudder rad, stern plane rad, propeller rad/s). Parameters
come from ``configs/vehicles/remus100.toml`` (read by :mod:`auvcli.config.remus_file`); the
equations are :mod:`auvcli.vehicle.remus100_terms` (one source, also the numba kernel's).

What differs from MSS ``remus100.m`` (last revision entry 2025-04-25), on purpose:

- the rudder sign is auvcli's (the NPS AUV II's, every model): +rudder turns to port; the
  equations read ``delta_r,MSS = -delta_r`` (remus100.m: +rudder turns to starboard). The stern
  plane and propeller signs already agree (+stern plane pitches the nose down);
- inputs are not saturated inside the model (limits belong to the actuators, as for the NPS AUV II);
- the time derivative of the current is the full ``-(omega x v_c,body)`` for a constant NED current
  (remus100.m keeps only the yaw-rate part; they agree for p = q = 0 and no vertical current);
- the 2-D cross-flow drag coefficient is one constant (``crossflow_drag_coefficient``, the value of
  MSS ``cylinderDrag.m`` below Re = 2e5) instead of its Reynolds-number table, so the model stays
  smooth for trim and linearisation;
- the water density is one environment value; the rigid-body mass uses its own density.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np

from auvcli.vehicle import remus100_terms as terms
from auvcli.vehicle.models import CompiledModel

#: Input names and units (the same layout as the NPS AUV II's).
INPUT_NAMES: tuple[str, ...] = ("rudder", "stern_plane", "propeller")
INPUT_UNITS: tuple[str, ...] = ("rad", "rad", "rad/s")

Number = float | np.ndarray

#: The Monte Carlo spread of the REMUS 100: (parameter, spread group of ``[montecarlo.spread]``), in the
#: order of the random stream words. Each axis group scales that axis's damping and lift figures;
#: ``mass`` scales the density of the spheroid (mass and inertia together; B = W x buoyancy_ratio
#: follows, so the vehicle stays neutrally buoyant); the inertia follows from the spheroid, so the
#: ``inertia`` group has no parameter of this model.
SPREAD: tuple[tuple[str, str], ...] = (
    ("surge_time_constant", "surge"), ("hull_drag_coefficient", "surge"), ("surge_damping_decay", "surge"),
    ("sway_time_constant", "sway"), ("crossflow_drag_coefficient", "sway"), ("sway_damping_decay", "sway"),
    ("planform_fraction", "heave"), ("oswald_efficiency", "heave"),
    ("roll_damping_ratio", "roll"), ("roll_added_inertia_ratio", "roll"),
    ("pitch_damping_ratio", "pitch"), ("stern_plane_lift_coefficient", "pitch"),
    ("yaw_time_constant", "yaw"), ("rudder_lift_coefficient", "yaw"),
    ("mass_density", "mass"),
)


@dataclasses.dataclass(frozen=True)
class Remus100Params:
    """Physical parameters of the REMUS 100 model (SI; each number may carry one batch axis).

    The rigid-body and added mass follow from a prolate spheroid with semi-axes
    ``a = spheroid_scale L/2``, ``b = spheroid_scale D/2`` (spheroid.m, imlay61.m).
    See ``configs/vehicles/remus100.toml`` for every value's source.
    """

    name: str
    source: str
    length: Number                      # L, m
    diameter: Number                    # D, m
    spheroid_scale: Number              # semi-axes scale (MSS: 1.0096 to give m = 31.9 kg)
    mass_density: Number                # kg/m^3, density of the spheroid that gives m
    gravity: Number                     # m/s^2
    buoyancy_ratio: Number              # B / W
    cg: tuple[Number, Number, Number]   # r_G from the CO, m
    cb: tuple[Number, Number, Number]   # r_B from the CO, m
    roll_added_inertia_ratio: Number    # r44: A44 = r44 I_x
    surge_time_constant: Number         # T1, s
    sway_time_constant: Number          # T2 (= T3), s
    yaw_time_constant: Number           # T6, s
    roll_damping_ratio: Number          # zeta4
    pitch_damping_ratio: Number         # zeta5
    surge_damping_decay: Number         # s/m: D11 exp(-k U_r)
    sway_damping_decay: Number          # s/m: D22 exp(-k U_r)
    planform_fraction: Number           # S = fraction L D
    hull_drag_coefficient: Number       # Cd on the frontal area pi b^2
    oswald_efficiency: Number           # e of the induced drag
    crossflow_drag_coefficient: Number  # 2-D Cd of the strips
    propeller_diameter: Number          # m
    thrust_deduction: Number            # t
    wake_fraction: Number               # w: V_a = (1 - w) U_r
    kt0: Number                         # K_T(J_a = 0)
    kq0: Number                         # K_Q(J_a = 0)
    kt_max: Number                      # K_T(J_a_max)
    kq_max: Number                      # K_Q(J_a_max)
    ja_max: Number                      # J_a at full speed
    roll_torque_scale: Number           # factor on K_prop (remus100.m: 1/10)
    rudder_area: Number                 # m^2
    stern_plane_area: Number            # m^2
    rudder_lift_coefficient: Number     # CL_delta_r
    stern_plane_lift_coefficient: Number  # CL_delta_s
    rudder_x: Number                    # m
    stern_plane_x: Number               # m
    water_density: Number = 1026.0      # rho, kg/m^3 (environment)
    fin_limit: float = math.radians(20.0)           # rad (rudder and stern planes)
    propeller_limit: float = 1525.0 * math.pi / 30.0  # rad/s
    fin_time_constant: float = 0.1      # s
    propeller_time_constant: float = 1.0  # s
    fin_rate_limit: float = math.inf    # rad/s

    @property
    def batch_shape(self) -> tuple[int, ...]:
        """Common broadcast shape of the numeric fields (``()`` for one vehicle)."""
        shapes = [np.shape(v) for f in dataclasses.fields(self) if f.name not in ("name", "source")
                  for v in (getattr(self, f.name) if f.name in ("cg", "cb") else (getattr(self, f.name),))]
        return np.broadcast_shapes(*shapes)

    def replace(self, **changes) -> Remus100Params:
        """A copy with some fields changed (e.g. arrays for a batch)."""
        return dataclasses.replace(self, **changes)

    def map_numeric(self, fn) -> Remus100Params:
        """A copy with ``fn`` applied to every numeric field of the equations (not the actuator limits)."""
        ch = {f.name: getattr(self, f.name) for f in dataclasses.fields(self) if f.name in _NUMERIC}
        ch = {k: tuple(fn(c) for c in v) if k in ("cg", "cb") else fn(v) for k, v in ch.items()}
        return dataclasses.replace(self, **ch)

    def broadcast(self, batch: int) -> Remus100Params:
        """A batched copy of a single-vehicle set, repeated ``batch`` times."""
        return self.map_numeric(lambda v: np.full(batch, float(v)) if np.ndim(v) == 0 else v)

    def index(self, i: int) -> Remus100Params:
        """Vehicle ``i`` of a batched set, as a single-vehicle set."""
        return self.map_numeric(lambda v: float(np.asarray(v)[i]) if np.ndim(v) else v)

    def select(self, idx) -> Remus100Params:
        """The vehicles at indices (or boolean mask) ``idx`` of a batched set."""
        return self.map_numeric(lambda v: np.asarray(v)[idx] if np.ndim(v) else v)

    def spread(self, f, n: int) -> Remus100Params:
        """``n`` vehicles around this one: each parameter of :data:`SPREAD` times its factor ``f[name]`` (n,)."""
        return self.broadcast(n).replace(**{name: getattr(self, name) * np.asarray(f[name], float)
                                            for name, _ in SPREAD})

    @staticmethod
    def spread_quantities() -> tuple[tuple[str, str], ...]:
        """(parameter, spread group) of the Monte Carlo spread (:data:`SPREAD`)."""
        return SPREAD


#: Fields of :class:`Remus100Params` that the equations read (batchable); the rest are names and actuator limits.
_NUMERIC = frozenset(f.name for f in dataclasses.fields(Remus100Params)) - {
    "name", "source", "fin_limit", "propeller_limit", "fin_time_constant", "propeller_time_constant", "fin_rate_limit"}


@dataclasses.dataclass(frozen=True, eq=False)
class Remus100Model(CompiledModel):
    """Compiled REMUS 100 model: packed coefficients and the factored mass matrix.

    Attributes
    ----------
    params : Remus100Params
    M, M_inv, M_A, M_RB : ndarray, shape (*P, 6, 6)
        Mass matrix M_RB + M_A about the CO, its inverse, the added and the rigid-body mass.
    D : ndarray, shape (*P, 6, 6)
        Linear damping matrix at zero speed (D11 decays as exp(-k U_r) in the equations).
    C : ndarray, shape (*P, len(COEFS))
        The coefficients of :mod:`auvcli.vehicle.remus100_terms` (switched-off groups zeroed).
    damping, hydrostatics, controls : bool
        Which force groups are on.
    """

    params: Remus100Params
    D: np.ndarray
    damping: bool = True
    hydrostatics: bool = True
    controls: bool = True

    @property
    def XS(self) -> np.ndarray:
        """No strip stations (the compiled rows' station array, ``(*P, 1)``, unread: the strips are fixed)."""
        return np.zeros(self.batch_shape + (1,))

    @property
    def hydrodynamics(self) -> bool:
        """The damping group, under the NPS AUV II's name for its hydrodynamic forces (the loops' flag)."""
        return self.damping

    def derivative(self, x: np.ndarray, u: np.ndarray, current_ned: np.ndarray | None = None) -> np.ndarray:
        """State derivative dx/dt, shape broadcast(x, u)[..., 12].

        Parameters
        ----------
        x : ndarray, shape (..., *P, 12)
            State, SI.
        u : ndarray, shape (..., *P, 3)
            Inputs [rudder rad, stern plane rad, propeller rad/s].
        current_ned : ndarray, shape (..., 3), optional
            Constant, irrotational ocean current in NED, m/s.
        """
        X, U, Cur = _arrays(x, u, current_ned)
        d = terms.derivative_row(self.C, Ellipsis, X, Ellipsis, U, Ellipsis, *Cur)
        return np.stack(np.broadcast_arrays(*d), -1)

    def generalized_forces(self, x: np.ndarray, u: np.ndarray, current_ned: np.ndarray | None = None) -> np.ndarray:
        """Right-hand side tau of M nu_r_dot = tau (N, N m), shape (..., 6)."""
        X, U, Cur = _arrays(x, u, current_ned)
        tau = terms.forces(self.C, Ellipsis, X, Ellipsis, U, Ellipsis, *Cur)[0]
        return np.stack(np.broadcast_arrays(*tau), -1)


def _arrays(x, u, current_ned):
    if current_ned is None:
        return np.asarray(x, dtype=float), np.asarray(u, dtype=float), (0.0, 0.0, 0.0)
    cur = np.asarray(current_ned, dtype=float)
    return np.asarray(x, dtype=float), np.asarray(u, dtype=float), (cur[..., 0], cur[..., 1], cur[..., 2])


def spheroid_mass(params: Remus100Params) -> dict[str, np.ndarray]:
    """Mass, inertia about the CG and added-mass diagonal of the spheroid (Fossen 2021, sec. 8.4.2).

    Returns
    -------
    dict
        ``m`` (kg), ``I`` (3, about the CG, kg m^2) and ``MA`` (6, the diagonal of M_A) arrays.
    """
    f = lambda v: np.asarray(v, dtype=float)  # noqa: E731
    a = f(params.spheroid_scale) * f(params.length) / 2.0
    b = f(params.spheroid_scale) * f(params.diameter) / 2.0
    vol = 4.0 / 3.0 * math.pi * a * b * b
    m = f(params.mass_density) * vol
    ix, iy = 0.4 * m * b * b, 0.2 * m * (a * a + b * b)
    # Lamb's k-factors of the displaced water (imlay61.m)
    mw = f(params.water_density) * vol
    e = np.sqrt(1.0 - (b / a) ** 2)
    lg = np.log((1.0 + e) / (1.0 - e))
    alpha0 = 2.0 * (1.0 - e * e) / e**3 * (0.5 * lg - e)
    beta0 = 1.0 / e**2 - (1.0 - e * e) / (2.0 * e**3) * lg
    k1, k2 = alpha0 / (2.0 - alpha0), beta0 / (2.0 - beta0)
    kp = e**4 * (beta0 - alpha0) / ((2.0 - e * e) * (2.0 * e * e - (2.0 - e * e) * (beta0 - alpha0)))
    iyw = 0.2 * mw * (a * a + b * b)
    ma = [mw * k1, mw * k2, mw * k2, f(params.roll_added_inertia_ratio) * 0.4 * mw * b * b, kp * iyw, kp * iyw]
    return {"m": m, "I": (ix, iy, iy), "MA": ma, "a": a, "b": b}


def compile_model(
    params: Remus100Params, *, damping: bool = True, hydrostatics: bool = True, controls: bool = True,
) -> Remus100Model:
    """Mass matrices, damping and the packed coefficients of the REMUS 100 model, once.

    Parameters
    ----------
    params : Remus100Params
        Single or batched (one leading axis) parameters.
    damping : bool
        Linear damping, hull lift/drag and cross-flow drag (off: the undamped model).
    hydrostatics : bool
        Weight and buoyancy g(eta).
    controls : bool
        Fin and propeller forces.

    Returns
    -------
    Remus100Model
    """
    P = params.batch_shape
    f = lambda v: np.broadcast_to(np.asarray(v, dtype=float), P).copy()  # noqa: E731
    s = spheroid_mass(params)
    m = f(s["m"])
    xg, yg, zg = (f(c) for c in params.cg)
    xb, yb, zb = (f(c) for c in params.cb)
    Ig = [f(c) for c in s["I"]]
    # M_RB = H(r_G)^T diag(m, m, m, I_g) H(r_G) (spheroid.m; Fossen 2021, eq. 3.44 with I_g about the CG)
    S = _skew(xg, yg, zg)
    MRB = np.zeros(P + (6, 6))
    MRB[..., 0, 0] = MRB[..., 1, 1] = MRB[..., 2, 2] = m
    MRB[..., :3, 3:] = -m[..., None, None] * S
    MRB[..., 3:, :3] = m[..., None, None] * S
    MRB[..., 3:, 3:] = np.einsum("...ij,...jk->...ik", -m[..., None, None] * S, S)
    for i in range(3):
        MRB[..., 3 + i, 3 + i] += Ig[i]
    MA = np.zeros(P + (6, 6))
    for i in range(6):
        MA[..., i, i] = f(s["MA"][i])
    M = MRB + MA
    M_inv = np.linalg.inv(M)
    rho = f(params.water_density)
    W = m * f(params.gravity)
    # Dmtrx.m: natural frequencies from the metacentric height z_G - z_B
    w4 = np.sqrt(W * (zg - zb) / M[..., 3, 3])
    w5 = np.sqrt(W * (zg - zb) / M[..., 4, 4])
    T2 = f(params.sway_time_constant)
    d = [M[..., 0, 0] / f(params.surge_time_constant), M[..., 1, 1] / T2, M[..., 2, 2] / T2,
         M[..., 3, 3] * 2.0 * f(params.roll_damping_ratio) * w4,
         M[..., 4, 4] * 2.0 * f(params.pitch_damping_ratio) * w5,
         M[..., 5, 5] / f(params.yaw_time_constant)]
    D = np.zeros(P + (6, 6))
    for i in range(6):
        D[..., i, i] = d[i]
    L, Dh = f(params.length), f(params.diameter)
    area = f(params.planform_fraction) * L * Dh
    ar = Dh * Dh / area                                 # aspect ratio b^2 / S, span = D
    Dp = f(params.propeller_diameter)
    on_d, on_h, on_c = float(damping), float(hydrostatics), float(controls)
    k = dict(
        m=m, xg=xg, yg=yg, zg=zg, Ixg=Ig[0], Iyg=Ig[1], Izg=Ig[2],
        **{f"A{i + 1}{i + 1}": MA[..., i, i] for i in range(6)},
        **{f"D{i + 1}{i + 1}": d[i] * on_d for i in range(6)},
        surge_decay=f(params.surge_damping_decay), sway_decay=f(params.sway_damping_decay),
        W=W * on_h, B=W * f(params.buoyancy_ratio) * on_h, xb=xb, yb=yb, zb=zb,
        qS=0.5 * rho * area * on_d, CD0=f(params.hull_drag_coefficient) * math.pi * f(s["b"]) ** 2 / area,
        CLa=math.pi * ar / (1.0 + np.sqrt(1.0 + (ar / 2.0) ** 2)),
        kind=1.0 / (math.pi * f(params.oswald_efficiency) * ar),
        qcf=0.5 * rho * Dh * f(params.crossflow_drag_coefficient) * L / terms.NSTRIP * on_d, L=L,
        rhoD4=rho * Dp**4 * on_c, rhoD5=rho * Dp**5 * on_c, Dp=Dp, wake=1.0 - f(params.wake_fraction),
        tdf=1.0 - f(params.thrust_deduction), KT0=f(params.kt0), KQ0=f(params.kq0),
        KTs=(f(params.kt_max) - f(params.kt0)) / f(params.ja_max),
        KQs=(f(params.kq_max) - f(params.kq0)) / f(params.ja_max), Kscale=f(params.roll_torque_scale),
        qAr=0.5 * rho * f(params.rudder_area) * f(params.rudder_lift_coefficient) * on_c,
        qAs=0.5 * rho * f(params.stern_plane_area) * f(params.stern_plane_lift_coefficient) * on_c,
        xr=f(params.rudder_x), xs=f(params.stern_plane_x),
        **{f"Minv{i}{j}": M_inv[..., i, j] for i in range(6) for j in range(6)},
    )
    C = np.stack([np.broadcast_to(k[name], P) for name in terms.COEFS], -1)
    return Remus100Model(params=params, M=M, M_inv=M_inv, M_A=MA, M_RB=MRB, D=D, C=C,
                         damping=damping, hydrostatics=hydrostatics, controls=controls)


def _skew(a, b, c):
    z = np.zeros_like(a)
    return np.stack([np.stack([z, -c, b], -1), np.stack([c, z, -a], -1), np.stack([-b, a, z], -1)], -2)


def kinetic_energy(model: Remus100Model, x: np.ndarray) -> np.ndarray:
    """1/2 nu^T M nu (J), with M = M_RB + M_A."""
    nu = np.asarray(x, float)[..., :6]
    return 0.5 * np.einsum("...i,...ij,...j->...", nu, model.M, nu)
