"""Builder of the coupled autopilot: blocks for :func:`auvcli.simulate.loop.run`.

Two sliding-mode channels (:class:`~auvcli.simulate.blocks.SlidingModeChannel`) share one
6-DOF plant:

- **yaw** on the rudder (slot 0) over ``yaw_law.states`` (normally v, r, psi), psi tracks the
  reference ``psi_d``;
- **depth** on the stern plane (slot 1) over ``dive_law.states`` (``w, q, theta, z`` of the
  ``dive`` plane or ``q, theta, z`` of ``dive-reduced``), z tracks ``z_d`` (NED: z positive
  down, so a *larger* z_d is *deeper*);
- the propeller (slot 2) is held at the trim speed (``propeller="trim"``) or copied from a
  ``propeller`` reference (``"commanded"``, a
  :class:`~auvcli.simulate.blocks.FeedForward`; the caller adds a reference block providing
  it, e.g. a :class:`~auvcli.simulate.blocks.RampReference`).

Each channel's error is e_j = x_j - trim_j (velocity states relative to the water when
``water_relative``), minus the tracked reference; trim values come from the trim state by
name (:data:`auvcli.vehicle.dynamics.STATE_NAMES`), so any state subset works. Either law may
be ``None``: that channel is left out and its fin held at trim (the "other channel off" runs
of the cross-coupling study).

Example (what a mission/guidance block needs)::

    chans = coupled_channels(params, tp, yaw_law, dive_law, switching="tanh")
    refs = (guidance_block_providing_psi_d_and_z_d,)
    loop, x0 = coupled_loop(params, tp, yaw_law, dive_law, references=refs, setup=LoopSetup(), model=cm)
    res = run(loop, x0, dt=0.05, n_steps=4000)
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Sequence

import numpy as np

from auvcli.autopilot.spec import PROPELLER_MODES, DepthLimits, LoopSetup
from auvcli.control.smc import SlidingModeLaw
from auvcli.control.spec import DesignSpec
from auvcli.errors import UsageError
from auvcli.simulate.blocks import (
    Actuator,
    CourseReference,
    FeedForward,
    FixedGains,
    Recorder,
    SixDofPlant,
    SlidingModeChannel,
    TrackingMetrics,
)
from auvcli.simulate.blocks.control import mode_index
from auvcli.simulate.blocks.depth import DepthMetrics
from auvcli.simulate.loop import ClosedLoop
from auvcli.simulate.scenario import CourseBatch, wrap_angle
from auvcli.trim import TrimPoint
from auvcli.vehicle.dynamics import STATE_NAMES, Model, compile_model
from auvcli.vehicle.params import VehicleParams

#: Input slots.
RUDDER, STERN_PLANE, PROPELLER = 0, 1, 2


@dataclasses.dataclass(frozen=True)
class AutopilotSpec:
    """Everything of the coupled autopilot except the manoeuvre (parsed at the edge).

    Attributes
    ----------
    yaw : DesignSpec
        Yaw-plane design (plane ``yaw``).
    dive : DesignSpec
        Diving-plane design (plane ``dive`` or ``dive-reduced``).
    switching : str
        ``tanh`` | ``sign`` (both channels).
    propeller : str
        One of :data:`PROPELLER_MODES`.
    yaw_ki, depth_ki : float
        Integrator gains on the heading / depth error (0: none, the pure sliding-mode laws).
    fin_saturation : bool
        Clip rudder and stern plane at the vehicle's fin limit.
    actuator_lag : bool
        First-order fin lag with the vehicle's time constant.
    water_relative : bool
        Feed the velocity states relative to the water (an ocean current is then not seen as
        a velocity error).
    limits : DepthLimits
    """

    yaw: DesignSpec
    dive: DesignSpec
    switching: str = "tanh"
    propeller: str = "trim"
    yaw_ki: float = 0.0
    depth_ki: float = 0.0
    fin_saturation: bool = True
    actuator_lag: bool = False
    water_relative: bool = True
    limits: DepthLimits = dataclasses.field(default_factory=DepthLimits)

    def __post_init__(self) -> None:
        if self.yaw.plane != "yaw":
            raise UsageError(f"yaw design: plane must be 'yaw', got {self.yaw.plane!r}")
        if self.dive.plane not in ("dive", "dive-reduced"):
            raise UsageError(f"plane: value {self.dive.plane!r} not allowed for the depth channel: "
                             "choose dive or dive-reduced")
        if self.propeller not in PROPELLER_MODES:
            raise UsageError(f"propeller: value {self.propeller!r} not allowed: choose one of "
                             f"{', '.join(PROPELLER_MODES)}")
        mode_index(self.switching, 1)


def _rows(a: np.ndarray, B: int, what: str) -> np.ndarray:
    a = np.asarray(a, float)
    if len(a) == B:
        return a
    if len(a) == 1:
        return np.repeat(a, B, axis=0)
    raise UsageError(f"{what}: {len(a)} laws for {B} runs (need 1 or {B})")


def law_gains(law: SlidingModeLaw, tp: TrimPoint, slot: int) -> FixedGains:
    """Fixed gains of ``law`` for the runs of ``tp`` (trim values by state name).

    Parameters
    ----------
    law : SlidingModeLaw
        One row, or one per run.
    tp : TrimPoint
        Trim of each run (B rows).
    slot : int
        Input slot (its trim input is the channel's u_trim).

    Returns
    -------
    FixedGains
    """
    B = len(tp)
    idx = [STATE_NAMES.index(s) for s in law.states]
    trim_x = np.asarray(tp.state, float)[:, idx].copy()
    for j, s in enumerate(law.states):
        if s in ("psi", "z", "x", "y"):
            trim_x[:, j] = 0.0  # tracked / position states: the reference is subtracted instead
    return FixedGains(_rows(law.K, B, "K"), _rows(law.S, B, "S"), _rows(law.switching_gain, B, "gain"),
                      _rows(law.phi, B, "phi"), np.asarray(tp.inputs, float)[:, slot].copy(), trim_x)


def coupled_channels(
    params: VehicleParams, trim: TrimPoint, yaw_law: SlidingModeLaw | None, dive_law: SlidingModeLaw | None,
    *, switching: str | Sequence[str] = "tanh", propeller: str = "trim", yaw_ki: float = 0.0,
    depth_ki: float = 0.0, water_relative: bool = False,
) -> list:
    """Controller channels of the coupled autopilot for the B runs of ``trim``.

    Parameters
    ----------
    params : VehicleParams
        Vehicle (kept for the signature's symmetry with the loop builder; limits live in the
        actuator).
    trim : TrimPoint
        Trim of each run (B rows): trim inputs and states of the channels.
    yaw_law : SlidingModeLaw or None
        Yaw law (states e.g. v, r, psi), 1 or B rows; None: rudder held at trim.
    dive_law : SlidingModeLaw or None
        Diving-plane law (w, q, theta, z or q, theta, z), 1 or B rows; None: stern plane at trim.
    switching : str or sequence of str
        ``tanh`` | ``sign`` | ``linear``, one or one per run (both channels).
    propeller : str
        ``trim`` (held) or ``commanded`` (a :class:`FeedForward` of reference ``propeller``).
    yaw_ki, depth_ki : float
        Integrator gains on the heading / depth error.
    water_relative : bool
        Velocity states relative to the water (the plant's current).

    Returns
    -------
    list
        Channel blocks: ``yaw`` (slot 0), ``depth`` (slot 1), ``propeller`` feed-forward
        (slot 2), those present.

    Raises
    ------
    UsageError
        Bad switching or propeller mode, or law rows that do not fit the runs.
    """
    B = len(trim)
    if propeller not in PROPELLER_MODES:
        raise UsageError(f"propeller: value {propeller!r} not allowed: choose one of {', '.join(PROPELLER_MODES)}")
    mode = mode_index(switching, B)
    out: list = []
    for law, slot, name, ki in ((yaw_law, RUDDER, "yaw", yaw_ki), (dive_law, STERN_PLANE, "depth", depth_ki)):
        if law is None:
            continue
        out.append(SlidingModeChannel(tuple(law.states), law_gains(law, trim, slot), mode,
                                      np.full(B, float(ki)), _rows(law.eta, B, "eta"), slot,
                                      water_relative=water_relative, name=name))
    if propeller == "commanded":
        out.append(FeedForward(PROPELLER, "propeller", "propeller"))
    return out


def _is_pair(e) -> bool:
    return (isinstance(e, (tuple, list)) and len(e) == 2
            and all(isinstance(v, (int, float, np.floating, np.integer)) for v in e))


def step_reference(name: str, initial: float | np.ndarray, steps: Sequence[tuple[float, float]] |
                   Sequence[Sequence[tuple[float, float]]], B: int, *, angle: bool = False) -> CourseReference:
    """A piecewise-constant reference ``name`` of B runs (e.g. ``z_d`` depth steps, m).

    Parameters
    ----------
    name : str
        Reference written (``psi_d``, ``z_d``, ...).
    initial : float or ndarray (B,)
        Value before the first step.
    steps : sequence of (time_s, value), or one such sequence per run
        Ascending times.
    B : int
        Number of runs.
    angle : bool
        Values are angles (the last step size is wrapped, for the settling metrics).

    Returns
    -------
    CourseReference
        Writing ``name``; its ``course`` has ``last_change`` / ``last_step`` for the metrics.
    """
    per_run = list(steps)
    if all(_is_pair(e) for e in per_run):  # one shared list of (time, value)
        per_run = [list(steps)] * B
    if len(per_run) != B:
        raise UsageError(f"{name}: {len(per_run)} step lists for {B} runs")
    v0 = np.broadcast_to(np.asarray(initial, float), (B,))
    K = max(1, max(len(s) for s in per_run))
    times = np.full((B, K), np.inf)
    vals = np.empty((B, K + 1))
    last_change, last_step = np.zeros(B), np.zeros(B)
    for i, s in enumerate(per_run):  # setup only
        n = len(s)
        ts = [float(t) for t, _ in s]
        if any(b < a for a, b in zip(ts, ts[1:], strict=False)):
            raise UsageError(f"{name}: step times must be ascending, got {ts}")
        times[i, :n] = ts
        seq = np.concatenate([[v0[i]], [float(v) for _, v in s]])
        vals[i, :n + 1] = seq
        vals[i, n + 1:] = seq[-1]
        if n:
            last_change[i] = ts[-1]
            d = seq[-1] - seq[-2]
            last_step[i] = wrap_angle(d) if angle else d
    return CourseReference(CourseBatch(times, vals, last_change, last_step), name)


def coupled_loop(
    params: VehicleParams, trim: TrimPoint, yaw_law: SlidingModeLaw | None, dive_law: SlidingModeLaw | None,
    *, references: Sequence, setup: LoopSetup, model: Model | None = None, observers: Sequence = (),
    labels: Sequence[str] | None = None,
) -> tuple[ClosedLoop, np.ndarray]:
    """The closed loop of the coupled autopilot and its initial state (trim, given heading/depth).

    Parameters
    ----------
    params : VehicleParams
    trim : TrimPoint
        Trim of each run (B rows).
    yaw_law, dive_law : SlidingModeLaw or None
        See :func:`coupled_channels`.
    references : sequence of reference blocks
        Must provide ``psi_d`` (with a yaw law), ``z_d`` (with a dive law) and ``propeller``
        (when commanded); e.g. :func:`step_reference` blocks or a guidance block.
    setup : LoopSetup
        Switching, propeller mode, integrators, current, fin limits and lag, tracing, initial
        heading and depth, plant backend.
    model : Model, optional
        Compiled model of ``params``.
    observers : sequence of observer blocks
        Metrics etc. (a :class:`Recorder` is appended when ``setup.trace_every`` > 0).
    labels : sequence of str, optional

    Returns
    -------
    (ClosedLoop, ndarray (B, 12))
    """
    s = setup
    B = len(trim)
    model = model if model is not None else compile_model(params)
    cur = None
    if s.current_ned is not None and np.any(s.current_ned):
        cur = np.broadcast_to(np.asarray(s.current_ned, float), (B, 3)).copy()
    chans = coupled_channels(params, trim, yaw_law, dive_law, switching=s.switching, propeller=s.propeller,
                             yaw_ki=s.yaw_ki, depth_ki=s.depth_ki, water_relative=s.water_relative and cur is not None)
    act = Actuator.ideal(B)
    if s.fin_saturation:
        fin = np.full(B, float(np.asarray(params.fin_limit, float).ravel()[0]))
        act = act.with_slot(RUDDER, lower=-fin, upper=fin).with_slot(STERN_PLANE, lower=-fin, upper=fin)
    if s.actuator_lag:
        tau = np.full(B, float(np.asarray(params.actuator_time_constant, float).ravel()[0]))
        act = act.with_slot(RUDDER, tau=tau).with_slot(STERN_PLANE, tau=tau)
    obs = list(observers)
    if s.trace_every:
        obs.append(Recorder(s.trace_every))
    x0 = np.array(trim.state, float, copy=True)
    x0[:, STATE_NAMES.index("psi")] = np.broadcast_to(np.asarray(s.initial_heading, float), (B,))
    x0[:, STATE_NAMES.index("z")] = np.broadcast_to(np.asarray(s.initial_depth, float), (B,))
    labels = tuple(labels) if labels is not None else tuple(f"run {i}" for i in range(B))
    loop = ClosedLoop(SixDofPlant(model, cur, None, s.backend), tuple(references), tuple(chans), act, tuple(obs),
                      np.array(trim.inputs, float, copy=True), labels)
    return loop, x0


def heading_metrics(course: CourseReference, yaw_law: SlidingModeLaw, B: int, *,
                    settling_band: float = math.radians(0.5)) -> TrackingMetrics:
    """The heading metrics of :mod:`auvcli.simulate.metrics` for the yaw channel (unchanged definitions).

    Parameters
    ----------
    course : CourseReference
        The ``psi_d`` reference (its last change and step).
    yaw_law : SlidingModeLaw
        1 or B rows.
    B : int
    settling_band : float
        Heading band of the settling time, rad.

    Returns
    -------
    TrackingMetrics
    """
    eta = _rows(yaw_law.eta, B, "eta")
    return TrackingMetrics(course.course.last_change, course.course.last_step, np.full(B, float(settling_band)),
                           _rows(yaw_law.phi, B, "phi"), eta, np.linalg.norm(_rows(yaw_law.S, B, "S"), axis=1),
                           "yaw", RUDDER)


def depth_metrics(depth: CourseReference, B: int, *, settling_band: float = 0.1) -> DepthMetrics:
    """The streaming depth metrics (:class:`~auvcli.simulate.blocks.depth.DepthMetrics`) of a ``z_d`` reference.

    Parameters
    ----------
    depth : CourseReference
        The ``z_d`` reference from :func:`step_reference` (its last change and step).
    B : int
    settling_band : float
        Depth band of the settling time, m.

    Returns
    -------
    DepthMetrics
    """
    return DepthMetrics(depth.course.last_change, depth.course.last_step, np.full(B, float(settling_band)),
                        "depth", STERN_PLANE)
