"""Frozen specs of the sliding-mode design: the eta rule, the model source, the design spec.

The config layer (:mod:`auvcli.config.sections.design`) parses ``[design]`` into a
:class:`DesignSpec`; the library (:func:`auvcli.control.smc.design`,
:func:`auvcli.control.design_stage.design_at_speeds`) takes only these objects, never a
config. Nothing here knows the paper's numbers: the paper's design spec is built in
:mod:`auvcli.paper.published`.

- :class:`EtaRule`: the one rule for the reaching-law gain eta as a function of the design
  speed (``proportional``: eta = ref * u0 / ref_speed; ``constant``: eta = ref), evaluated
  vectorised over speeds.
- :class:`ModelSource`: where the design's linear model comes from. :class:`LinearisedSource`
  covers ``numeric`` (finite-difference linearisation of the full model at trim) and
  ``analytic`` (the small-perturbation model of eqs. 7-9); other sources (the printed
  eq. 10 of :mod:`auvcli.paper.published`) subclass :class:`ModelSource`.
- :class:`DesignSpec`: plane, poles, eta rule, phi, declared disturbance bound, model source.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Sequence
from typing import TYPE_CHECKING

import numpy as np

from auvcli.errors import UsageError
from auvcli.trim import TrimPoint, trim
from auvcli.vehicle.dynamics import DIVE_INPUTS, DIVE_REDUCED_STATES, DIVE_STATES, YAW_INPUTS, YAW_STATES
from auvcli.vehicle.params import VehicleParams

if TYPE_CHECKING:
    from auvcli.linearize import LinearModel

#: Kinds of :class:`EtaRule`.
ETA_RULES: tuple[str, ...] = ("proportional", "constant")
#: Control planes a design can be made for: name -> (states, single input) of the subsystem.
PLANES: dict[str, tuple[tuple[str, ...], tuple[str, ...]]] = {
    "yaw": (YAW_STATES, YAW_INPUTS),
    "dive": (DIVE_STATES, DIVE_INPUTS),
    "dive-reduced": (DIVE_REDUCED_STATES, DIVE_INPUTS),
}


def validate_poles(poles, n: int = 3) -> np.ndarray:
    """``n`` real poles, exactly one (numerically) at zero, the others < 0, distinct."""
    p = np.asarray(poles, dtype=float).ravel()
    if p.size != n or not np.all(np.isfinite(p)):
        raise UsageError(f"poles: need {n} finite real numbers, got {[float(v) for v in np.atleast_1d(p)]}")
    zero = np.abs(p) < 1e-12
    if zero.sum() != 1:
        raise UsageError(f"poles: exactly one pole must be 0 (for the sliding surface), got {p.tolist()}")
    if np.any(p[~zero] >= 0):
        raise UsageError(f"poles: the non-zero poles must be < 0, got {p.tolist()}")
    # relative, overflow-free: -1e308 and -1.5e308 are distinct (np.round(p, 12) overflowed to inf)
    q = [float(v) for v in p]
    if any(abs(a - b) <= 1e-12 * max(abs(a), abs(b), 1.0) for i, a in enumerate(q) for b in q[i + 1:]):
        raise UsageError(f"poles: must be distinct, got {p.tolist()}")
    return p


@dataclasses.dataclass(frozen=True)
class EtaRule:
    """The reaching-law gain eta (eq. 16) as a function of the design speed.

    Attributes
    ----------
    kind : str
        ``"proportional"`` (eta = ref * u0 / ref_speed) or ``"constant"`` (eta = ref).
    ref : float
        eta at ``ref_speed`` (> 0).
    ref_speed : float
        Reference speed of the proportional rule, m/s (> 0; unused by ``constant``).
    label : str
        Text that replaces :attr:`text` (e.g. ``"command line"`` for an override); empty: the
        rule in words.
    """

    kind: str
    ref: float
    ref_speed: float = 1.0
    label: str = ""

    def __post_init__(self) -> None:
        if self.kind not in ETA_RULES:
            raise UsageError(f"eta rule: kind {self.kind!r} not allowed: choose one of {', '.join(ETA_RULES)}")
        if not (math.isfinite(self.ref) and self.ref > 0):
            raise UsageError(f"eta: must be > 0, got {self.ref!r}")
        if not (math.isfinite(self.ref_speed) and self.ref_speed > 0):
            raise UsageError(f"eta reference speed: must be > 0 m/s, got {self.ref_speed!r}")

    def __call__(self, speed: float | np.ndarray) -> np.ndarray:
        """eta at design speed(s) ``speed`` (m/s), same shape as ``speed`` (vectorised)."""
        s = np.asarray(speed, dtype=float)
        if self.kind == "constant":
            return np.full(s.shape, float(self.ref))
        return self.ref * s / self.ref_speed

    @property
    def text(self) -> str:
        """The rule in words, e.g. ``eta = 0.002 * u0 / 0.75 m/s``."""
        if self.label:
            return self.label
        if self.kind == "constant":
            return f"eta = {self.ref:g} (constant)"
        return f"eta = {self.ref:g} * u0 / {self.ref_speed:g} m/s"


@dataclasses.dataclass(frozen=True)
class ModelSource:
    """Where the design's linear model comes from (subclass and override :meth:`build`).

    Attributes
    ----------
    name : str
        Name of the source (the ``[design] model`` value).
    """

    name: str

    #: Why the source cannot be swept over a speed grid (empty: it can).
    not_sweepable = ""

    def build(self, params: VehicleParams | None, speeds: np.ndarray, plane: str = "yaw", *,
              trim_points: TrimPoint | None = None) -> tuple[LinearModel, TrimPoint | None]:
        """The single-input plane model at ``speeds`` and its trim points (``None`` without trim).

        Parameters
        ----------
        params : VehicleParams or None
            Vehicle (single set).
        speeds : ndarray (N,)
            Design speeds, m/s.
        plane : str
            One of :data:`PLANES`.
        trim_points : TrimPoint, optional
            The trim of ``params`` at exactly ``speeds``, already solved (e.g. for the other
            plane at the same speeds): used instead of solving it again; a source without trim
            ignores it.
        """
        raise NotImplementedError


@dataclasses.dataclass(frozen=True)
class LinearisedSource(ModelSource):
    """``numeric`` (linearisation of the full model at trim) or ``analytic`` (eqs. 7-9, yaw only).

    The trim is solved for both (so a speed beyond the actuator limits is refused the same way).
    """

    def build(self, params: VehicleParams | None, speeds: np.ndarray, plane: str = "yaw", *,
              trim_points: TrimPoint | None = None) -> tuple[LinearModel, TrimPoint | None]:
        """The plane model at ``speeds`` and the trim points (see :meth:`ModelSource.build`).

        Parameters
        ----------
        params : VehicleParams or None
            Vehicle (single set; required).
        speeds : ndarray (N,)
            Design speeds, m/s.
        plane : str
            One of :data:`PLANES` (``analytic``: ``yaw`` only).
        trim_points : TrimPoint, optional
            The trim at ``speeds`` already solved (see :meth:`ModelSource.build`).
        """
        from auvcli.linearize import analytic_yaw, numeric  # lazy: reading a [design] section needs no linearisation
        from auvcli.vehicle.models import compile_model, for_params

        if params is None:
            raise UsageError(f"model {self.name}: needs vehicle parameters")
        states, inputs = plane_signals(plane)
        if self.name == "analytic":
            for_params(params).check_analytic(plane, "model analytic")
        if self.name == "analytic" and plane != "yaw":
            raise UsageError(f"model analytic: only the yaw plane has an analytic model, not {plane!r}")
        cm = compile_model(params)
        tp = given_trim(trim_points, speeds) if trim_points is not None else trim(params, speeds, model=cm)
        if self.name == "analytic":
            return analytic_yaw(params, speeds), tp
        return numeric(params, tp, model=cm).subsystem(states, inputs), tp


#: The built-in model sources.
NUMERIC = LinearisedSource("numeric")
ANALYTIC = LinearisedSource("analytic")


def given_trim(tp: TrimPoint, speeds: np.ndarray) -> TrimPoint:
    """``tp`` when it is the trim at exactly ``speeds`` (a programming error otherwise).

    Parameters
    ----------
    tp : TrimPoint
    speeds : ndarray (N,)
        m/s.

    Raises
    ------
    ValueError
        ``tp`` is at other speeds.
    """
    sp = np.atleast_1d(np.asarray(speeds, float))
    if tp.speed.shape != sp.shape or not np.array_equal(tp.speed, sp):
        raise ValueError(f"trim_points are at {tp.speed.tolist()} m/s, the design at {sp.tolist()} m/s")
    return tp


def plane_signals(plane: str) -> tuple[tuple[str, ...], tuple[str, ...]]:
    """(states, inputs) of control plane ``plane`` (see :data:`PLANES`)."""
    if plane not in PLANES:
        raise UsageError(f"plane: value {plane!r} not allowed: choose one of {', '.join(PLANES)}")
    return PLANES[plane]


@dataclasses.dataclass(frozen=True)
class DesignSpec:
    """Inputs of the sliding-mode design of one single-input plane.

    Attributes
    ----------
    poles : tuple of float
        Desired eigenvalues of A_c = A - bK, 1/s: one per state, exactly one at 0 (the
        sliding surface), the others < 0 and distinct.
    eta : EtaRule
        Reaching-law gain per design speed.
    phi : float
        Boundary-layer thickness of tanh(sigma / phi) (> 0).
    delta_f_bound : float
        Declared bound on ||Delta f|| of the eq. 22 check (>= 0).
    model : ModelSource
        The design model's source.
    plane : str
        Control plane (one of :data:`PLANES`).
    source : str
        Where the spec came from, in words (e.g. ``"[design] section"``), for reports.
    """

    poles: tuple[float, ...]
    eta: EtaRule
    phi: float
    delta_f_bound: float = 0.0
    model: ModelSource = NUMERIC
    plane: str = "yaw"
    source: str = ""

    def __post_init__(self) -> None:
        if not (math.isfinite(self.phi) and self.phi > 0):
            raise UsageError(f"phi: must be > 0, got {self.phi!r}")
        if not (math.isfinite(self.delta_f_bound) and self.delta_f_bound >= 0):
            raise UsageError(f"delta_f_bound: must be >= 0, got {self.delta_f_bound!r}")
        plane_signals(self.plane)

    def replace(self, *, eta: float | None = None, phi: float | None = None,
                poles: Sequence[float] | None = None, model: ModelSource | None = None) -> DesignSpec:
        """A copy with overrides (e.g. from the command line); ``eta`` becomes a constant rule."""
        rule = self.eta if eta is None else EtaRule("constant", float(eta), label="command line")
        return dataclasses.replace(
            self, eta=rule, phi=self.phi if phi is None else float(phi),
            poles=self.poles if poles is None else tuple(float(p) for p in poles),
            model=self.model if model is None else model)
