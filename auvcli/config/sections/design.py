"""The ``[design]`` and ``[operating_points]`` config sections (sliding-mode design, eqs. 16-29).

Layout (every key optional; the defaults are the paper's design inputs, read from
:mod:`auvcli.paper.published`; SI unless the unit is in the name)::

    [design]
    poles = [0.0, -0.41, -0.42]       # closed-loop poles of A - bK, 1/s; exactly one at 0
    phi = 0.01                        # boundary-layer thickness of tanh(sigma / phi)
    delta_f_bound = 0.002             # declared bound on ||Delta f|| (eq. 22 check)
    eta_rule = "proportional"         # proportional: eta = eta_ref * u0 / eta_ref_speed_mps
                                      # constant:     eta = eta_ref at every speed
    eta_ref = 0.002                   # reaching-law gain eta at the reference speed (eq. 16)
    eta_ref_speed_mps = 0.75
    model = "numeric"                 # numeric | analytic | printed-eq10 (the design model)

    [operating_points]
    speeds_mps = [0.75, 1.5]          # the speeds the design (and report) is made for

``model``: ``numeric`` linearises the full nonlinear model at trim (regenerates eqs. 28-29);
``analytic`` uses the small-perturbation model of eqs. 7-9; ``printed-eq10`` takes the
paper's printed eq. 10 matrices (only valid at their speed, 0.75 m/s; regenerates eq. 23).
The paper's two design points, eta = 0.002 at 0.75 m/s and 0.004 at 1.5 m/s, fit the
proportional rule.
"""

from __future__ import annotations

import dataclasses
from pathlib import Path

import numpy as np

from auvcli.config.reader import Table
from auvcli.config.scenario import register_section
from auvcli.control.smc import validate_poles
from auvcli.errors import AuvcliError
from auvcli.paper.published import PAPER_DELTA_F_BOUND, PAPER_ETA, PAPER_PHI, PAPER_POLES, PAPER_SPEEDS

#: Design models the ``model`` key accepts.
DESIGN_MODELS: tuple[str, ...] = ("numeric", "analytic", "printed-eq10")
#: Rules for eta as a function of the design speed.
ETA_RULES: tuple[str, ...] = ("proportional", "constant")
_REF_SPEED = float(PAPER_SPEEDS[0])


@dataclasses.dataclass(frozen=True)
class DesignSection:
    """The ``[design]`` section (validated; SI).

    Attributes
    ----------
    poles : tuple of 3 floats
        Desired eigenvalues of A_c = A - bK, 1/s (exactly one 0, the others < 0, distinct).
    phi : float
        Boundary-layer thickness (> 0).
    delta_f_bound : float
        Declared bound on ||Delta f|| for the eq. 22 check (>= 0).
    eta_rule : str
        ``"proportional"`` or ``"constant"``.
    eta_ref : float
        eta at ``eta_ref_speed`` (> 0).
    eta_ref_speed : float
        Reference speed of the proportional rule, m/s (> 0).
    model : str
        One of :data:`DESIGN_MODELS`.
    """

    poles: tuple[float, float, float] = tuple(float(p) for p in PAPER_POLES)  # type: ignore[assignment]
    phi: float = float(PAPER_PHI)
    delta_f_bound: float = float(PAPER_DELTA_F_BOUND)
    eta_rule: str = "proportional"
    eta_ref: float = float(PAPER_ETA[_REF_SPEED])
    eta_ref_speed: float = _REF_SPEED
    model: str = "numeric"

    def eta_for(self, speed: float | np.ndarray) -> float | np.ndarray:
        """The reaching-law gain eta at design speed(s) ``speed`` (m/s) by ``eta_rule``."""
        s = np.asarray(speed, dtype=float)
        if self.eta_rule == "constant":
            out = np.full(s.shape, self.eta_ref)
        else:
            out = self.eta_ref * s / self.eta_ref_speed
        return float(out) if out.ndim == 0 else out

    @property
    def eta_rule_text(self) -> str:
        """The rule in words, e.g. ``eta = 0.002 * u0 / 0.75 m/s``."""
        if self.eta_rule == "constant":
            return f"eta = {self.eta_ref:g} (constant)"
        return f"eta = {self.eta_ref:g} * u0 / {self.eta_ref_speed:g} m/s"


@dataclasses.dataclass(frozen=True)
class OperatingPointsSection:
    """The ``[operating_points]`` section: design speeds, m/s (finite, > 0, distinct)."""

    speeds: tuple[float, ...] = tuple(float(s) for s in PAPER_SPEEDS)


@register_section("design")
def read_design(t: Table, base: Path) -> DesignSection:
    """Read and validate ``[design]`` (the paper's inputs for an empty table)."""
    d = DesignSection()
    poles = t.numbers("poles", list(d.poles), length=3)
    try:
        validate_poles(poles)
    except AuvcliError as exc:
        msg = str(exc)
        raise t.error("poles", msg.split(": ", 1)[1] if msg.startswith("poles: ") else msg) from None
    phi = t.number("phi", d.phi, gt=0.0, le=10.0)
    bound = t.number("delta_f_bound", d.delta_f_bound, ge=0.0)
    rule = t.string("eta_rule", d.eta_rule, choices=ETA_RULES)
    eta_ref = t.number("eta_ref", d.eta_ref, gt=0.0, le=10.0)
    eta_speed = t.number("eta_ref_speed_mps", d.eta_ref_speed, gt=0.0, le=20.0)
    model = t.string("model", d.model, choices=DESIGN_MODELS)
    t.finish()
    return DesignSection(tuple(poles), phi, bound, rule, eta_ref, eta_speed, model)  # type: ignore[arg-type]


@register_section("operating_points")
def read_operating_points(t: Table, base: Path) -> OperatingPointsSection:
    """Read and validate ``[operating_points]`` (the paper's two speeds for an empty table)."""
    d = OperatingPointsSection()
    speeds = t.numbers("speeds_mps", list(d.speeds), min_length=1)
    for i, s in enumerate(speeds):
        if not s > 0:
            raise t.error(f"speeds_mps[{i}]", f"value {s:g} outside the allowed range > 0 (m/s)")
    if len(set(speeds)) != len(speeds):
        raise t.error("speeds_mps", f"speeds must be distinct, got {list(speeds)}")
    t.finish()
    return OperatingPointsSection(tuple(speeds))
