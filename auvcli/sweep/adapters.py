"""ADAPTERS to stages owned by other engineers, each with a small local fallback.

The design inputs (poles, eta per speed by the configurable rule, phi) come from the
``[design]`` section (``auvcli/config/sections/design.py``) when it is registered, and
otherwise from the paper's design inputs (:mod:`auvcli.paper.published`). ``source`` says
which one was used, and the report prints it.
"""

from __future__ import annotations

import dataclasses

import numpy as np

from auvcli.config.scenario import Config
from auvcli.paper.published import PAPER_ETA, PAPER_PHI, PAPER_POLES, PAPER_SPEEDS


@dataclasses.dataclass(frozen=True)
class DesignInputs:
    """Poles, the eta rule and phi of the sliding-mode design.

    Attributes
    ----------
    poles : tuple of 3 floats
        Desired closed-loop poles (one at 0), 1/s.
    eta_ref, eta_ref_speed : float
        eta = eta_ref * u0 / eta_ref_speed (the paper's two points fit eta proportional to u0).
    phi : float
        Boundary-layer thickness.
    source : str
        Where they came from.
    """

    poles: tuple[float, float, float]
    eta_ref: float
    eta_ref_speed: float
    phi: float
    source: str

    def eta(self, speeds: np.ndarray) -> np.ndarray:
        """eta per speed by the rule."""
        return self.eta_ref * np.asarray(speeds, float) / self.eta_ref_speed

    @property
    def rule_text(self) -> str:
        """The rule in words."""
        return f"eta = {self.eta_ref:g} * u0 / {self.eta_ref_speed:g} m/s"


def _get(obj, names: tuple[str, ...], default):
    for n in names:
        if hasattr(obj, n):
            return getattr(obj, n)
    return default


def design_inputs(config: Config) -> DesignInputs:
    """Design inputs from ``[design]`` when present, else the paper's (published.py)."""
    ref_speed = PAPER_SPEEDS[0]
    fallback = DesignInputs(tuple(PAPER_POLES), PAPER_ETA[ref_speed], ref_speed, PAPER_PHI,
                            "paper design inputs (no [design] section)")
    sec = config.sections.get("design")
    if sec is None:
        return fallback
    poles = tuple(float(p) for p in _get(sec, ("poles",), fallback.poles))
    eta_ref = float(_get(sec, ("eta_ref", "eta"), fallback.eta_ref))
    eta_speed = float(_get(sec, ("eta_ref_speed", "eta_ref_speed_mps", "eta_speed"), fallback.eta_ref_speed))
    phi = float(_get(sec, ("phi",), fallback.phi))
    return DesignInputs(poles, eta_ref, eta_speed, phi, "[design] section")
