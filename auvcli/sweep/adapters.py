"""ADAPTERS to stages owned by other engineers, each with a small local fallback.

The design inputs (poles, eta per speed by the configurable rule, phi) come from the
``[design]`` section (``auvcli/config/sections/design.py``) when it is registered, and
otherwise from the paper's design inputs (:mod:`auvcli.paper.published`). ``source`` says
which one was used, and the report prints it.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable

import numpy as np

from auvcli.config.scenario import Config
from auvcli.errors import ConfigError
from auvcli.paper.published import PAPER_ETA, PAPER_PHI, PAPER_POLES, PAPER_SPEEDS


@dataclasses.dataclass(frozen=True)
class DesignInputs:
    """Poles, the eta rule, phi and the design model of the sliding-mode design.

    Attributes
    ----------
    poles : tuple of 3 floats
        Desired closed-loop poles (one at 0), 1/s.
    eta_of : callable
        eta as a function of the design speed (vectorised).
    rule_text : str
        The eta rule in words.
    phi : float
        Boundary-layer thickness.
    model : str
        ``numeric`` (full model at trim) or ``analytic`` (eq. 9).
    source : str
        Where they came from.
    """

    poles: tuple[float, float, float]
    eta_of: Callable[[np.ndarray], np.ndarray]
    rule_text: str
    phi: float
    model: str
    source: str

    def eta(self, speeds: np.ndarray) -> np.ndarray:
        """eta per speed by the rule."""
        sp = np.asarray(speeds, float)
        return np.broadcast_to(np.asarray(self.eta_of(sp), float), sp.shape).copy()


def design_inputs(config: Config) -> DesignInputs:
    """Design inputs from ``[design]`` when registered, else the paper's (published.py).

    Raises
    ------
    ConfigError
        (exit 2, naming the file and ``design.model``) for ``model = "printed-eq10"``: the
        printed eq. 10 holds at 0.75 m/s only, so it cannot be swept.
    """
    sec = config.sections.get("design")
    if sec is None or not hasattr(sec, "eta_for"):
        ref = PAPER_SPEEDS[0]
        eta_ref = PAPER_ETA[ref]
        return DesignInputs(tuple(PAPER_POLES), lambda u: eta_ref * np.asarray(u, float) / ref,
                            f"eta = {eta_ref:g} * u0 / {ref:g} m/s", PAPER_PHI, "numeric",
                            "paper design inputs (no [design] section)")
    model = getattr(sec, "model", "numeric")
    if model not in ("numeric", "analytic"):
        path = getattr(config, "path", None)
        raise ConfigError(None if path is None else str(path), "design.model",
                          f"value {model!r} cannot be swept: the printed eq. 10 is only valid at 0.75 m/s; "
                          "use numeric or analytic for a sweep")
    return DesignInputs(tuple(float(p) for p in sec.poles), sec.eta_for, str(sec.eta_rule_text),
                        float(sec.phi), model, "[design] section")
