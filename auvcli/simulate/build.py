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
of the cross-coupling study, and the yaw autopilot of :func:`yaw_loop`).

The yaw autopilot (:func:`yaw_loop`): course reference psi_d(t_k) -> the yaw law on the rudder
over (v, r, psi), x_err = (v - v_trim [- v_current if water-referenced], r, wrap(psi - psi_d)),
delta = delta_trim - K x_err - k_i z + g sat(sigma / phi), sigma = S^T x_err, sat = tanh, sign or
0 (``linear``: the plain state-feedback baseline), z the held-controller Euler integral of the
heading error; stern plane and propeller held at trim -> actuator (optional clipping at
+-fin_limit and first-order lag, discretised exactly at the RK4 stage times) -> one classical RK4
step of the 6-DOF model with the disturbance acceleration M^-1 (0, Y_d, 0, 0, 0, N_d) at the stage
times, or of the law's own yaw model x_dot = A x + b (delta - delta_trim) + M_vr^-1 (Y_d, N_d) ->
the streaming heading metrics (:mod:`auvcli.simulate.metrics`) and the trace.

Choice of the default step (dt = 0.05 s): all closed-loop modes of the linearised 6-DOF
model with the boundary-layer law are slower than |lambda| ~ 0.9 1/s at 0.75 and 1.5 m/s,
so |lambda dt| < 0.05 (RK4 is accurate to ~1e-8 per step and far from its stability limit
2.8); the tanh law moves sigma by at most eta dt ~ 2e-4 per step, 1/50 of phi = 0.01, so the
boundary layer is resolved and tanh does not chatter numerically; the held sign law can
switch every step, i.e. chattering at up to 1/(2 dt) = 10 Hz, clearly visible; and the
step resolves the 0.1 s actuator lag (discretised exactly anyway).

Example::

    setup = LoopSetup(switching="tanh", fin_slots=(RUDDER,), disturbance=disturbance_batch([dp]))
    loop, x0 = yaw_loop(params, tp, law, course=course_batch([cp], np.zeros(1)), setup=setup)
    res = yaw_result(loop, x0, dt=0.05, duration=60.0, speed=tp.speed)
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Sequence

import numpy as np

from auvcli.control.smc import SlidingModeLaw
from auvcli.errors import UsageError
from auvcli.simulate.blocks import (
    Actuator,
    CourseReference,
    FeedForward,
    FixedGains,
    LinearPlant,
    Recorder,
    SixDofPlant,
    SlidingModeChannel,
    TrackingMetrics,
)
from auvcli.simulate.blocks.control import SWITCHING_MODES, mode_index
from auvcli.simulate.loop import ClosedLoop, run
from auvcli.simulate.result import SimResult, Trace
from auvcli.simulate.scenario import CourseBatch, yaw_block_inverse
from auvcli.simulate.setup import PROPELLER_MODES, LoopSetup
from auvcli.trim import TrimPoint
from auvcli.vehicle.dynamics import STATE_NAMES, Model, compile_model
from auvcli.vehicle.params import VehicleParams

__all__ = ["DEFAULT_DT", "DEFAULT_SETTLING_BAND", "PROPELLER", "RUDDER", "STERN_PLANE", "LoopSetup",
           "coupled_channels", "coupled_loop", "law_gains", "law_rows", "yaw_loop", "yaw_result"]

#: Input slots.
RUDDER, STERN_PLANE, PROPELLER = 0, 1, 2
DEFAULT_DT = 0.05
#: Default heading band of the settling time, rad (0.5 deg).
DEFAULT_SETTLING_BAND = math.radians(0.5)


def _rows(a: np.ndarray, B: int, what: str) -> np.ndarray:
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
    return FixedGains(_rows(law.K, B, "K"), _rows(law.S, B, "S"), _rows(law.switching_gain, B, "gain"),
                      _rows(law.phi, B, "phi"), np.asarray(tp.inputs, float)[:, slot].copy(), trim_x)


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
        out.append(SlidingModeChannel(tuple(law.states), gains, mode, ki_runs, _rows(law.eta, B, "eta"), slot,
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
    if linear and (dive_law is not None or yaw_law is None or cur is not None):
        raise UsageError("the linear yaw model has no depth channel and no ocean current: "
                         "fly it with the yaw law alone and current_ned_mps = [0, 0, 0]")
    chans = coupled_channels(params, trim, yaw_law, dive_law, switching=s.switching, propeller=s.propeller,
                             yaw_ki=s.yaw_ki, depth_ki=s.depth_ki, water_relative=s.water_relative and cur is not None,
                             deviation=linear)
    act = Actuator.ideal(B)
    if s.fin_saturation:
        fin = _per_run(params.fin_limit, B)
        for slot in s.fin_slots:
            act = act.with_slot(slot, lower=-fin, upper=fin)
    if s.actuator_lag:
        tau = _per_run(params.actuator_time_constant, B)
        for slot in s.fin_slots:
            act = act.with_slot(slot, tau=tau)
    obs = list(observers)
    if s.trace_every:
        obs.append(Recorder(s.trace_every))
    x0 = np.array(trim.state, float, copy=True)
    x0[:, STATE_NAMES.index("psi")] = np.broadcast_to(np.asarray(s.initial_heading, float), (B,))
    x0[:, STATE_NAMES.index("z")] = np.broadcast_to(np.asarray(s.initial_depth, float), (B,))
    labels = tuple(labels) if labels is not None else tuple(f"run {i}" for i in range(B))
    u_trim = np.array(trim.inputs, float, copy=True)
    if linear:
        names = tuple(yaw_law.states)
        pl = LinearPlant(_rows(yaw_law.A, B, "A"), _rows(yaw_law.b, B, "b"), u_trim[:, RUDDER].copy(), names,
                         RUDDER, model, s.disturbance)
        cols = [STATE_NAMES.index(n) for n in names]
        x0 = x0[:, cols] - np.where(np.isin(names, ("psi", "z", "x", "y")), 0.0, trim.state[:, cols])
    else:
        pl = SixDofPlant(model, cur, s.disturbance, s.backend)
    loop = ClosedLoop(pl, tuple(references), tuple(chans), act, tuple(obs), u_trim, labels)
    return loop, x0


def _per_run(value, B: int) -> np.ndarray:
    """A vehicle parameter per run: its B values (batched vehicle) or the one value repeated."""
    v = np.asarray(value, float).ravel()
    return v.copy() if len(v) == B else np.full(B, float(v[0]))




def law_rows(law: SlidingModeLaw, index: Sequence[int] | np.ndarray) -> SlidingModeLaw:
    """Rows ``index`` of ``law`` (run j flies the law of operating point ``index[j]``).

    Parameters
    ----------
    law : SlidingModeLaw
    index : sequence of int

    Returns
    -------
    SlidingModeLaw
        With ``len(index)`` rows (copies).
    """
    i = np.asarray(index, int)
    return dataclasses.replace(law, speed=law.speed[i].copy(), A=law.A[i].copy(), b=law.b[i].copy(),
                               K=law.K[i].copy(), Ac=law.Ac[i].copy(), S=law.S[i].copy(),
                               S_dot_b=law.S_dot_b[i].copy(), eta=law.eta[i].copy(), phi=law.phi[i].copy(),
                               switching_gain=law.switching_gain[i].copy())


def yaw_loop(
    params: VehicleParams, trim: TrimPoint, law: SlidingModeLaw, *, course: CourseBatch, setup: LoopSetup,
    settling_band: float | np.ndarray = DEFAULT_SETTLING_BAND, reaching_band: float | np.ndarray | None = None,
    model: Model | None = None, labels: Sequence[str] | None = None,
) -> tuple[ClosedLoop, np.ndarray]:
    """The yaw autopilot's closed loop (the module note): :func:`coupled_loop` with the yaw law alone.

    Course reference -> the yaw channel on the rudder (stern plane and propeller held at trim)
    -> actuator -> plant -> heading metrics (:class:`~auvcli.simulate.blocks.TrackingMetrics`,
    with the disturbance's yaw-plane force map) and a recorder when ``setup.trace_every`` > 0.

    Parameters
    ----------
    params : VehicleParams
        Single, or batched (B,).
    trim : TrimPoint
        Trim of each run (B rows); the initial state is the trim state with
        ``setup.initial_heading`` (pass ``initial_depth`` = the trim depth to keep it).
    law : SlidingModeLaw
        Yaw law, 1 or B rows (see :func:`law_rows`).
    course : CourseBatch
        The heading command psi_d(t) of each run.
    setup : LoopSetup
        Normally with ``fin_slots=(RUDDER,)`` (the stern plane is held at trim).
    settling_band : float or ndarray (B,)
        Heading band of the settling time, rad.
    reaching_band : float or ndarray (B,), optional
        |sigma| band of the reaching time (default: each law's phi).
    model : Model, optional
        Compiled model of ``params``.
    labels : sequence of str, optional

    Returns
    -------
    (ClosedLoop, ndarray (B, nx))
    """
    B = len(trim)
    model = model if model is not None else compile_model(params)
    phi, eta = _rows(law.phi, B, "phi"), _rows(law.eta, B, "eta")
    rb = phi if reaching_band is None else np.broadcast_to(np.asarray(reaching_band, float), (B,))
    dist = setup.disturbance
    force_map = None if dist is None or dist.is_zero else yaw_block_inverse(model.M)
    metrics = TrackingMetrics(course.last_change, course.last_step,
                              np.broadcast_to(np.asarray(settling_band, float), (B,)), rb, eta,
                              np.linalg.norm(_rows(law.S, B, "S"), axis=1), "yaw", RUDDER, force_map)
    return coupled_loop(params, trim, law, None, references=(CourseReference(course),), setup=setup, model=model,
                        observers=(metrics,), labels=labels)


def yaw_result(
    loop: ClosedLoop, x0: np.ndarray, *, dt: float, duration: float, speed: np.ndarray, on_divergence: str = "raise",
) -> SimResult:
    """Fly a :func:`yaw_loop` on :func:`auvcli.simulate.loop.run` and collect its :class:`SimResult`.

    Parameters
    ----------
    loop, x0 : ClosedLoop, ndarray
        From :func:`yaw_loop`.
    dt : float
        Step, s.
    duration : float
        Simulated time, s (rounded to a whole number of steps).
    speed : ndarray (B,)
        Trim speed of each run, m/s (reported).
    on_divergence : {"raise", "flag"}
        ``raise``: stop with :class:`~auvcli.simulate.loop.SimulationDiverged` when any run's state
        becomes non-finite. ``flag``: freeze that run at its last finite state, carry on with the
        others, and report it through the metric ``diverged_time_s`` (its other metrics become NaN).

    Returns
    -------
    SimResult
        Metrics, and the trace when the loop has a recorder.

    Raises
    ------
    UsageError
        Bad step, duration or divergence mode.
    SimulationDiverged
        If the state becomes non-finite (names the run and the time).
    """
    if not (math.isfinite(dt) and dt > 0):
        raise UsageError(f"dt: value {dt!r} not allowed: must be > 0 s")
    if not (math.isfinite(duration) and duration > 0):
        raise UsageError(f"duration: value {duration!r} not allowed: must be > 0 s")
    if on_divergence not in ("raise", "flag"):
        raise UsageError(f"on_divergence: value {on_divergence!r} not allowed: choose raise or flag")
    n_steps = max(1, int(round(duration / dt)))
    res = run(loop, x0, dt=float(dt), n_steps=n_steps, on_divergence=on_divergence)
    metrics = res.outputs["metrics"]
    gone = np.isfinite(res.diverged_time)
    if gone.any():
        for key, val in metrics.items():
            metrics[key] = np.where(gone, np.nan, val.astype(float))
    metrics["diverged_time_s"] = res.diverged_time
    rec = res.outputs.get("trace")
    trace = _trace(rec, loop.plant.state_names) if rec is not None else None
    yaw = loop.channels[0]
    plant = "linear" if isinstance(loop.plant, LinearPlant) else "nonlinear"
    return SimResult(tuple(loop.labels), np.asarray(speed, float).copy(), tuple(SWITCHING_MODES[m] for m in yaw.mode),
                     plant, float(dt), n_steps * float(dt), metrics, np.array(yaw.eta, float, copy=True), trace)


def _trace(rec: dict, names) -> Trace:
    col = np.ascontiguousarray
    return Trace(rec["t"], rec["x"], tuple(names), rec["psi_d"], rec["yaw.error"], col(rec["cmd"][:, :, 0]),
                 col(rec["act"][:, :, 0]), rec["yaw.sigma"], rec["yaw.sw"])
