"""Depth-design sources and speed-scaled designs for the coupled autopilot.

- :data:`ANALYTIC_DIVE`: a :class:`~auvcli.control.spec.ModelSource` giving the analytic
  diving models of :mod:`auvcli.linearize` (:func:`~auvcli.linearize.dive.analytic_dive`,
  :func:`~auvcli.linearize.dive.analytic_dive_reduced`; the trim is still solved, so a speed
  beyond the actuator limits is refused the same way as the numeric source).
- :func:`glide`: the constant-rate glide of a depth law's reaching phase.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable

import numpy as np
import pandas as pd

from auvcli.control.smc import SlidingModeLaw
from auvcli.control.spec import DesignSpec, LinearisedSource, given_trim, plane_signals
from auvcli.errors import AuvcliError, UsageError
from auvcli.linearize import LinearModel
from auvcli.linearize.dive import analytic_dive, analytic_dive_reduced
from auvcli.trim import TrimPoint, trim
from auvcli.vehicle.params import VehicleParams


@dataclasses.dataclass(frozen=True)
class AnalyticDiveSource(LinearisedSource):
    """``analytic`` models of every plane: the yaw plane (eqs. 7-9) and the diving planes."""

    def build(self, params: VehicleParams | None, speeds: np.ndarray, plane: str = "yaw", *,
              trim_points: TrimPoint | None = None) -> tuple[LinearModel, TrimPoint | None]:
        """The analytic plane model at ``speeds`` and the trim points.

        Parameters
        ----------
        params : VehicleParams or None
            Vehicle (required).
        speeds : ndarray (N,)
            Design speeds, m/s.
        plane : str
            ``yaw``, ``dive`` or ``dive-reduced``.
        trim_points : TrimPoint, optional
            The trim at ``speeds`` already solved (see :meth:`ModelSource.build`).
        """
        plane_signals(plane)
        if plane == "yaw":
            return LinearisedSource("analytic").build(params, speeds, plane, trim_points=trim_points)
        if params is None:
            raise UsageError("model analytic: needs vehicle parameters")
        tp = given_trim(trim_points, speeds) if trim_points is not None else trim(params, speeds)
        fn = analytic_dive if plane == "dive" else analytic_dive_reduced
        return fn(params, speeds), tp


#: The analytic source of the diving planes.
ANALYTIC_DIVE = AnalyticDiveSource("analytic")


def glide(law: SlidingModeLaw, i: int = 0, direction: float = 1.0) -> tuple[float, float, np.ndarray]:
    """The constant-rate glide of the reaching phase of depth law ``i`` (linear model, saturated switch).

    With sw = sat(sigma / phi) = s (|sigma| >> phi) the linear closed loop x_dot = A_c x + b g s
    has a zero pole (z's own integrator, K_z = 0): the other states settle at
    x' = -A_c'^-1 b' g s and z moves at the constant rate z_dot = A_c[z, :] x' + b_z g s. A
    descent (z_d below the vehicle: z - z_d < 0, sigma of the sign of -S_z) has s = -sign(S_z).

    Parameters
    ----------
    law : SlidingModeLaw
        Diving-plane law (z the last state).
    i : int
        Row.
    direction : float
        +1 descent (deeper), -1 ascent.

    Returns
    -------
    (float, float, ndarray)
        Depth rate z_dot (m/s; > 0 descending), stern-plane deviation from trim (rad) and the
        glide values of the other states.
    """
    if law.states[-1] != "z":
        raise UsageError(f"glide: the depth law's last state must be z, got {law.states}")
    Ac, b, K, g = law.Ac[i], law.b[i], law.K[i], float(law.switching_gain[i])
    s = -float(np.sign(law.S[i, -1])) * float(np.sign(direction))
    xp = -np.linalg.solve(Ac[:-1, :-1], b[:-1] * g * s)
    rate = float(Ac[-1, :-1] @ xp + b[-1] * g * s)
    stern = float(-K[:-1] @ xp + g * s)
    return rate, stern, xp


def dive_columns(params: VehicleParams, tp: TrimPoint, dive_models: LinearModel,
                 spec_at: Callable[[float], DesignSpec]) -> pd.DataFrame:
    """The diving-plane columns of ``sweep.csv``: one depth design per speed (poles scaled).

    Columns: ``dive_K_<state>``, ``dive_S_<state>``, ``dive_S_dot_b``, ``dive_switching_gain``,
    ``dive_eta``, ``dive_phi``, ``dive_cl_pole<k>_re`` / ``_im`` (eigenvalues of A - bK, sorted
    by real part descending), ``dive_glide_rate_mps``, ``dive_glide_stern_plane_rad`` (absolute,
    trim + deviation, of the descent glide, see :func:`glide`), ``dive_glide_pitch_rad``,
    ``dive_feasible`` (trim feasible, design placed, |glide stern plane| below the fin limit),
    ``dive_reason``.

    Parameters
    ----------
    params : VehicleParams
    tp : TrimPoint
        Trim of every speed (may hold infeasible rows).
    dive_models : LinearModel
        Diving-plane model of every speed (the plane of ``spec_at``).
    spec_at : callable
        ``speed -> DesignSpec`` of the depth design.

    Returns
    -------
    pandas.DataFrame
    """
    from auvcli.control.smc import design

    fin = float(np.asarray(params.fin_limit, float).ravel()[0])
    st = tuple(dive_models.states)
    n = len(st)
    rows = []
    for i, u in enumerate(np.asarray(tp.speed, float)):  # one small design per speed (not a hot path)
        r: dict = {}
        reason = "" if tp.feasible[i] else f"no trim: {tp.reason[i]}"
        law = None
        if not reason:
            lm = dataclasses.replace(dive_models, A=dive_models.A[i:i + 1], B=dive_models.B[i:i + 1],
                                     speed=dive_models.speed[i:i + 1])
            try:
                law = design(lm, spec_at(float(u)))
            except AuvcliError as exc:
                reason = f"design failed: {exc}"
        nan = float("nan")
        for j, s in enumerate(st):
            r[f"dive_K_{s}"] = nan if law is None else float(law.K[0, j])
        for j, s in enumerate(st):
            r[f"dive_S_{s}"] = nan if law is None else float(law.S[0, j])
        for k in ("S_dot_b", "switching_gain", "eta", "phi"):
            r[f"dive_{k}"] = nan if law is None else float(getattr(law, k)[0])
        ev = law.closed_loop_eigenvalues()[0] if law is not None else np.full(n, nan)
        for k in range(n):
            r[f"dive_cl_pole{k + 1}_re"] = float(np.real(ev[k]))
            r[f"dive_cl_pole{k + 1}_im"] = float(np.imag(ev[k]))
        if law is not None:
            rate, dev, xp = glide(law)
            stern = float(tp.inputs[i, 1]) + dev
            pitch = float(tp.state[i, 10]) + float(xp[list(st).index("theta")])
            if abs(stern) >= fin:
                reason = (f"descent glide needs the stern plane at {np.degrees(stern):.3g} deg, beyond the fin "
                          f"limit {np.degrees(fin):.3g} deg")
        else:
            rate = stern = pitch = nan
        r["dive_glide_rate_mps"] = rate
        r["dive_glide_stern_plane_rad"] = stern
        r["dive_glide_pitch_rad"] = pitch
        r["dive_feasible"] = not reason
        r["dive_reason"] = reason
        rows.append(r)
    return pd.DataFrame(rows)
