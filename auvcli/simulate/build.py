"""The one loop builder: sliding-mode channels, actuator, plant and observers for :func:`auvcli.simulate.loop.run`.

Every study builds its closed loops here: the coupled autopilot (``autopilot``, ``follow``,
missions) and the yaw autopilot alone (``simulate``, ``reproduce-paper``, ``sweep``,
``montecarlo``, ``study``). Two sliding-mode channels
(:class:`~auvcli.simulate.blocks.SlidingModeChannel`) share one plant:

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
of the cross-coupling study, and the yaw autopilot alone).

The yaw autopilot alone (the yaw channel, stern plane and propeller at trim, heading metrics)
is :func:`auvcli.simulate.yaw.yaw_loop`, built on :func:`coupled_loop`.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from auvcli.control.smc import SlidingModeLaw
from auvcli.errors import UsageError
from auvcli.simulate.blocks import (
    Actuator,
    FeedForward,
    FixedGains,
    LinearPlant,
    Recorder,
    SixDofPlant,
    SlidingModeChannel,
)
from auvcli.simulate.blocks.control import mode_index
from auvcli.simulate.blocks.sensors import navigation_sensors
from auvcli.simulate.loop import ClosedLoop
from auvcli.simulate.setup import PROPELLER_MODES, LoopSetup
from auvcli.trim import TrimPoint
from auvcli.vehicle.dynamics import STATE_NAMES, Model
from auvcli.vehicle.models import compile_model
from auvcli.vehicle.params import VehicleParams

__all__ = ["PROPELLER", "RUDDER", "STERN_PLANE", "LoopSetup", "coupled_channels", "coupled_loop", "run_rows",
           "law_gains"]

#: Input slots.
RUDDER, STERN_PLANE, PROPELLER = 0, 1, 2


def run_rows(a: np.ndarray, B: int, what: str) -> np.ndarray:
    """One row per run of a law's field ``a``: its B rows, or its one row repeated.

    Parameters
    ----------
    a : ndarray (1, ...) or (B, ...)
    B : int
        Number of runs.
    what : str
        Field name (named in the error).

    Returns
    -------
    ndarray (B, ...)

    Raises
    ------
    UsageError
        Neither 1 nor B rows.
    """
    a = np.asarray(a, float)
    if len(a) == B:
        return a
    if len(a) == 1:
        return np.repeat(a, B, axis=0)
    raise UsageError(f"{what}: {len(a)} laws for {B} runs (need 1 or {B})")


def law_gains(law: SlidingModeLaw, tp: TrimPoint, slot: int, *, deviation: bool = False) -> FixedGains:
    """Fixed gains of ``law`` for the runs of ``tp`` (trim values by state name).

    Parameters
    ----------
    law : SlidingModeLaw
        One row, or one per run.
    tp : TrimPoint
        Trim of each run (B rows).
    slot : int
        Input slot (its trim input is the channel's u_trim).
    deviation : bool
        The plant's states are already deviations from trim (the linear plant): trim values 0.

    Returns
    -------
    FixedGains
    """
    B = len(tp)
    idx = [STATE_NAMES.index(s) for s in law.states]
    trim_x = np.zeros((B, len(idx))) if deviation else np.asarray(tp.state, float)[:, idx].copy()
    for j, s in enumerate(law.states):
        if s in ("psi", "z", "x", "y"):
            trim_x[:, j] = 0.0  # tracked / position states: the reference is subtracted instead
    return FixedGains(run_rows(law.K, B, "K"), run_rows(law.S, B, "S"), run_rows(law.switching_gain, B, "gain"),
                      run_rows(law.phi, B, "phi"), np.asarray(tp.inputs, float)[:, slot].copy(), trim_x)


def coupled_channels(
    params: VehicleParams, trim: TrimPoint, yaw_law: SlidingModeLaw | None, dive_law: SlidingModeLaw | None,
    *, switching: str | Sequence[str] = "tanh", propeller: str = "trim", yaw_ki: float | np.ndarray = 0.0,
    depth_ki: float | np.ndarray = 0.0, water_relative: bool = False, deviation: bool = False,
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
    yaw_ki, depth_ki : float or ndarray (B,)
        Integrator gains on the heading / depth error, one or one per run.
    water_relative : bool
        Velocity states relative to the water (the plant's current).
    deviation : bool
        The plant's states are deviations from trim (the linear plant; see :func:`law_gains`).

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
        gains = law_gains(law, trim, slot, deviation=deviation)
        ki_runs = np.broadcast_to(np.asarray(ki, float), (B,)).copy()
        out.append(SlidingModeChannel(tuple(law.states), gains, mode, ki_runs, run_rows(law.eta, B, "eta"), slot,
                                      water_relative=water_relative, name=name))
    if propeller == "commanded":
        out.append(FeedForward(PROPELLER, "propeller", "propeller"))
    return out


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
        heading and depth, plant (6-DOF or the yaw law's linear model), its backend and disturbance.
    model : Model, optional
        Compiled model of ``params``.
    observers : sequence of observer blocks
        Metrics etc. (a :class:`Recorder` is appended when ``setup.trace_every`` > 0).
    labels : sequence of str, optional

    Returns
    -------
    (ClosedLoop, ndarray (B, 12)); with the linear plant ndarray (B, 3): (v - v_trim, r, psi)

    Raises
    ------
    UsageError
        The linear plant with a depth law or an ocean current.
    """
    s = setup
    B = len(trim)
    model = model if model is not None else compile_model(params)
    cur = None
    if s.current_ned is not None and np.any(s.current_ned):
        cur = np.broadcast_to(np.asarray(s.current_ned, float), (B, 3)).copy()
    linear = s.plant == "linear"
    if linear and cur is not None:
        raise UsageError("the linear yaw model has no ocean current: set current_ned_mps = [0, 0, 0]")
    if linear and (dive_law is not None or yaw_law is None):
        raise UsageError("the linear yaw model has no depth channel: fly it with the yaw law alone")
    chans = coupled_channels(params, trim, yaw_law, dive_law, switching=s.switching, propeller=s.propeller,
                             yaw_ki=s.yaw_ki, depth_ki=s.depth_ki, water_relative=s.water_relative and cur is not None,
                             deviation=linear)
    act = Actuator.ideal(B)
    if s.fin_saturation:
        fin = _per_run(params.fin_limit, B)
        for slot in s.fin_slots:
            act = act.with_slot(slot, lower=-fin, upper=fin)
    if s.actuator_lag:
        tau = _per_run(params.fin_time_constant, B)
        for slot in s.fin_slots:
            act = act.with_slot(slot, tau=tau)
    if s.fin_rate_limit:
        rate = _per_run(params.fin_rate_limit, B)
        for slot in s.fin_slots:
            act = act.with_slot(slot, rate=rate)
    obs = list(observers)
    if s.trace_every:
        obs.append(Recorder(s.trace_every))
    x0 = np.array(trim.state, float, copy=True)
    x0[:, STATE_NAMES.index("psi")] = np.broadcast_to(np.asarray(s.initial_heading, float), (B,))
    if s.initial_depth is not None:
        x0[:, STATE_NAMES.index("z")] = np.broadcast_to(np.asarray(s.initial_depth, float), (B,))
    labels = tuple(labels) if labels is not None else tuple(f"run {i}" for i in range(B))
    u_trim = np.array(trim.inputs, float, copy=True)
    if linear:
        names = tuple(yaw_law.states)
        pl = LinearPlant(run_rows(yaw_law.A, B, "A"), run_rows(yaw_law.b, B, "b"), u_trim[:, RUDDER].copy(), names,
                         RUDDER, model, s.disturbance)
        cols = [STATE_NAMES.index(n) for n in names]
        x0 = x0[:, cols] - np.where(np.isin(names, ("psi", "z", "x", "y")), 0.0, trim.state[:, cols])
    else:
        pl = SixDofPlant(model, cur, s.disturbance, s.backend)
    sens = () if s.sensors is None or linear else navigation_sensors(s.sensors, np.broadcast_to(s.sensor_seeds, (B,)))
    loop = ClosedLoop(pl, tuple(references), tuple(chans), act, tuple(obs), u_trim, labels, sensors=sens)
    return loop, x0


def _per_run(value, B: int) -> np.ndarray:
    """A vehicle parameter per run: its B values (batched vehicle) or the one value repeated."""
    v = np.asarray(value, float).ravel()
    return v.copy() if len(v) == B else np.full(B, float(v[0]))
