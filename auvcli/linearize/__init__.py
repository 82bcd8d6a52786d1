"""Linearisation of the NPS AUV II about a trim point (paper eqs. 7-10).

Two routes to the yaw-plane model (states v, r, psi; input rudder):

- :func:`analytic_yaw` — the paper's small-perturbation model, eqs. 7-8 (w = p = q =
  phi = theta = 0, u = u0), giving the A, b of eq. 9;
- :func:`numeric` — central finite differences of the full 12-state nonlinear model at
  trim (the paper's MATLAB ``linmod``), from which :meth:`LinearModel.subsystem` extracts
  the yaw plane of eq. 10.

Both return :class:`LinearModel`, whose matrices carry a leading batch axis (one per
speed) and whose :meth:`LinearModel.to_ss` gives a python-control ``StateSpace`` with
named states and inputs. The diving plane's analytic models and their comparison with
:func:`numeric` are in :mod:`auvcli.linearize.dive`.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable
from typing import TYPE_CHECKING

import numpy as np

if TYPE_CHECKING:
    import control
    import pandas as pd

from auvcli.errors import UsageError
from auvcli.trim import TrimPoint, check_speed_range
from auvcli.vehicle.dynamics import (  # the planes' signals are the state layout's (re-exported here)
    DIVE_INPUTS,
    DIVE_REDUCED_STATES,
    DIVE_STATES,
    INPUT_NAMES,
    INPUT_UNITS,
    STATE_NAMES,
    STATE_UNITS,
    YAW_INPUTS,
    YAW_STATES,
    Model,
)
from auvcli.vehicle.models import compile_model, for_params
from auvcli.vehicle.params import VehicleParams

#: Unit of every signal name (SI; the propeller input is in rad/s).
UNITS: dict[str, str] = dict(zip(STATE_NAMES + INPUT_NAMES, STATE_UNITS + INPUT_UNITS, strict=True))
#: Relative step of the central differences (~ cube root of machine epsilon).
REL_STEP = 6e-6
#: Typical magnitude of each state / input; the step is REL_STEP * max(|value|, scale).
STATE_SCALE = np.array([1.0] * 6 + [1.0] * 3 + [1.0] * 3)
INPUT_SCALE = np.array([1.0, 1.0, 10.0])


@dataclasses.dataclass(frozen=True)
class LinearModel:
    """A batch of linear models dx/dt = A x + B u about operating points.

    Attributes
    ----------
    A : ndarray, (S, n, n)
        State matrices, one per speed.
    B : ndarray, (S, n, m)
        Input matrices.
    states, inputs : tuple of str
        Signal names (see :data:`auvcli.vehicle.dynamics.STATE_NAMES`).
    speed : ndarray, (S,)
        Trim speed of each model, m/s.
    method : str
        ``"numeric"`` or ``"analytic"``.
    """

    A: np.ndarray
    B: np.ndarray
    states: tuple[str, ...]
    inputs: tuple[str, ...]
    speed: np.ndarray
    method: str

    def __len__(self) -> int:
        return len(self.speed)

    def subsystem(self, states: tuple[str, ...] = YAW_STATES,
                  inputs: tuple[str, ...] = YAW_INPUTS) -> LinearModel:
        """Rows/columns of the named states and inputs (e.g. the yaw plane of eq. 10)."""
        si = [self.states.index(s) for s in states]
        ii = [self.inputs.index(s) for s in inputs]
        return LinearModel(self.A[:, si][:, :, si], self.B[:, si][:, :, ii], tuple(states),
                           tuple(inputs), self.speed, self.method)

    def yaw(self) -> LinearModel:
        """The yaw-plane subsystem (v, r, psi; rudder)."""
        return self.subsystem(YAW_STATES, YAW_INPUTS)

    def dive(self) -> LinearModel:
        """The diving-plane subsystem (w, q, theta, z; stern plane) of a full model."""
        return self.subsystem(DIVE_STATES, DIVE_INPUTS)

    def dive_reduced(self) -> LinearModel:
        """The reduced diving model (q, theta, z; stern plane): the w row and column dropped.

        Dropping them is the linear form of w = 0 as a state: the q row keeps every entry
        of the full model except the w column, so what the inverse mass matrix makes of
        the heave-pitch added-mass coupling stays in it (compare
        :func:`analytic_dive_reduced`, which drops w_dot from the pitch equation too).
        """
        src = self if self.states == DIVE_STATES else self.dive()
        return src.subsystem(DIVE_REDUCED_STATES, DIVE_INPUTS)

    @property
    def plane(self) -> str:
        """Which model this is, from its states: ``yaw``, ``dive``, ``dive_reduced``, ``full`` or ``model``."""
        planes = {YAW_STATES: "yaw", DIVE_STATES: "dive", DIVE_REDUCED_STATES: "dive_reduced",
                  tuple(STATE_NAMES): "full"}
        return planes.get(tuple(self.states), "model")

    def to_ss(self, i: int = 0) -> control.StateSpace:
        """Model ``i`` as a python-control state-space object with named signals.

        Named ``{method}_{plane}_u{speed}`` with the point written ``p``, e.g. ``numeric_dive_u0p75``.
        """
        import control  # lazy: importing python-control costs ~1 s (scipy.signal)

        n = len(self.states)
        name = f"{self.method}_{self.plane}_u{self.speed[i]:g}".replace(".", "p")
        return control.ss(self.A[i], self.B[i], np.eye(n), np.zeros((n, len(self.inputs))),
                          states=list(self.states), inputs=list(self.inputs), outputs=list(self.states), name=name)

    def frames(self, i: int = 0) -> tuple[pd.DataFrame, pd.DataFrame]:
        """A and B of model ``i`` as labelled DataFrames."""
        import pandas as pd  # lazy: the CLI's start-up must not load pandas

        return (pd.DataFrame(self.A[i], index=self.states, columns=self.states),
                pd.DataFrame(self.B[i], index=self.states, columns=self.inputs))

    def to_pandas(self) -> pd.DataFrame:
        """Every entry of A and B in long form: speed_mps, matrix ("A"/"B"), row, column, value."""
        import pandas as pd  # lazy, like the rest of this module

        rows = []
        for i, s in enumerate(self.speed):
            for name, M, cols in (("A", self.A[i], self.states), ("B", self.B[i], self.inputs)):
                for r, rn in enumerate(self.states):
                    for c, cn in enumerate(cols):
                        rows.append((float(s), name, rn, cn, float(M[r, c])))
        return pd.DataFrame(rows, columns=["speed_mps", "matrix", "row", "column", "value"])

    def record(self, i: int = 0) -> dict:
        """JSON-ready dict of model ``i``."""
        return {"speed_mps": float(self.speed[i]), "method": self.method,
                "states": list(self.states), "inputs": list(self.inputs),
                "state_units": [UNITS[n] for n in self.states], "input_units": [UNITS[n] for n in self.inputs],
                "A": self.A[i].tolist(), "B": self.B[i].tolist()}


def jacobians(
    f: Callable[[np.ndarray, np.ndarray], np.ndarray],
    x0: np.ndarray,
    u0: np.ndarray,
    *,
    state_scale: np.ndarray | None = None,
    input_scale: np.ndarray | None = None,
    rel_step: float = REL_STEP,
) -> tuple[np.ndarray, np.ndarray]:
    """Central-difference Jacobians of ``f(x, u)`` at ``(x0, u0)``, all points at once.

    Parameters
    ----------
    f : callable
        ``f(x, u) -> dx/dt``, vectorised over leading axes; it is called once, on a batch
        of shape ``(2 (n + m), *batch, n)``.
    x0 : ndarray, (*batch, n)
        Operating states.
    u0 : ndarray, (*batch, m)
        Operating inputs.
    state_scale, input_scale : ndarray, optional
        Typical magnitudes; the step of variable i is ``rel_step * max(|x0_i|, scale_i)``.
    rel_step : float
        Relative step.

    Returns
    -------
    A : ndarray, (*batch, n, n)
    B : ndarray, (*batch, n, m)
    """
    x0 = np.asarray(x0, float)
    u0 = np.asarray(u0, float)
    n, m = x0.shape[-1], u0.shape[-1]
    sx = np.ones(n) if state_scale is None else np.asarray(state_scale, float)
    su = np.ones(m) if input_scale is None else np.asarray(input_scale, float)
    z0 = np.concatenate([x0, np.broadcast_to(u0, x0.shape[:-1] + (m,))], -1)
    h = rel_step * np.maximum(np.abs(z0), np.concatenate([sx, su]))  # (*batch, n+m)
    k = n + m
    eye = np.eye(k)
    # perturbation axis first, so parameter batches broadcast against the trailing axes
    # (for an unbatched point, z0.ndim == 1, this is eye itself: shape (k, k))
    dz = eye.reshape((k,) + (1,) * (z0.ndim - 1) + (k,))
    dz = dz * h[None]
    zp = np.concatenate([z0[None] + dz, z0[None] - dz], 0)  # (2k, *batch, k)
    fz = np.asarray(f(zp[..., :n], zp[..., n:]))
    diff = (fz[:k] - fz[k:]) / (2.0 * np.moveaxis(h, -1, 0)[..., None])  # (k, *batch, n)
    J = np.moveaxis(diff, 0, -1)  # (*batch, n, k)
    return J[..., :, :n], J[..., :, n:]


def numeric(params: VehicleParams, tp: TrimPoint, *, model: Model | None = None, alone: bool = False
            ) -> LinearModel:
    """Full 12-state linearisation of the nonlinear model at the trim points (``linmod``).

    Parameters
    ----------
    params : VehicleParams
        Vehicle parameters (single, or batched with one vehicle per trim point).
    tp : TrimPoint
        Operating points.
    model : Model, optional
        Compiled model of ``params``.
    alone : bool
        Linearise each point in a call of its own (single vehicle), so that its model is a function of
        that point alone: the same bytes in any batch (the model's batched mass-matrix product is a BLAS
        call whose summation order depends on the batch size, ~1e-16). Default: all points at once.

    Returns
    -------
    LinearModel
        12 states, 3 inputs, one model per trim point.
    """
    model = model or compile_model(params)
    if alone:
        if params.batch_shape:
            raise UsageError("numeric: alone=True needs a single vehicle")
        parts = [jacobians(model.derivative, tp.state[i:i + 1], tp.inputs[i:i + 1], state_scale=STATE_SCALE,
                           input_scale=INPUT_SCALE) for i in range(len(tp))]
        A, B = (np.concatenate([p[q] for p in parts]) for q in (0, 1))
    else:
        A, B = jacobians(model.derivative, tp.state, tp.inputs,
                         state_scale=STATE_SCALE, input_scale=INPUT_SCALE)
    return LinearModel(A, B, STATE_NAMES, INPUT_NAMES, tp.speed.copy(), "numeric")


def eq8_coefficients(params: VehicleParams, speed: float | np.ndarray) -> dict[str, np.ndarray]:
    """Dimensional coefficients of the paper's eq. 8 at speed u0.

    Returns
    -------
    dict
        ``Yvdot, Yrdot, Yv, Yr, Xudot, Ydr, Nvdot, Nrdot, Nv, Nr, Ndr`` (the barred
        quantities; Ydr and Ndr include the u0^2 factor as eq. 8 prints them).
    """
    for_params(params).check_analytic("yaw", "analytic linearisation")  # the NPS AUV II's derivatives only
    u0 = np.asarray(speed, float)
    rho, L, d = params.water_density, params.length, params.derivatives
    h = 0.5 * rho
    return {
        "Yvdot": h * d["Yvdot"] * L**3 + 0 * u0, "Yrdot": h * d["Yrdot"] * L**4 + 0 * u0,
        "Yv": h * d["Yv"] * L**2 + 0 * u0, "Yr": h * d["Yr"] * L**3 + 0 * u0,
        "Xudot": h * d["Xudot"] * L**3 + 0 * u0, "Ydr": h * d["Ydr"] * L**2 * u0**2,
        "Nvdot": h * d["Nvdot"] * L**4 + 0 * u0, "Nrdot": h * d["Nrdot"] * L**5 + 0 * u0,
        "Nv": h * d["Nv"] * L**3 + 0 * u0, "Nr": h * d["Nr"] * L**4 + 0 * u0,
        "Ndr": h * d["Ndr"] * L**3 * u0**2,
    }


def analytic_yaw(params: VehicleParams, speeds: float | np.ndarray) -> LinearModel:
    """The small-perturbation yaw-plane model of eqs. 7-8 (A, b of eq. 9).

    Parameters
    ----------
    params : VehicleParams
        Single-vehicle or batched parameters.
    speeds : float or array_like
        Forward speeds u0, m/s.

    Returns
    -------
    LinearModel
        States (v, r, psi), input rudder.
    """
    u0 = analytic_speeds(speeds)
    c = eq8_coefficients(params, u0)
    m, xg, Iz = params.mass, params.cg[0], params.inertia[2]
    S = len(u0)
    Ml = batched(S, (2, 2), {(0, 0): m - c["Yvdot"], (0, 1): m * xg - c["Yrdot"],
                             (1, 0): m * xg - c["Nvdot"], (1, 1): Iz - c["Nrdot"]})
    R = batched(S, (2, 2), {(0, 0): c["Yv"] * u0, (0, 1): (c["Yr"] - m) * u0,
                            (1, 0): c["Nv"] * u0, (1, 1): c["Nr"] * u0})
    bb = np.stack([c["Ydr"], c["Ndr"]], -1)[..., None]
    return plane_model(Ml, R, bb, {(2, 1): 1.0}, YAW_STATES, YAW_INPUTS, u0)


def analytic_speeds(speeds: float | np.ndarray) -> np.ndarray:
    """The forward speeds u0 (m/s) of an analytic model as an array (S,), checked against the speed envelope."""
    u0 = np.atleast_1d(np.asarray(speeds, float))
    check_speed_range(u0, "linear model")
    return u0


def batched(S: int, shape: tuple[int, ...], entries: dict[tuple[int, ...], object]) -> np.ndarray:
    """A batch of S zero matrices of ``shape`` with the given entries set.

    Parameters
    ----------
    S : int
        Batch size.
    shape : tuple of int
        Shape of one matrix.
    entries : dict
        ``{(i, j): value}``; a value is a scalar or an array (S,).

    Returns
    -------
    ndarray, (S, *shape)
    """
    out = np.zeros((S, *shape))
    for ij, value in entries.items():
        out[(slice(None), *ij)] = value
    return out


def plane_model(Ml: np.ndarray, R: np.ndarray, bb: np.ndarray, kinematics: dict[tuple[int, int], object],
                states: tuple[str, ...], inputs: tuple[str, ...], u0: np.ndarray) -> LinearModel:
    """The analytic model of a plane ``Ml nu_dot = R x + bb delta`` (two velocity states first) and
    the kinematic rows below them.

    Parameters
    ----------
    Ml : ndarray, (S, 2, 2)
        Mass matrix of the two velocity states (rigid body and added mass).
    R : ndarray, (S, 2, k)
        Force and moment per unit of the first k states.
    bb : ndarray, (S, 2, 1)
        Force and moment per unit of the input.
    kinematics : dict
        ``{(i, j): value}``: the entries of A below the first two rows.
    states, inputs : tuple of str
        Names.
    u0 : ndarray, (S,)
        Speeds, m/s.

    Returns
    -------
    LinearModel
    """
    n = len(states)
    A = batched(len(u0), (n, n), kinematics)
    A[:, :2, :R.shape[2]] = np.linalg.solve(Ml, R)
    B = np.zeros((len(u0), n, 1))
    B[:, :2] = np.linalg.solve(Ml, bb)
    return LinearModel(A, B, states, inputs, u0, "analytic")


# --- diving plane ------------------------------------------------------------------------
