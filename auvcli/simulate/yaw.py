"""The yaw autopilot alone on the one loop builder (:func:`auvcli.simulate.build.coupled_loop`).

Loop (:func:`yaw_loop`): course reference psi_d(t_k) -> the yaw law on the rudder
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

    setup = yaw_setup(sim, 1, switching="tanh")
    loop, x0 = yaw_loop(params, tp, law, course=course_batch([sim.course], np.zeros(1)), setup=setup)
    res = yaw_result(loop, x0, dt=sim.dt, duration=sim.duration, speed=tp.speed)
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Sequence

import numpy as np

from auvcli.control.smc import SlidingModeLaw
from auvcli.errors import UsageError
from auvcli.simulate.blocks import CourseReference, LinearPlant, TrackingMetrics
from auvcli.simulate.blocks.control import SWITCHING_MODES
from auvcli.simulate.build import RUDDER, coupled_loop, run_rows
from auvcli.simulate.loop import ClosedLoop, run
from auvcli.simulate.result import SimResult, Trace
from auvcli.simulate.scenario import CourseBatch, disturbance_batch, yaw_block_inverse
from auvcli.simulate.setup import LoopSetup
from auvcli.trim import TrimPoint
from auvcli.vehicle.dynamics import Model
from auvcli.vehicle.models import compile_model
from auvcli.vehicle.params import VehicleParams

__all__ = ["DEFAULT_DT", "DEFAULT_SETTLING_BAND", "law_rows", "trim_rows", "yaw_loop", "yaw_result", "yaw_setup"]

DEFAULT_DT = 0.05
#: Default heading band of the settling time, rad (0.5 deg).
DEFAULT_SETTLING_BAND = math.radians(0.5)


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


def trim_rows(speed: np.ndarray, state: np.ndarray, inputs: np.ndarray) -> TrimPoint:
    """A :class:`TrimPoint` of given trim states and inputs (e.g. the Monte Carlo's per-sample trim).

    Parameters
    ----------
    speed : ndarray (B,)
        m/s.
    state : ndarray (B, 12)
    inputs : ndarray (B, 3)

    Returns
    -------
    TrimPoint
        Marked feasible, residual 0.
    """
    B = len(speed)
    return TrimPoint(np.asarray(speed, float), np.asarray(state, float), np.asarray(inputs, float), np.zeros(B),
                     np.ones(B, bool), ("",) * B, np.zeros(B))


def yaw_setup(
    manoeuvre, B: int, *, switching: str | Sequence[str], current_ned=None,
    initial_heading: float | np.ndarray = 0.0, yaw_ki: float | np.ndarray = 0.0, backend: str = "auto",
    trace_every: int = 0, plant: str = "nonlinear",
) -> LoopSetup:
    """The :class:`LoopSetup` of the yaw autopilot flying a ``[simulation]`` manoeuvre.

    Parameters
    ----------
    manoeuvre : SimulationSection
        Its ``disturbance`` (the same for every run), ``rudder_saturation``, ``actuator_lag`` and
        ``sway_reference`` (``water``: the sway fed to the law is relative to the water).
    B : int
        Number of runs.
    switching : str or sequence of str
        ``tanh`` | ``sign`` | ``linear``, one or one per run.
    current_ned : array_like (3,) or (B, 3), optional
        Ocean current, NED m/s.
    initial_heading : float or ndarray (B,)
        psi at t = 0, rad (the depth starts at the trim depth).
    yaw_ki : float or ndarray (B,)
        Heading-integrator gain.
    backend : str
        Plant derivative backend.
    trace_every : int
        Record every n-th sample (0: no trace).
    plant : str
        ``nonlinear`` or ``linear``.

    Returns
    -------
    LoopSetup
        Saturation and lag on the rudder only; the stern plane and propeller held at trim.
    """
    m = manoeuvre
    if m.sway_reference not in ("water", "ground"):
        raise UsageError(f"sway_reference: value {m.sway_reference!r} not allowed: choose water or ground")
    cur = None if current_ned is None else np.broadcast_to(np.asarray(current_ned, float), (B, 3)).copy()
    return LoopSetup(switching=switching, yaw_ki=yaw_ki, current_ned=cur, water_relative=m.sway_reference == "water",
                     fin_saturation=m.rudder_saturation, actuator_lag=m.actuator_lag, fin_slots=(RUDDER,),
                     trace_every=trace_every, initial_heading=initial_heading, initial_depth=None, backend=backend,
                     disturbance=disturbance_batch([m.disturbance] * B), plant=plant)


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
    phi, eta = run_rows(law.phi, B, "phi"), run_rows(law.eta, B, "eta")
    rb = phi if reaching_band is None else np.broadcast_to(np.asarray(reaching_band, float), (B,))
    dist = setup.disturbance
    force_map = None if dist is None or dist.is_zero else yaw_block_inverse(model.M)
    metrics = TrackingMetrics(course.last_change, course.last_step,
                              np.broadcast_to(np.asarray(settling_band, float), (B,)), rb, eta,
                              np.linalg.norm(run_rows(law.S, B, "S"), axis=1), "yaw", RUDDER, force_map)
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
