"""The design stage: config -> params -> trim -> yaw-plane model -> sliding-mode law.

One call designs the laws for a vector of speeds (the CLI's ``design``, the report and the
sweep all use it). The design model is chosen by ``[design] model``:

- ``numeric``: numeric linearisation of the full nonlinear model at trim (``linmod``; this
  regenerates eqs. 28-29);
- ``analytic``: the small-perturbation model of eqs. 7-9 (the trim is still solved, so a
  speed beyond the actuator limits is refused the same way);
- ``printed-eq10``: the paper's printed eq. 10 matrices (from
  :mod:`auvcli.paper.published`), only at their speed; this regenerates eq. 23. Nothing
  else (A_c, S, gain) is forced to the printed values: what follows from eq. 10 is reported.

No printing, no argument parsing.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Sequence

import numpy as np

from auvcli.config.sections.design import DESIGN_MODELS, DesignSection
from auvcli.control import smc
from auvcli.errors import UsageError
from auvcli.linearize import LinearModel, analytic_yaw, numeric
from auvcli.paper import published
from auvcli.trim import TrimPoint, trim
from auvcli.vehicle.dynamics import compile_model
from auvcli.vehicle.params import VehicleParams

#: Speed of the paper's printed eq. 10 (the first of its operating points), m/s.
PRINTED_EQ10_SPEED = float(published.PAPER_SPEEDS[0])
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
        Design model (one of ``DESIGN_MODELS``).
    linear : LinearModel
        The yaw-plane model (v, r, psi; rudder) each law was designed on.
    trim : TrimPoint or None
        The trim points (``None`` for ``printed-eq10``).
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
    params: VehicleParams | None, speeds: Sequence[float] | np.ndarray, model: str = "numeric",
) -> tuple[LinearModel, TrimPoint | None]:
    """The yaw-plane design models at ``speeds`` (and their trim points).

    Parameters
    ----------
    params : VehicleParams or None
        Vehicle (not needed for ``printed-eq10``).
    speeds : sequence of float
        Design speeds, m/s (finite, > 0).
    model : str
        ``numeric``, ``analytic`` or ``printed-eq10``.

    Returns
    -------
    (LinearModel, TrimPoint or None)

    Raises
    ------
    UsageError
        Bad speed or model, or ``printed-eq10`` at another speed than the printed one.
    InfeasibleError
        No trim within the actuator limits.
    """
    sp = np.atleast_1d(np.asarray(speeds, dtype=float))
    if model not in DESIGN_MODELS:
        raise UsageError(f"model: value {model!r} not allowed: choose one of {', '.join(DESIGN_MODELS)}")
    if sp.ndim != 1 or sp.size == 0 or not np.all(np.isfinite(sp)) or np.any(sp <= 0):
        raise UsageError(f"speeds: need finite numbers > 0 m/s, got {sp.tolist()}")
    if model == "printed-eq10":
        if np.any(np.abs(sp - PRINTED_EQ10_SPEED) > 1e-12):
            raise UsageError(f"model printed-eq10: the printed eq. 10 is only valid at {PRINTED_EQ10_SPEED:g} m/s, "
                             f"got {sp.tolist()}")
        A = np.broadcast_to(published.matrix("eq10.A"), (sp.size, 3, 3)).copy()
        B = np.broadcast_to(published.vector("eq10.b")[:, None], (sp.size, 3, 1)).copy()
        return LinearModel(A, B, ("v", "r", "psi"), ("rudder",), sp, "printed-eq10"), None
    if params is None:
        raise UsageError(f"model {model}: needs vehicle parameters")
    cm = compile_model(params)
    tp = trim(params, sp, model=cm)
    if model == "analytic":
        return analytic_yaw(params, sp), tp
    return numeric(params, tp, model=cm).yaw(), tp


def design_at_speeds(
    params: VehicleParams | None,
    speeds: Sequence[float] | np.ndarray,
    section: DesignSection | None = None,
    *,
    eta: float | Sequence[float] | None = None,
    phi: float | None = None,
    poles: Sequence[float] | None = None,
    model: str | None = None,
) -> DesignResult:
    """Sliding-mode laws at ``speeds`` from the ``[design]`` inputs, with overrides.

    Parameters
    ----------
    params : VehicleParams or None
        Vehicle (single-vehicle set; not needed for ``printed-eq10``).
    speeds : sequence of float
        Design speeds, m/s.
    section : DesignSection, optional
        The ``[design]`` inputs (the paper's when omitted).
    eta, phi, poles, model : optional
        Overrides of the section's values (e.g. from the command line); ``eta`` replaces
        the rule by a constant (or one value per speed).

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
    sec = section or DesignSection()
    sp = np.atleast_1d(np.asarray(speeds, dtype=float))
    mdl = sec.model if model is None else model
    p = smc.validate_poles(sec.poles if poles is None else poles)
    if eta is None:
        eta_v = np.atleast_1d(np.asarray(sec.eta_for(sp), dtype=float))
        rule = sec.eta_rule_text
    else:
        eta_v = np.broadcast_to(np.asarray(eta, dtype=float), sp.shape).copy()
        rule = "command line"
    phi_v = sec.phi if phi is None else float(phi)
    lm, tp = design_models(params, sp, mdl)
    law = smc.design(lm.A, lm.B[..., 0], poles=p, eta=eta_v, phi=phi_v, speed=sp)
    return DesignResult(law, mdl, lm, tp, float(sec.delta_f_bound), rule)


def design_from_config(cfg, speeds: Sequence[float] | None = None, **overrides) -> DesignResult:
    """:func:`design_at_speeds` from a loaded :class:`~auvcli.config.scenario.Config`.

    Parameters
    ----------
    cfg : Config
        Scenario config (its ``[vehicle]``, ``[design]`` and ``[operating_points]``).
    speeds : sequence of float, optional
        Design speeds; default ``[operating_points] speeds_mps``.
    **overrides
        ``eta``, ``phi``, ``poles``, ``model`` (see :func:`design_at_speeds`).
    """
    sec = cfg.section("design")
    if speeds is None:
        speeds = cfg.section("operating_points").speeds
    mdl = overrides.get("model") or sec.model
    params = None if mdl == "printed-eq10" else cfg.vehicle.load()
    return design_at_speeds(params, speeds, sec, **overrides)
