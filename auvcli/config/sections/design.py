"""The ``[design]`` and ``[operating_points]`` config sections (sliding-mode design, eqs. 16-29).

Layout (every key optional; SI unless the unit is in the name; the values shown are the
DEFAULTS, generic starting values declared here, not tuned for any vehicle and not the
paper's: the shipped configs state their ``[design]`` explicitly)::

    [design]
    poles = [0.0, -0.4, -0.5]         # closed-loop poles of A - bK, 1/s; exactly one at 0
    phi = 0.01                        # boundary-layer thickness of tanh(sigma / phi)
    delta_f_bound = 0.0               # declared bound on ||Delta f|| (eq. 22 check; 0: none declared)
    eta_rule = "proportional"         # proportional: eta = eta_ref * u0 / eta_ref_speed_mps
                                      # constant:     eta = eta_ref at every speed
    eta_ref = 0.002                   # reaching-law gain eta at the reference speed (eq. 16)
    eta_ref_speed_mps = 1.0
    model = "numeric"                 # numeric | analytic | printed-eq10 (the design model)
    law = "smc"                       # smc (the paper's) | ismc | sta (auvcli.control.laws)
    integral_pole = -0.05             # ismc: extra pole of the model augmented with the integral, 1/s
    disturbance_rate_bound_radps = 0.05   # sta: L_u, bound on the rate of the matched disturbance (fin rad/s)
    sta_k1_factor = 1.5               # sta: k1 = factor * sqrt(L), L = |S'b| L_u
    sta_k2_margin = 1.5               # sta: k2 = margin * (L + 2 L^2 / k1^2) (Moreno-Osorio, > 1)

    [design.dive]                     # the depth design (auvcli.config.sections.dive)

    [operating_points]
    speeds_mps = [1.0]                # the speeds the design (and report) is made for

``model``: ``numeric`` linearises the full nonlinear model at trim (regenerates eqs. 28-29);
``analytic`` uses the small-perturbation model of eqs. 7-9; ``printed-eq10`` takes the
paper's printed eq. 10 matrices (:class:`auvcli.paper.published.PrintedEq10Source`; only
valid at their speed, 0.75 m/s; regenerates eq. 23).

The section parses into a :class:`DesignSection`; :meth:`DesignSection.spec` builds the
library's :class:`~auvcli.control.spec.DesignSpec` (the eta rule as an
:class:`~auvcli.control.spec.EtaRule`, the model as a
:class:`~auvcli.control.spec.ModelSource`).
"""

from __future__ import annotations

import dataclasses
from pathlib import Path

from auvcli.config.reader import Table
from auvcli.config.sections.dive import DiveDesignSection, read_dive_table
from auvcli.control.laws import SLIDING, LawTuning
from auvcli.control.spec import ANALYTIC, ETA_RULES, NUMERIC, DesignSpec, EtaRule, ModelSource, validate_poles
from auvcli.errors import AuvcliError, ConfigError, UsageError

#: Design models the ``model`` key accepts.
DESIGN_MODELS: tuple[str, ...] = ("numeric", "analytic", "printed-eq10")

#: Defaults of ``[design]``: generic values (not the paper's; see the module docstring).
DEFAULT_POLES: tuple[float, float, float] = (0.0, -0.4, -0.5)
DEFAULT_PHI = 0.01
DEFAULT_DELTA_F_BOUND = 0.0
DEFAULT_ETA_RULE = "proportional"
DEFAULT_ETA_REF = 0.002
DEFAULT_ETA_REF_SPEED = 1.0
DEFAULT_MODEL = "numeric"
#: Default of ``[operating_points] speeds_mps``, m/s.
DEFAULT_OPERATING_SPEEDS: tuple[float, ...] = (1.0,)


def model_source(name: str) -> ModelSource:
    """The design-model source named ``name`` (one of :data:`DESIGN_MODELS`).

    Parameters
    ----------
    name : str
        ``numeric``, ``analytic`` or ``printed-eq10``.

    Raises
    ------
    UsageError
        Another name.
    """
    if name == "numeric":
        return NUMERIC
    if name == "analytic":
        return ANALYTIC
    if name == "printed-eq10":
        from auvcli.paper.published import PrintedEq10Source

        return PrintedEq10Source()
    raise UsageError(f"model: value {name!r} not allowed: choose one of {', '.join(DESIGN_MODELS)}")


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
    dive : DiveDesignSection
        The ``[design.dive]`` table (the depth design; :mod:`auvcli.config.sections.dive`).
    law : str
        One of :data:`auvcli.control.laws.SLIDING` (``smc``: the paper's law).
    tuning : LawTuning
        Parameters of ``ismc`` / ``sta``.
    """

    poles: tuple[float, float, float] = DEFAULT_POLES
    phi: float = DEFAULT_PHI
    delta_f_bound: float = DEFAULT_DELTA_F_BOUND
    eta_rule: str = DEFAULT_ETA_RULE
    eta_ref: float = DEFAULT_ETA_REF
    eta_ref_speed: float = DEFAULT_ETA_REF_SPEED
    model: str = DEFAULT_MODEL
    dive: DiveDesignSection = dataclasses.field(default_factory=DiveDesignSection)
    law: str = "smc"
    tuning: LawTuning = dataclasses.field(default_factory=LawTuning)

    def spec(self, source: str = "[design] section") -> DesignSpec:
        """The library's :class:`~auvcli.control.spec.DesignSpec` of this section (yaw plane).

        Parameters
        ----------
        source : str
            Where the values came from, in words (the spec's ``source``).
        """
        return DesignSpec(tuple(self.poles), EtaRule(self.eta_rule, self.eta_ref, self.eta_ref_speed),
                          self.phi, self.delta_f_bound, model_source(self.model), "yaw", source)


#: ``DesignSpec.source`` of a config without a ``[design]`` table.
DEFAULTS_SOURCE = "[design] defaults (no [design] section)"


#: Where the laws other than the paper's are flown (the one line of :func:`design_spec`'s refusal).
OTHER_LAWS_FLY_IN = "design, study, follow --laws and autopilot ([autopilot] switching)"


def design_spec(cfg, command: str | None = None) -> DesignSpec:
    """The design spec of a loaded config (its ``[design]``, or the defaults when it has none).

    Parameters
    ----------
    cfg : Config
        A config from :func:`auvcli.config.scenario.load_config`.
    command : str, optional
        A command that flies the paper's law only (``simulate``, ``sweep``, ``montecarlo``,
        ``autopilot``): a ``[design] law`` other than ``smc`` is refused rather than ignored.

    Raises
    ------
    ConfigError
        ``law`` is not ``smc`` for such a command (one line naming the file and key).
    """
    law = cfg.section("design").law
    if command is not None and law != "smc":
        raise ConfigError(getattr(cfg, "path", None), "design.law",
                          f"value {law!r} not flown by {command}, which flies the paper's law (smc): set law = \"smc\" "
                          f"for {command}; the other laws fly in {OTHER_LAWS_FLY_IN}")
    declared = bool((getattr(cfg, "raw", None) or {}).get("design"))
    return cfg.section("design").spec("[design] section" if declared else DEFAULTS_SOURCE)


@dataclasses.dataclass(frozen=True)
class OperatingPointsSection:
    """The ``[operating_points]`` section: design speeds, m/s (finite, > 0, distinct)."""

    speeds: tuple[float, ...] = DEFAULT_OPERATING_SPEEDS


def read_design(t: Table, base: Path) -> DesignSection:
    """Read and validate ``[design]`` (the defaults of this module for an empty table)."""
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
    law = t.string("law", d.law, choices=SLIDING)
    dt = d.tuning
    tuning = LawTuning(t.number("integral_pole", dt.integral_pole, ge=-10.0, lt=0.0),
                       t.number("disturbance_rate_bound_radps", dt.rate_bound, gt=0.0, le=10.0),
                       t.number("sta_k1_factor", dt.k1_factor, gt=0.0, le=100.0),
                       t.number("sta_k2_margin", dt.k2_margin, gt=1.0, le=100.0))
    dive = read_dive_table(t.table("dive"))
    t.finish()
    return DesignSection(tuple(poles), phi, bound, rule, eta_ref, eta_speed, model, dive,  # type: ignore[arg-type]
                         law, tuning)


def read_operating_points(t: Table, base: Path) -> OperatingPointsSection:
    """Read and validate ``[operating_points]`` (:data:`DEFAULT_OPERATING_SPEEDS` for an empty table)."""
    d = OperatingPointsSection()
    speeds = t.numbers("speeds_mps", list(d.speeds), min_length=1)
    for i, s in enumerate(speeds):
        if not s > 0:
            raise t.error(f"speeds_mps[{i}]", f"value {s:g} outside the allowed range > 0 (m/s)")
    if len(set(speeds)) != len(speeds):
        raise t.error("speeds_mps", f"speeds must be distinct, got {list(speeds)}")
    t.finish()
    return OperatingPointsSection(tuple(speeds))
