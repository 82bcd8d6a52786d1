"""The ``[design.dive]`` config table: the depth (diving-plane) sliding-mode design.

Layout (every key optional; the values shown are the DEFAULTS, the recommended depth design
of this project -- see below -- not the paper's, which has no diving plane)::

    [design.dive]
    plane = "dive"                          # dive (w, q, theta, z) | dive-reduced (q, theta, z; Healey-Lienard)
    poles = [0.0, -0.15, -0.2, -0.3]        # 1/s at poles_ref_speed_mps; one per state, exactly one at 0
    poles_ref_speed_mps = 0.75              # poles scale with u0 / this (0: the same poles at every speed)
    eta_rule = "proportional"               # proportional: eta = eta_ref * u0 / eta_ref_speed_mps | constant
    eta_ref = 0.005
    eta_ref_speed_mps = 0.75
    phi = 0.1                               # boundary layer of tanh(sigma / phi)
    delta_f_bound = 0.0
    model = "numeric"                       # numeric | analytic (the analytic diving model of the derivatives)

Why these defaults (the measured numbers are in the autopilot report):

- poles {0, -0.2, -0.3} (reduced) / {0, -0.15, -0.2, -0.3} (4 states) at 0.75 m/s, scaled with
  u0 / 0.75: keeps lambda / u0 -- the pitch per metre of depth error on the sliding surface,
  i.e. the depth path in space -- the same at every speed; -0.15 sits near the open-loop heave
  mode (-0.09 at 0.75 m/s), so the heave state is not pushed hard with the stern plane.
- eta: during reaching the linear closed loop A - bK (one zero pole, z's own integrator) with
  the constant input g sign(sigma) settles into a constant-rate glide, z_dot = eta / |S_z|:
  eta = 0.005 * u0 / 0.75 gives ~0.09 m/s at 0.75 m/s and ~0.13 m/s at 1.5 m/s with pitch
  angles below 10 deg and the stern plane well inside +-20 deg for a 10 m step.
- phi = 0.1: in depth terms phi / S_z ~ 1.5-2 m, so tanh leaves the switching term linear
  over the last metre or two of a depth change (smooth stern plane, no chattering) while the
  placed poles still govern the final approach.

:func:`dive_design_spec` gives the library's :class:`~auvcli.control.spec.DesignSpec` for a
speed (poles scaled); it is read by :func:`read_dive_table`, called from the ``[design]``
reader (the table lives inside ``[design]``).
"""

from __future__ import annotations

import dataclasses

from auvcli.config.reader import Table
from auvcli.control.spec import ETA_RULES, NUMERIC, PLANES, DesignSpec, EtaRule, validate_poles
from auvcli.errors import AuvcliError

#: The planes a depth channel can be designed on.
DIVE_PLANES: tuple[str, ...] = ("dive", "dive-reduced")
#: Design models of the diving plane.
DIVE_MODELS: tuple[str, ...] = ("numeric", "analytic")
#: Recommended poles at :data:`DEFAULT_POLES_REF_SPEED` per plane, 1/s.
RECOMMENDED_POLES: dict[str, tuple[float, ...]] = {
    "dive": (0.0, -0.15, -0.2, -0.3),
    "dive-reduced": (0.0, -0.2, -0.3),
}
DEFAULT_POLES_REF_SPEED = 0.75
DEFAULT_ETA_RULE = "proportional"
DEFAULT_ETA_REF = 0.005
DEFAULT_ETA_REF_SPEED = 0.75
DEFAULT_PHI = 0.1


@dataclasses.dataclass(frozen=True)
class DiveDesignSection:
    """The ``[design.dive]`` table (validated; SI).

    Attributes
    ----------
    plane : str
        ``dive`` or ``dive-reduced``.
    poles : tuple of float
        Poles at ``poles_ref_speed``, one per state of the plane, exactly one 0.
    poles_ref_speed : float
        Speed of ``poles``, m/s; the poles scale with u0 / this (0: fixed).
    eta_rule : str
    eta_ref : float
    eta_ref_speed : float
    phi : float
    delta_f_bound : float
    model : str
        ``numeric`` or ``analytic``.
    """

    plane: str = "dive"
    poles: tuple[float, ...] = RECOMMENDED_POLES["dive"]
    poles_ref_speed: float = DEFAULT_POLES_REF_SPEED
    eta_rule: str = DEFAULT_ETA_RULE
    eta_ref: float = DEFAULT_ETA_REF
    eta_ref_speed: float = DEFAULT_ETA_REF_SPEED
    phi: float = DEFAULT_PHI
    delta_f_bound: float = 0.0
    model: str = "numeric"

    def poles_at(self, speed: float) -> tuple[float, ...]:
        """The poles at design speed ``speed`` (scaled with speed / poles_ref_speed).

        Parameters
        ----------
        speed : float
            m/s.
        """
        s = float(speed) / self.poles_ref_speed if self.poles_ref_speed > 0 else 1.0
        return tuple(float(p) * s + 0.0 for p in self.poles)

    def spec(self, speed: float, source: str = "[design.dive] table") -> DesignSpec:
        """The library's design spec of this table at ``speed``.

        Parameters
        ----------
        speed : float
            Design speed, m/s (scales the poles).
        source : str
            Where the values came from, in words.
        """
        from auvcli.autopilot.design import ANALYTIC_DIVE

        model = NUMERIC if self.model == "numeric" else ANALYTIC_DIVE
        return DesignSpec(self.poles_at(speed), EtaRule(self.eta_rule, self.eta_ref, self.eta_ref_speed),
                          self.phi, self.delta_f_bound, model, self.plane, source)


def dive_design_spec(cfg, speed: float) -> DesignSpec:
    """The depth design spec of a loaded config at ``speed`` (its ``[design.dive]`` or the defaults).

    Parameters
    ----------
    cfg : Config
    speed : float
        m/s.
    """
    declared = bool(((getattr(cfg, "raw", None) or {}).get("design") or {}).get("dive"))
    sec = cfg.section("design").dive
    return sec.spec(speed, "[design.dive] table" if declared else "[design.dive] defaults (no [design.dive] table)")


def read_dive_table(t: Table) -> DiveDesignSection:
    """Read and validate ``[design.dive]`` (defaults for an empty table).

    Parameters
    ----------
    t : Table
        The ``design.dive`` table.

    Raises
    ------
    ConfigError
        Unknown plane, a pole set of the wrong size or not one zero, bad eta/phi (names the key).
    """
    plane = t.string("plane", "dive", choices=DIVE_PLANES)
    n = len(PLANES[plane][0])
    poles = t.numbers("poles", list(RECOMMENDED_POLES[plane]))
    if len(poles) != n:
        raise t.error("poles", f"need {n} poles for plane {plane!r} (states {', '.join(PLANES[plane][0])}), "
                               f"got {len(poles)}: {list(poles)}")
    try:
        validate_poles(poles, n)
    except AuvcliError as exc:
        msg = str(exc)
        raise t.error("poles", msg.split(": ", 1)[1] if msg.startswith("poles: ") else msg) from None
    ref = t.number("poles_ref_speed_mps", DEFAULT_POLES_REF_SPEED, ge=0.0, le=20.0)
    rule = t.string("eta_rule", DEFAULT_ETA_RULE, choices=ETA_RULES)
    eta_ref = t.number("eta_ref", DEFAULT_ETA_REF, gt=0.0, le=10.0)
    eta_speed = t.number("eta_ref_speed_mps", DEFAULT_ETA_REF_SPEED, gt=0.0, le=20.0)
    phi = t.number("phi", DEFAULT_PHI, gt=0.0, le=10.0)
    bound = t.number("delta_f_bound", 0.0, ge=0.0)
    model = t.string("model", "numeric", choices=DIVE_MODELS)
    t.finish()
    return DiveDesignSection(plane, tuple(float(p) for p in poles), ref, rule, eta_ref, eta_speed, phi, bound, model)


