"""The yaw autopilot over a :class:`ScenarioBatch` (compatibility wrapper over the one builder).

:func:`simulate` keeps its signature and its results (bit for bit): it turns a
:class:`ScenarioBatch` into the arguments of :func:`auvcli.simulate.build.yaw_loop` (the loop,
its equations and the choice of the default step are described there) and flies it with
:func:`auvcli.simulate.build.yaw_result` on the one time loop :func:`auvcli.simulate.loop.run`.
New code builds loops with :mod:`auvcli.simulate.build` directly.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Sequence

import numpy as np

from auvcli.control.smc import SlidingModeLaw
from auvcli.errors import UsageError
from auvcli.simulate.blocks.control import SWITCHING_MODES, current_sway, mode_index
from auvcli.simulate.build import RUDDER
from auvcli.simulate.loop import ClosedLoop, SimulationDiverged, rk4_step
from auvcli.simulate.result import SimResult, Trace
from auvcli.simulate.scenario import CourseBatch, DisturbanceBatch
from auvcli.simulate.setup import LoopSetup
from auvcli.simulate.yaw import DEFAULT_DT, DEFAULT_SETTLING_BAND, yaw_loop, yaw_result
from auvcli.trim import TrimPoint
from auvcli.vehicle.dynamics import STATE_NAMES, Model, compile_model
from auvcli.vehicle.params import VehicleParams

__all__ = ["DEFAULT_DT", "DEFAULT_SETTLING_BAND", "SWITCHING_MODES", "ControllerBatch", "ScenarioBatch",
           "SimResult", "SimulationDiverged", "Trace", "closed_loop", "current_sway", "rk4_step", "simulate"]



@dataclasses.dataclass(frozen=True)
class ControllerBatch:
    """Yaw laws of B runs (rows of a :class:`SlidingModeLaw`, or any K / S for baselines).

    Attributes
    ----------
    K, S : ndarray, (B, 3)
        State-feedback gain and sliding surface over (v, r, psi).
    gain : ndarray, (B,)
        Switching gain g = -eta / S^T b.
    phi : ndarray, (B,)
        Boundary-layer thickness of tanh.
    eta : ndarray, (B,)
        Reaching-law gain (for the reaching-time bound).
    mode : ndarray of int, (B,)
        Index into :data:`SWITCHING_MODES`.
    ki : ndarray, (B,)
        Heading-integrator gain, rad of rudder per (rad s) of heading error (0: none).
    A, b : ndarray, (B, 3, 3) and (B, 3)
        Design model (used by the linear plant).
    """

    K: np.ndarray
    S: np.ndarray
    gain: np.ndarray
    phi: np.ndarray
    eta: np.ndarray
    mode: np.ndarray
    ki: np.ndarray
    A: np.ndarray
    b: np.ndarray

    def __len__(self) -> int:
        return len(self.gain)

    @property
    def switching(self) -> tuple[str, ...]:
        """Switching-function name per run."""
        return tuple(SWITCHING_MODES[m] for m in self.mode)

    @classmethod
    def from_law(cls, law: SlidingModeLaw, switching: str | Sequence[str], index=None,
                 ki: float | np.ndarray = 0.0) -> ControllerBatch:
        """Rows ``index`` (default all) of ``law`` with switching function(s) ``switching``."""
        idx = np.arange(len(law)) if index is None else np.asarray(index, int)
        B = len(idx)
        mode = mode_index(switching, B)
        return cls(law.K[idx].copy(), law.S[idx].copy(), law.switching_gain[idx].copy(),
                   law.phi[idx].copy(), law.eta[idx].copy(), mode,
                   np.broadcast_to(np.asarray(ki, float), (B,)).copy(), law.A[idx].copy(), law.b[idx].copy())


@dataclasses.dataclass(frozen=True)
class ScenarioBatch:
    """Everything that differs between the B runs of one :func:`simulate` call.

    Attributes
    ----------
    params : VehicleParams
        Single, or batched with shape (B,).
    speed : ndarray, (B,)
        Trim speed, m/s.
    x0 : ndarray, (B, 12)
        Initial state (normally the trim state with the initial heading).
    trim_state : ndarray, (B, 12)
        Trim state (its v is subtracted in x_err).
    u_trim : ndarray, (B, 3)
        Trim inputs; stern plane and propeller are held there, the rudder law adds to it.
    controller : ControllerBatch
    course : CourseBatch
    disturbance : DisturbanceBatch
    current_ned : ndarray, (B, 3) or None
        Ocean current, NED m/s.
    labels : tuple of str
    """

    params: VehicleParams
    speed: np.ndarray
    x0: np.ndarray
    trim_state: np.ndarray
    u_trim: np.ndarray
    controller: ControllerBatch
    course: CourseBatch
    disturbance: DisturbanceBatch
    current_ned: np.ndarray | None
    labels: tuple[str, ...]

    def __len__(self) -> int:
        return len(self.speed)


def simulate(
    batch: ScenarioBatch, *, duration: float, dt: float = DEFAULT_DT, plant: str = "nonlinear",
    rudder_saturation: bool = True, actuator_lag: bool = False, trace: bool = False,
    trace_every: int = 1, settling_band: float | np.ndarray = DEFAULT_SETTLING_BAND,
    reaching_band: float | np.ndarray | None = None, model: Model | None = None, backend: str = "auto",
    sway_reference: str = "water", on_divergence: str = "raise",
) -> SimResult:
    """Run B closed-loop scenarios with fixed-step RK4, the controller held over each step.

    A thin adapter: builds the blocks (:func:`closed_loop`) and flies them on the one time
    loop :func:`auvcli.simulate.loop.run`.

    Parameters
    ----------
    batch : ScenarioBatch
    duration : float
        Simulated time, s (rounded to a whole number of steps).
    dt : float
        Step, s.
    plant : {"nonlinear", "linear"}
        The 6-DOF model, or the law's linear yaw-plane model (A, b) for comparison.
    rudder_saturation : bool
        Clip the rudder command at +-``params.fin_limit``.
    actuator_lag : bool
        First-order rudder lag with ``params.actuator_time_constant``.
    trace : bool
        Keep time series (every ``trace_every``-th sample); otherwise memory is O(B).
    trace_every : int
        Keep every n-th sample in the trace (>= 1).
    settling_band : float or ndarray (B,)
        Heading band of the settling time, rad.
    reaching_band : float or ndarray (B,), optional
        |sigma| band of the reaching time (default: each law's phi).
    model : Model, optional
        Compiled model of ``batch.params`` (compiled here when omitted).
    backend : {"auto", "numpy", "numba"}
        Plant derivative of the nonlinear plant: NumPy reference, compiled numba kernel, or
        numba for batches >= ``auvcli.vehicle.plant.AUTO_MIN_BATCH`` when installed (see
        :func:`auvcli.vehicle.plant.plant_derivative`; same equations, tested equal).
    sway_reference : {"water", "ground"}
        Sway velocity fed to the law on the nonlinear plant: relative to the water (the
        velocity the linear design model is written in, and what the hydrodynamics act on) or
        over ground (the body-frame state v). They differ only in an ocean current, where the
        ground-referenced feedback K_v v_current biases the heading (see the Monte Carlo note).
    on_divergence : {"raise", "flag"}
        ``raise``: stop with :class:`SimulationDiverged` when any run's state becomes
        non-finite. ``flag``: freeze that run at its last finite state, carry on with the others,
        and report it through the metric ``diverged_time_s`` (its other metrics become NaN).

    Returns
    -------
    SimResult

    Raises
    ------
    SimulationDiverged
        If the state becomes non-finite (names the run and the time).
    """
    if not (math.isfinite(dt) and dt > 0):
        raise UsageError(f"dt: value {dt!r} not allowed: must be > 0 s")
    if not (math.isfinite(duration) and duration > 0):
        raise UsageError(f"duration: value {duration!r} not allowed: must be > 0 s")
    if plant not in ("nonlinear", "linear"):
        raise UsageError(f"plant: value {plant!r} not allowed: choose nonlinear or linear")
    if trace_every < 1:
        raise UsageError("trace_every: must be >= 1")
    if sway_reference not in ("water", "ground"):
        raise UsageError(f"sway_reference: value {sway_reference!r} not allowed: choose water or ground")
    if on_divergence not in ("raise", "flag"):
        raise UsageError(f"on_divergence: value {on_divergence!r} not allowed: choose raise or flag")
    model = model if model is not None else compile_model(batch.params)
    cl, x0 = closed_loop(batch, model=model, plant=plant, rudder_saturation=rudder_saturation,
                         actuator_lag=actuator_lag, trace_every=trace_every if trace else 0,
                         settling_band=settling_band, reaching_band=reaching_band, backend=backend,
                         sway_reference=sway_reference)
    return yaw_result(cl, x0, dt=dt, duration=duration, speed=batch.speed, on_divergence=on_divergence)


def closed_loop(
    batch: ScenarioBatch, *, model: Model, plant: str = "nonlinear", rudder_saturation: bool = True,
    actuator_lag: bool = False, trace_every: int = 0, settling_band: float | np.ndarray = DEFAULT_SETTLING_BAND,
    reaching_band: float | np.ndarray | None = None, backend: str = "auto", sway_reference: str = "water",
) -> tuple[ClosedLoop, np.ndarray]:
    """The blocks of a :class:`ScenarioBatch` (the yaw autopilot) and the initial state: :func:`yaw_loop`.

    Parameters
    ----------
    batch : ScenarioBatch
    model : Model
        Compiled model of ``batch.params``.
    plant : {"nonlinear", "linear"}
    rudder_saturation, actuator_lag : bool
    trace_every : int
        Record every n-th sample (0: no recorder).
    settling_band, reaching_band : float or ndarray (B,)
    backend : {"auto", "numpy", "numba"}
    sway_reference : {"water", "ground"}

    Returns
    -------
    (ClosedLoop, ndarray (B, nx))
    """
    B = len(batch)
    ctl = batch.controller
    current = batch.current_ned
    if current is not None and not np.any(current):
        current = None
    if plant == "linear" and current is not None:
        raise UsageError("the linear yaw model has no ocean current: set current_ned_mps = [0, 0, 0]")
    trim = TrimPoint(np.asarray(batch.speed, float), np.asarray(batch.trim_state, float),
                     np.asarray(batch.u_trim, float), np.zeros(B), np.ones(B, bool), ("",) * B, np.zeros(B))
    Ac = ctl.A - ctl.b[:, :, None] * ctl.K[:, None, :]
    law = SlidingModeLaw(trim.speed, np.zeros(3), ctl.A, ctl.b, ctl.K, Ac, ctl.S,
                         np.einsum("ij,ij->i", ctl.S, ctl.b), ctl.eta, ctl.phi, ctl.gain)
    x0 = np.asarray(batch.x0, float)
    setup = LoopSetup(switching=[SWITCHING_MODES[m] for m in ctl.mode], yaw_ki=ctl.ki, current_ned=current,
                      water_relative=sway_reference == "water", fin_saturation=rudder_saturation,
                      actuator_lag=actuator_lag, fin_slots=(RUDDER,), trace_every=trace_every,
                      initial_heading=x0[:, STATE_NAMES.index("psi")], initial_depth=x0[:, STATE_NAMES.index("z")],
                      backend=backend, disturbance=batch.disturbance, plant=plant)
    loop, _ = yaw_loop(batch.params, trim, law, course=batch.course, setup=setup, settling_band=settling_band,
                       reaching_band=reaching_band, model=model, labels=batch.labels)
    if plant == "nonlinear":  # the batch's own initial state (any, not only trim with a heading)
        return loop, np.array(x0, dtype=float, copy=True)
    v_trim = trim.state[:, STATE_NAMES.index("v")]
    return loop, np.stack([x0[:, STATE_NAMES.index("v")] - v_trim, x0[:, STATE_NAMES.index("r")],
                           x0[:, STATE_NAMES.index("psi")]], -1)
