"""The 6-DOF nonlinear NPS AUV II model, vectorised over a leading batch axis.

State ``x`` (shape ``(..., 12)``), SI units, NED earth frame, zyx Euler angles:

===== ========= ====== ==============================================
index name      unit   meaning
===== ========= ====== ==============================================
0     u         m/s    surge velocity, body frame
1     v         m/s    sway velocity, body frame
2     w         m/s    heave velocity, body frame
3     p         rad/s  roll rate, body frame
4     q         rad/s  pitch rate, body frame
5     r         rad/s  yaw rate, body frame
6     x         m      north position, NED
7     y         m      east position, NED
8     z         m      down position (depth), NED
9     phi       rad    roll angle
10    theta     rad    pitch angle
11    psi       rad    yaw (heading) angle
===== ========= ====== ==============================================

Input ``u`` (shape ``(..., 3)`` or ``(..., 5)``): rudder delta_r (rad), stern plane
delta_s (rad), propeller speed n (rad/s; rpm only at the CLI/config boundary), and
optionally the port and starboard bow planes (rad, default 0).

The equations are written once, in :mod:`auvcli.vehicle.dynamics_terms`: :meth:`Model.derivative` runs
them as plain NumPy on whole arrays, the compiled rows (:func:`auvcli.vehicle.dynamics_numba.rows_of`,
inlined into the compiled loop) on scalars, one vehicle per row. This module holds the coefficients
(:func:`compile_model`) and the state tables.

Equations (Healey & Lienard 1993; Fossen 2021 ch. 3 and 6; shared/reference/nps-auv-ii.md)::

    (M_RB + M_A) nu_dot = -C_RB(nu) nu + tau_hydro(nu_r) + tau_ctrl(nu_r, u)
                          + tau_crossflow(nu_r) - g(eta) + M_A nu_c_dot
    eta_dot = diag(R_zyx, T_zyx) nu

- Rigid body: ``C_RB`` in the velocity-independent parametrisation of Fossen (2021,
  eq. 3.63), i.e. Newton-Euler about the body origin with ``r_G`` offset; skew-symmetric,
  so with hydrodynamics, hydrostatics and controls off ``nu^T M_RB nu`` is conserved.
- Hydrodynamics: the nondimensional derivative terms of the reference page (without the
  rigid-body parts folded into them there), evaluated on the velocity relative to the water
  ``nu_r = nu - [R^T v_c, 0]``.
- Ocean current: constant and irrotational in NED; the added-mass term acts on the relative
  acceleration, giving the rotation term ``M_A [-(omega x v_c,body), 0]``.

Singular points, guarded explicitly:

- u_r -> 0 in the propulsion model: the thrust term is evaluated in its regular form
  ``r2 C_d0 (a|a| - u_r|u_r|)`` with ``a = 0.012 n`` (identical to the reference for
  u_r > 0, no division), and the wake factor ``epsilon`` uses ``max(u_r, U_MIN)``; every
  term that carries epsilon also carries a factor of u_r, so they vanish continuously.
  The model is only meant for u_r > 0 (no astern running).
- Zero cross-flow speed: the strip integrand ``D (v + x r) / U_cf`` is bounded by
  ``C U_cf`` and is evaluated with ``U_cf`` floored at ``UCF_MIN``, so it tends to 0.
- theta -> +-90 deg: see :func:`auvcli.vehicle.kinematics.euler_rate_matrix`.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np

from auvcli.vehicle import dynamics_terms as terms
from auvcli.vehicle.dynamics_terms import COEFS, PROP_K, U_MIN, UCF_MIN
from auvcli.vehicle.models import CompiledModel
from auvcli.vehicle.params import VehicleParams

STATE_NAMES: tuple[str, ...] = ("u", "v", "w", "p", "q", "r", "x", "y", "z", "phi", "theta", "psi")
STATE_UNITS: tuple[str, ...] = ("m/s",) * 3 + ("rad/s",) * 3 + ("m",) * 3 + ("rad",) * 3
INPUT_NAMES: tuple[str, ...] = ("rudder", "stern_plane", "propeller")
INPUT_UNITS: tuple[str, ...] = ("rad", "rad", "rad/s")
BOW_INPUT_NAMES: tuple[str, ...] = ("bow_port", "bow_starboard")
#: The control planes' subsystems of this layout (linearised in :mod:`auvcli.linearize`, designed for in
#: :mod:`auvcli.control.spec`): yaw (sway velocity, yaw rate, heading; rudder), diving (heave velocity,
#: pitch rate, pitch, depth; stern plane) and the reduced Healey-Lienard diving model (w neglected: w = 0).
YAW_STATES: tuple[str, ...] = ("v", "r", "psi")
YAW_INPUTS: tuple[str, ...] = ("rudder",)
DIVE_STATES: tuple[str, ...] = ("w", "q", "theta", "z")
DIVE_INPUTS: tuple[str, ...] = ("stern_plane",)
DIVE_REDUCED_STATES: tuple[str, ...] = ("q", "theta", "z")

__all__ = ["BOW_INPUT_NAMES", "COEFS", "CT_K", "DIVE_INPUTS", "DIVE_REDUCED_STATES", "DIVE_STATES", "INPUT_NAMES",
           "INPUT_UNITS", "PROP_K", "STATE_NAMES", "STATE_UNITS", "UCF_MIN", "U_MIN", "YAW_INPUTS", "YAW_STATES",
           "Model", "compile_model", "kinetic_energy", "mass_matrices", "state_derivative"]

#: Thrust coefficient factor of the wake model: Ct = 0.008 L^2 |prop| prop / 2.
CT_K = 0.008


@dataclasses.dataclass(frozen=True, eq=False)
class Model(CompiledModel):
    """Compiled model: dimensional coefficients and the factored mass matrix.

    Build with :func:`compile_model`; evaluate with :meth:`derivative`. Arrays carry the
    parameter batch shape ``P`` (``()`` for one vehicle); states passed to
    :meth:`derivative` must broadcast as ``(..., *P, 12)``.

    Attributes
    ----------
    params : VehicleParams
        The parameters it was compiled from.
    M : ndarray
        Mass matrix M_RB + M_A, shape ``(*P, 6, 6)``.
    M_inv : ndarray
        Its inverse (computed once), shape ``(*P, 6, 6)``.
    M_A : ndarray
        Added-mass matrix, shape ``(*P, 6, 6)``.
    M_RB : ndarray
        Rigid-body mass matrix, shape ``(*P, 6, 6)``.
    C : ndarray
        The dimensional coefficients packed, shape ``(*P, n_coef)``, columns
        :data:`~auvcli.vehicle.dynamics_terms.COEFS` (what the equations read).
    XS : ndarray
        Cross-flow station positions along the hull (m), shape ``(*P, n_st)``.
    hydrodynamics, hydrostatics, controls : bool
        Which force groups are switched on (all on for the real vehicle).
    """

    params: VehicleParams
    XS: np.ndarray
    hydrodynamics: bool = True
    hydrostatics: bool = True
    controls: bool = True

    def derivative(
        self, x: np.ndarray, u: np.ndarray, current_ned: np.ndarray | None = None
    ) -> np.ndarray:
        """State derivative dx/dt of the 6-DOF model.

        Parameters
        ----------
        x : ndarray, shape (..., 12)
            State (see module docstring), SI.
        u : ndarray, shape (..., 3) or (..., 5)
            Inputs [rudder rad, stern plane rad, propeller rad/s, (bow port, bow stbd rad)].
        current_ned : ndarray, shape (..., 3), optional
            Ocean current velocity in NED, m/s (constant, irrotational).

        Returns
        -------
        ndarray, shape broadcast(x, u)[..., 12]
        """
        return state_derivative(self, x, u, current_ned)

    def generalized_forces(
        self, x: np.ndarray, u: np.ndarray, current_ned: np.ndarray | None = None
    ) -> np.ndarray:
        """Right-hand side of M nu_dot = tau (all forces and moments, N and N m), shape ``(..., 6)``.

        Parameters and broadcasting as :meth:`derivative`.
        """
        args, shape = _rows(self, x, u, current_ned)
        tau, _ = terms.generalized_forces(*args)
        return np.stack(np.broadcast_arrays(*tau), -1).reshape(shape + (6,))


def compile_model(
    params: VehicleParams, *, hydrodynamics: bool = True, hydrostatics: bool = True,
    controls: bool = True,
) -> Model:
    """Compute dimensional coefficients and factor the mass matrix, once.

    Parameters
    ----------
    params : VehicleParams
        Single or batched parameter set.
    hydrodynamics : bool
        Include added mass, hydrodynamic derivative terms and cross-flow drag.
    hydrostatics : bool
        Include weight and buoyancy (restoring forces g(eta)).
    controls : bool
        Include fin, propeller and propulsion forces.

    Returns
    -------
    Model
    """
    P = params.batch_shape
    f = lambda v: np.broadcast_to(np.asarray(v, dtype=float), P).copy()  # noqa: E731
    L, rho = f(params.length), f(params.water_density)
    r2, r3, r4, r5 = (0.5 * rho * L**n for n in (2, 3, 4, 5))
    d = {k: f(v) for k, v in params.derivatives.items()}
    m = f(params.mass)
    xg, yg, zg = (f(c) for c in params.cg)
    Ix, Iy, Iz = (f(c) for c in params.inertia)
    Ixy, Iyz, Ixz = (f(c) for c in params.products_of_inertia)

    MRB, MA = mass_matrices(params, hydrodynamics=hydrodynamics)
    M = MRB + MA
    M_inv = np.linalg.inv(M)

    scale = {2: r2, 3: r3, 4: r4, 5: r5}
    # Dimensional coefficient = nondimensional derivative x scaling r_n.
    order = {
        # surge
        "Xvv": 2, "Xww": 2, "Xvr": 3, "Xwq": 3, "Xvp": 3, "Xqq": 4, "Xrr": 4, "Xpr": 4, "Xpp": 4,
        "Xrdr": 3, "Xqds": 3, "Xqdb2": 3, "Xvdr": 2, "Xwds": 2, "Xwdb2": 2, "Xdsds": 2,
        "Xdrdr": 2, "Xqdsn": 3, "Xwdsn": 2, "Xdsdsn": 2,
        # sway
        "Yv": 2, "Yvw": 2, "Yp": 3, "Yr": 3, "Yvq": 3, "Ywp": 3, "Ywr": 3, "Ypq": 4, "Yqr": 4,
        "Ydr": 2,
        # heave
        "Zw": 2, "Zvv": 2, "Zq": 3, "Zvp": 3, "Zvr": 3, "Zpp": 4, "Zpr": 4, "Zrr": 4,
        "Zds": 2, "Zdb2": 2, "Zqn": 3, "Zwn": 2, "Zdsn": 2,
        # roll
        "Kv": 3, "Kvw": 3, "Kp": 4, "Kr": 4, "Kvq": 4, "Kwp": 4, "Kwr": 4, "Kpq": 5, "Kqr": 5,
        "Kpn": 4, "Kprop": 3, "Kdb2": 3,
        # pitch
        "Muw": 3, "Mvv": 3, "Muq": 4, "Mvp": 4, "Mvr": 4, "Mpp": 5, "Mpr": 5, "Mrr": 5,
        "Mqn": 4, "Mwn": 3, "Mdsn": 3, "Mds": 3, "Mdb2": 3,
        # yaw
        "Nv": 3, "Nvw": 3, "Np": 4, "Nr": 4, "Nvq": 4, "Nwp": 4, "Nwr": 4, "Npq": 5, "Nqr": 5,
        "Nprop": 3, "Ndr": 3,
    }
    hydro_on = 1.0 if hydrodynamics else 0.0
    k = {name: scale[o] * d[name] * hydro_on for name, o in order.items()}
    n_st = params.crossflow_stations
    xs = L[..., None] * np.linspace(-0.5, 0.5, n_st)  # station positions, (*P, n_st)
    dx = L / (n_st - 1)
    k.update(
        m=m, xg=xg, yg=yg, zg=zg, Ix=Ix, Iy=Iy, Iz=Iz, Ixy=Ixy, Iyz=Iyz, Ixz=Ixz,
        W=f(params.weight), B=f(params.buoyancy), xb=f(params.cb[0]), yb=f(params.cb[1]),
        zb=f(params.cb[2]),
        thrust=r2 * f(params.hull_drag_coefficient),
        Ct1=CT_K * L**2 / 2.0,
        # cross-flow: the constant factors rho/2 * C * h * dx
        cfy=0.5 * rho * f(params.crossflow_drag_y) * f(params.section_height) * dx * hydro_on,
        cfz=0.5 * rho * f(params.crossflow_drag_z) * f(params.section_width) * dx * hydro_on,
    )
    C = np.empty(P + (len(COEFS),))
    for j, name in enumerate(COEFS):
        C[..., j] = k[name]
    return Model(params=params, M=M, M_inv=M_inv, M_A=MA, M_RB=MRB, C=C, XS=np.ascontiguousarray(xs),
                 hydrodynamics=hydrodynamics, hydrostatics=hydrostatics, controls=controls)


def mass_matrices(params: VehicleParams, *, hydrodynamics: bool = True) -> tuple[np.ndarray, np.ndarray]:
    """The rigid-body and added mass matrices M_RB, M_A of ``params`` (M = M_RB + M_A), shape ``(*P, 6, 6)``.

    Parameters
    ----------
    params : VehicleParams
        Single or batched parameter set.
    hydrodynamics : bool
        Include the added mass (else M_A = 0).

    Returns
    -------
    M_RB, M_A : ndarray
    """
    P = params.batch_shape
    f = lambda v: np.broadcast_to(np.asarray(v, dtype=float), P).copy()  # noqa: E731
    L, rho = f(params.length), f(params.water_density)
    r3, r4, r5 = (0.5 * rho * L**n for n in (3, 4, 5))
    d = {k: f(v) for k, v in params.derivatives.items()}
    m = f(params.mass)
    xg, yg, zg = (f(c) for c in params.cg)
    Ix, Iy, Iz = (f(c) for c in params.inertia)
    Ixy, Iyz, Ixz = (f(c) for c in params.products_of_inertia)

    # Rigid-body mass matrix (Fossen 2021, eq. 3.44).
    S_rg = _skew(xg, yg, zg)
    MRB = np.zeros(P + (6, 6))
    MRB[..., 0, 0] = MRB[..., 1, 1] = MRB[..., 2, 2] = m
    MRB[..., :3, 3:] = -m[..., None, None] * S_rg
    MRB[..., 3:, :3] = m[..., None, None] * S_rg
    MRB[..., 3:, 3:] = np.stack(
        [np.stack([Ix, -Ixy, -Ixz], -1), np.stack([-Ixy, Iy, -Iyz], -1),
         np.stack([-Ixz, -Iyz, Iz], -1)], -2)

    # Added mass (reference page: r3 / r4 / r5 scaling of the acceleration derivatives).
    MA = np.zeros(P + (6, 6))
    if hydrodynamics:
        MA[..., 0, 0] = -r3 * d["Xudot"]
        MA[..., 1, 1] = -r3 * d["Yvdot"]
        MA[..., 1, 3] = -r4 * d["Ypdot"]
        MA[..., 1, 5] = -r4 * d["Yrdot"]
        MA[..., 2, 2] = -r3 * d["Zwdot"]
        MA[..., 2, 4] = -r4 * d["Zqdot"]
        MA[..., 3, 1] = -r4 * d["Kvdot"]
        MA[..., 3, 3] = -r5 * d["Kpdot"]
        MA[..., 3, 5] = -r5 * d["Krdot"]
        MA[..., 4, 2] = -r4 * d["Mwdot"]
        MA[..., 4, 4] = -r5 * d["Mqdot"]
        MA[..., 5, 1] = -r4 * d["Nvdot"]
        MA[..., 5, 3] = -r5 * d["Npdot"]
        MA[..., 5, 5] = -r5 * d["Nrdot"]
    return MRB, MA


def _skew(a, b, c):
    z = np.zeros_like(a)
    return np.stack([np.stack([z, -c, b], -1), np.stack([c, z, -a], -1),
                     np.stack([-b, a, z], -1)], -2)


def _rows(model: Model, x, u, current_ned) -> tuple:
    """The arguments of :func:`auvcli.vehicle.dynamics_terms.generalized_forces` / ``derivative`` but ``out``,
    and the broadcast batch shape of the result.

    A batch: the whole arrays, every row ``Ellipsis``. One vehicle (a batch of size 1): rows of length 1
    addressed by the int row 0, as in the compiled kernel (NumPy scalars: ~4x faster than 0-d arrays).
    """
    x = np.asarray(x, dtype=float)
    u = np.asarray(u, dtype=float)
    cur = None if current_ned is None else np.asarray(current_ned, dtype=float)
    shape = np.broadcast_shapes(x.shape[:-1], u.shape[:-1], () if cur is None else cur.shape[:-1],
                                model.batch_shape)
    flags = (cur is not None, model.hydrodynamics, model.hydrostatics, model.controls)
    C, XS, Minv, MA = model.C, model.XS, model.M_inv, model.M_A
    if math.prod(shape) != 1:
        return (x, ..., u, (..., u.shape[-1]), cur, ..., (C, XS, XS.shape[-1], Minv, MA), ..., flags), shape
    par = (C.reshape(1, -1), XS.reshape(1, -1), XS.shape[-1], Minv.reshape(1, 6, 6), MA.reshape(1, 6, 6))
    return (x.reshape(1, 12), 0, u.reshape(1, -1), (0, u.shape[-1]), None if cur is None else cur.reshape(1, 3),
            0, par, 0, flags), shape


def state_derivative(
    model: Model, x: np.ndarray, u: np.ndarray, current_ned: np.ndarray | None = None
) -> np.ndarray:
    """dx/dt of the 6-DOF model; see :meth:`Model.derivative`.

    One call of :func:`auvcli.vehicle.dynamics_terms.derivative`, the function the compiled kernel runs per
    vehicle, on whole arrays (the rows are ``Ellipsis``; one vehicle: int rows).
    """
    args, shape = _rows(model, x, u, current_ned)
    if args[1] is ...:
        out = np.empty(shape + (12,))
        terms.derivative(*args, out, ...)
        return out
    out = np.empty((1, 12))
    terms.derivative(*args, out, 0)
    return out.reshape(shape + (12,))


def _matvec(Mx: np.ndarray, vec: np.ndarray) -> np.ndarray:
    if Mx.ndim == 2:
        return vec @ Mx.T
    return np.einsum("...ij,...j->...i", Mx, vec)


def kinetic_energy(model: Model, x: np.ndarray, rigid_only: bool = True) -> np.ndarray:
    """Kinetic energy 1/2 nu^T M nu, J (rigid-body mass only by default)."""
    nu = np.asarray(x, float)[..., :6]
    Mx = model.M_RB if rigid_only else model.M
    return 0.5 * np.einsum("...i,...i->...", nu, _matvec(Mx, nu))
