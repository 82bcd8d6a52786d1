"""Tolerances, second computations and reference values behind the paper checks (:mod:`auvcli.paper.checks`)."""

from __future__ import annotations

import math

import numpy as np

from auvcli.linearize import jacobians
from auvcli.paper import evidence as E
from auvcli.paper import published as P
from auvcli.paper.checks.reproduction import Reproduction, _speed_index
from auvcli.vehicle import kinematics

#: Tolerance of max |J2 - T| (eq. 5, a relation between exact matrices).
FD_FLOOR = 1e-9


#: Agreement required between T(phi, theta) and T from central differences of R (step 1e-6: error ~1e-10).
T_FD_AGREEMENT = 1e-7


#: Agreement required of the Euler-angle trajectory with the exact attitude (RK4, 100 steps: ~1e-9).
T_TRAJ_AGREEMENT = 1e-6


#: Agreement between two computations of a gain or null vector (3x3, well-conditioned: round-off ~1e-12).
AGREE_RTOL = 1e-8


#: ``published.csv`` notes starting with this mark a printed design input (checked as config-vs-paper).
INPUT_NOTE = "design input"


#: Relative tolerance of the eq. 8 coefficients against the full model (finite differences).
EQ8_RTOL = 1e-6


#: Step of the force Jacobian behind the eq. 8 reference. Small, because the cross-flow drag
#: (~ v|v|) biases a central difference by c h; the forces at trim are small, so round-off is too.
EQ8_STEP = 1e-8


#: Design-model names in the order of the ``input.design_model`` check's index.
DESIGN_MODELS: tuple[str, ...] = ("numeric", "analytic", "printed-eq10")


#: Print precision of a 4-decimal number (used for relations between printed numbers).
PRINT4 = 5e-5


#: Angles (phi, theta) at which the printed eq. 5 J_2 is evaluated, rad.
EQ5_ANGLES = (math.radians(30.0), math.radians(20.0))


def euler_rate_evidence(phi: float, theta: float) -> dict[str, float]:
    """How well our Euler-rate map T agrees with its definition (the second computation behind eq. 5).

    Parameters
    ----------
    phi, theta : float
        Angles, rad.

    Returns
    -------
    dict
        ``T_vs_fd``: max |T - T_fd| with T_fd from central differences of R (defining identity
        R^T dR/dt = [omega]x); ``TJ_minus_I``: max |T J_fd - I|; ``trajectory``: the attitude
        error of Theta_dot = T omega along a trajectory (:func:`auvcli.paper.evidence.euler_rate_trajectory_error`).
    """
    T = kinematics.euler_rate_matrix(np.array(phi), np.array(theta))
    J = E.body_rate_map_fd(phi, theta)
    return {"T_vs_fd": float(np.abs(T - np.linalg.inv(J)).max()), "TJ_minus_I": float(np.abs(T @ J - np.eye(3)).max()),
            "trajectory": E.euler_rate_trajectory_error(kinematics.euler_rate_matrix)}


def eq8_reference(rep: Reproduction, speed: float) -> dict[str, float]:
    """The eq. 8 coefficients as they appear in the full model (mass matrix and force Jacobian).

    Independent of :func:`auvcli.linearize.eq8_coefficients`: the added masses are read off
    the compiled mass matrix M = M_RB + M_A, the damping and control coefficients from a
    central-difference Jacobian of the generalised forces at trim.
    """
    i = _speed_index(rep, speed)
    m, xg, Iz = rep.params.mass, rep.params.cg[0], rep.params.inertia[2]
    M = rep.model.M
    x0, u0 = rep.trim.state[i], rep.trim.inputs[i]
    Fx, Fu = jacobians(rep.model.generalized_forces, x0, u0, rel_step=EQ8_STEP)
    # rows: X Y Z K M N (0..5); states: u v w p q r ... ; input 0 = rudder
    return {
        "Xudot": m - M[0, 0], "Yvdot": m - M[1, 1], "Yrdot": m * xg - M[1, 5],
        "Nvdot": m * xg - M[5, 1], "Nrdot": Iz - M[5, 5],
        "Yv": Fx[1, 1] / speed, "Yr": Fx[1, 5] / speed + m, "Nv": Fx[5, 1] / speed,
        "Nr": Fx[5, 5] / speed + m * xg, "Ydr": Fu[1, 0], "Ndr": Fu[5, 0],
    }


def printed_ac_from_eq10() -> np.ndarray:
    """A - b K with A, b of the printed eq. 10 and K of the printed eq. 23."""
    return P.matrix("eq10.A") - np.outer(P.vector("eq10.b"), P.vector("eq23.K"))


def _printed_ac_elementwise() -> list[list[float]]:
    """A - b K from the printed eqs. 10, 23 entry by entry in plain floats (second computation of eq. 24)."""
    st = ("v", "r", "psi")
    return [[P.get(f"eq10.A.{a}.{c}").value - P.get(f"eq10.b.{a}").value * P.get(f"eq23.K.{c}").value
             for c in st] for a in st]


def input_ids() -> list[str]:
    """Ids of the printed numbers that are design inputs (``published.csv`` note "design input")."""
    return [pid for pid in P.ids("eq") if (P.get(pid).note or "").startswith(INPUT_NOTE)]


def design_inputs(rep: Reproduction) -> list[dict]:
    """The printed design inputs and the values the reproduction used (from the config).

    Returns
    -------
    list of dict
        ``id``, ``equation``, ``quantity``, ``published`` (printed), ``used`` (by the
        design of the checks), ``unit``, ``note``; phi of (28) at 0.75 m/s and of (29) at 1.5.
    """
    used = {"phi": {float(s): float(p) for s, p in zip(rep.law.speed, rep.law.phi, strict=True)}}
    speed_of = {"eq28": 0.75, "eq29": 1.5}
    out = []
    for pid in input_ids():
        pub = P.get(pid)
        eq, name = pid.split(".")[0], pid.split(".")[1]
        val = used.get(name, {}).get(speed_of.get(eq, float("nan")))
        out.append({"id": pid, "equation": pub.equation, "quantity": pub.quantity, "published": pub.value,
                    "used": val, "unit": pub.unit, "note": pub.note})
    return out


def _fmt(v) -> str:
    if np.iscomplexobj(v):  # eigenvalues: a complex pair as a+bj
        parts = (f"{_z(x.real)}{x.imag:+.4f}j" if x.imag else _z(x.real) for x in np.asarray(v))
        return "{" + ", ".join(parts) + "}"
    return "{" + ", ".join(_z(x) for x in np.asarray(v, float)) + "}"


def _z(x: float) -> str:
    """``x`` to 4 decimals, a value that rounds to zero as 0.0000 whatever its sign (BLAS-independent)."""
    return f"{round(float(x), 4) + 0.0:.4f}"
