"""The design study: (vehicle, speeds, design spec) -> model source -> the one design -> result.

:func:`design_models` turns (vehicle, speeds, model source) into the plane's
:class:`~auvcli.linearize.LinearModel` and its trim points; :func:`design_on` runs the one
design function (:func:`auvcli.control.smc.design`) on it and wraps the laws in a
:class:`DesignResult`; :func:`design_at_speeds` does both. The model source is the spec's
(:class:`~auvcli.control.spec.ModelSource`): ``numeric`` (linearisation of the full
nonlinear model at trim; regenerates eqs. 28-29), ``analytic`` (eqs. 7-9; the trim is still
solved, so a speed beyond the actuator limits is refused the same way), or a source defined
elsewhere (the paper's printed eq. 10, :class:`auvcli.paper.published.PrintedEq10Source`).

No printing, no argument parsing, no config.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Sequence
from typing import TYPE_CHECKING

import numpy as np

from auvcli.control import smc
from auvcli.control.spec import DesignSpec, ModelSource
from auvcli.errors import UsageError
from auvcli.linearize import LinearModel
from auvcli.trim import TrimPoint
from auvcli.vehicle.params import VehicleParams

if TYPE_CHECKING:  # pragma: no cover
    import pandas as pd

#: |eta - ||S|| bound| below this fraction of eta counts as equality in eq. 22.
EQ22_RTOL = 1e-9


@dataclasses.dataclass(frozen=True)
class DesignResult:
    """Sliding-mode laws for a vector of speeds, with the model they came from.

    Attributes
    ----------
    law : SlidingModeLaw
        The laws (batch axis N over speeds).
    model : str
        Name of the design model's source (e.g. ``numeric``).
    linear : LinearModel
        The plane model (the yaw plane: v, r, psi; rudder) each law was designed on.
    trim : TrimPoint or None
        The trim points (``None`` for a source without trim, e.g. ``printed-eq10``).
    delta_f_bound : float
        Declared ||Delta f|| bound of the eq. 22 check.
    eta_rule : str
        How eta was chosen (``"command line"`` when overridden).
    """

    law: smc.SlidingModeLaw
    model: str
    linear: LinearModel
    trim: TrimPoint | None
    delta_f_bound: float
    eta_rule: str

    def __len__(self) -> int:
        return len(self.law)

    @property
    def speed(self) -> np.ndarray:
        """Design speeds, m/s."""
        return self.law.speed

    @property
    def eq22_margin(self) -> np.ndarray:
        """eta - ||S|| ||Delta f||_bound per law (eq. 22 holds strictly when > 0)."""
        return self.law.eta - np.linalg.norm(self.law.S, axis=-1) * self.delta_f_bound

    @property
    def eq22_holds(self) -> np.ndarray:
        """Eq. 22, eta > ||S|| ||Delta f||, strictly, for the declared bound."""
        return self.eq22_margin > EQ22_RTOL * self.law.eta

    def eq22_status(self, i: int = 0) -> str:
        """``"holds"``, ``"equality"`` (eta = ||S|| bound: only the non-strict form holds) or ``"fails"``."""
        m = float(self.eq22_margin[i])
        tol = EQ22_RTOL * float(self.law.eta[i])
        return "holds" if m > tol else ("equality" if m >= -tol else "fails")

    def to_pandas(self) -> pd.DataFrame:
        """One row per design speed: K, S (one column per state), S'b, eta, phi, gain, eq. 22, trim rpm."""
        import pandas as pd

        law = self.law
        d: dict = {"speed_mps": self.speed, "model": self.model}
        for j, st in enumerate(law.states):
            d[f"K_{st}"] = law.K[:, j]
        for j, st in enumerate(law.states):
            d[f"S_{st}"] = law.S[:, j]
        d.update(S_dot_b=law.S_dot_b, eta=law.eta, phi=law.phi, switching_gain=law.switching_gain,
                 eq22_margin=self.eq22_margin, eq22_holds=self.eq22_holds)
        if self.trim is not None:
            d["trim_propeller_rpm"] = self.trim.propeller_rpm
        return pd.DataFrame(d)

    def record(self, i: int = 0, switching: str = "tanh") -> dict:
        """JSON-ready dict of law ``i`` (the law's own record plus model and eq. 22)."""
        rec = {"speed_mps": float(self.speed[i]), "model": self.model}
        rec.update(self.law.record(i))
        rec["speed_mps"] = float(self.speed[i])
        rec["eta_rule"] = self.eta_rule
        rec["delta_f_bound"] = float(self.delta_f_bound)
        rec["eq22_holds"] = bool(self.eq22_holds[i])
        rec["eq22_status"] = self.eq22_status(i)
        rec["eq22_margin"] = float(self.eq22_margin[i])
        rec["law"] = self.law.law_text(i, switching)
        if self.trim is not None:
            rec["trim_propeller_rpm"] = float(self.trim.propeller_rpm[i])
        return rec


def design_models(
    params: VehicleParams | None, speeds: Sequence[float] | np.ndarray, source: ModelSource, plane: str = "yaw",
    *, trim_points: TrimPoint | None = None,
) -> tuple[LinearModel, TrimPoint | None]:
    """The plane's design models at ``speeds`` (and their trim points) from ``source``.

    Parameters
    ----------
    params : VehicleParams or None
        Vehicle (not needed by a source without trim, e.g. the printed eq. 10).
    speeds : sequence of float
        Design speeds, m/s (finite, > 0).
    source : ModelSource
        Where the model comes from (the design spec's ``model``).
    plane : str
        Control plane (``"yaw"``).
    trim_points : TrimPoint, optional
        The trim at exactly ``speeds``, already solved (e.g. by the other plane's design):
        not solved again (see :meth:`auvcli.control.spec.ModelSource.build`).

    Returns
    -------
    (LinearModel, TrimPoint or None)

    Raises
    ------
    UsageError
        Bad speed, or a speed the source does not cover.
    InfeasibleError
        No trim within the actuator limits.
    """
    sp = np.atleast_1d(np.asarray(speeds, dtype=float))
    if sp.ndim != 1 or sp.size == 0 or not np.all(np.isfinite(sp)) or np.any(sp <= 0):
        raise UsageError(f"speeds: need finite numbers > 0 m/s, got {sp.tolist()}")
    if trim_points is None:  # a source written for the three-argument build() keeps working
        return source.build(params, sp, plane)
    return source.build(params, sp, plane, trim_points=trim_points)


def design_on(linear: LinearModel, trim: TrimPoint | None, spec: DesignSpec) -> DesignResult:
    """The one design (:func:`auvcli.control.smc.design`) on a given model, as a :class:`DesignResult`.

    Parameters
    ----------
    linear : LinearModel
        Single-input plane model (e.g. from :func:`design_models`).
    trim : TrimPoint or None
        Its trim points.
    spec : DesignSpec

    Returns
    -------
    DesignResult
    """
    law = smc.design(linear, spec)
    return DesignResult(law, spec.model.name, linear, trim, float(spec.delta_f_bound), spec.eta.text)


def design_at_speeds(
    params: VehicleParams | None, speeds: Sequence[float] | np.ndarray, spec: DesignSpec, *,
    trim_points: TrimPoint | None = None,
) -> DesignResult:
    """Sliding-mode laws at ``speeds`` for the design spec (model from ``spec.model``).

    Parameters
    ----------
    params : VehicleParams or None
        Vehicle (single-vehicle set; not needed for a source without trim).
    speeds : sequence of float
        Design speeds, m/s.
    spec : DesignSpec
        Poles, eta rule, phi, declared bound, model source, plane.
    trim_points : TrimPoint, optional
        The trim at exactly ``speeds``, already solved (see :func:`design_models`).

    Returns
    -------
    DesignResult

    Raises
    ------
    UsageError
        Bad poles, eta, phi, speed or model.
    InfeasibleError
        No trim, an unreachable (A, b) pair, or S^T b = 0.
    """
    lm, tp = design_models(params, speeds, spec.model, spec.plane, trim_points=trim_points)
    return design_on(lm, tp, spec)
