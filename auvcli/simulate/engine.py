"""Fixed-step RK4 closed-loop simulation of a batch of scenarios.

One call advances B scenarios in one array: each has its own trim (speed, propeller at trim
rpm, stern plane at trim), its own yaw law (K, S, switching gain, phi, switching function,
optional heading-integrator gain), course command, disturbance and current; the vehicle
parameters may be single or batched (B,) (Monte Carlo over coefficients). There is no
per-scenario Python loop inside the time loop.

Per step k (t_k = k dt):

1. error state x_err = (v - v_trim, r, wrap(psi - psi_d(t_k))) and sigma = S^T x_err;
2. rudder command delta = delta_trim - K x_err - k_i z + g sat(sigma / phi), sat = tanh,
   sign, or 0 (``linear``: the plain state-feedback baseline); z = integral of the heading
   error (held-controller Euler update);
3. optional clipping at +-fin_limit, optional first-order actuator lag (time constant from
   the vehicle data), discretised exactly: over the step the command c is held, so the
   actual rudder is c + (a_k - c) exp(-(t - t_k)/tau), evaluated at the RK4 stage times;
4. one classical RK4 step of the plant with that input and the disturbance evaluated at the
   stage times. The nonlinear plant is :meth:`Model.derivative` plus the disturbance
   acceleration M^-1 (0, Y_d, 0, 0, 0, N_d); the linear one is the law's own yaw model
   x_dot = A x + b (delta - delta_trim) + M_vr^-1 (Y_d, N_d) (M^-1 rows v, r).

Choice of the default step (dt = 0.05 s): all closed-loop modes of the linearised 6-DOF
model with the boundary-layer law are slower than |lambda| ~ 0.9 1/s at 0.75 and 1.5 m/s,
so |lambda dt| < 0.05 (RK4 is accurate to ~1e-8 per step and far from its stability limit
2.8); the tanh law moves sigma by at most eta dt ~ 2e-4 per step, 1/50 of phi = 0.01, so the
boundary layer is resolved and tanh does not chatter numerically; the held sign law can
switch every step, i.e. chattering at up to 1/(2 dt) = 10 Hz, clearly visible; and the
step resolves the 0.1 s actuator lag (discretised exactly anyway).
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Sequence

import numpy as np

from auvcli.control.smc import SlidingModeLaw
from auvcli.errors import AuvcliError, UsageError
from auvcli.simulate.metrics import StreamingMetrics
from auvcli.simulate.result import SimResult, Trace
from auvcli.simulate.scenario import CourseBatch, DisturbanceBatch, yaw_block_inverse
from auvcli.vehicle.dynamics import STATE_NAMES, Model, compile_model
from auvcli.vehicle.params import VehicleParams

SWITCHING_MODES = ("tanh", "sign", "linear")
DEFAULT_DT = 0.05
#: Default heading band of the settling time, rad (0.5 deg).
DEFAULT_SETTLING_BAND = math.radians(0.5)
_TWO_PI = 2.0 * math.pi


class SimulationDiverged(AuvcliError):
    """The simulated state became non-finite (exit status 3)."""

    exit_code = 3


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
        sw = [switching] * B if isinstance(switching, str) else list(switching)
        if len(sw) != B:
            raise UsageError(f"switching: need {B} entries, got {len(sw)}")
        bad = [s for s in sw if s not in SWITCHING_MODES]
        if bad:
            raise UsageError(f"switching: value {bad[0]!r} not allowed: choose one of {', '.join(SWITCHING_MODES)}")
        mode = np.array([SWITCHING_MODES.index(s) for s in sw], dtype=np.int64)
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
        numba for batches >= ``auvcli.benchmark.backend.AUTO_MIN_BATCH`` when installed (see
        :func:`auvcli.benchmark.backend.plant_derivative`; same equations, tested equal).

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
    B = len(batch)
    ctl = batch.controller
    n_steps = max(1, int(round(duration / dt)))
    h, h2 = float(dt), 0.5 * float(dt)
    model = model if model is not None else compile_model(batch.params)
    P = batch.params
    fin = np.broadcast_to(np.asarray(P.fin_limit, float), (B,)).copy()
    tau = np.broadcast_to(np.asarray(P.actuator_time_constant, float), (B,)).copy()
    e_half, e_full = np.exp(-h2 / tau), np.exp(-h / tau)

    # --- hoisted constants ----------------------------------------------------------------
    K0, K1, K2 = (ctl.K[:, j].copy() for j in range(3))
    S0, S1, S2 = (ctl.S[:, j].copy() for j in range(3))
    gain, inv_phi, ki = ctl.gain, 1.0 / ctl.phi, ctl.ki
    w_tanh = (ctl.mode == 0).astype(float)
    w_sign = (ctl.mode == 1).astype(float)
    has_tanh, has_sign = bool(w_tanh.any()), bool(w_sign.any())
    all_tanh, all_sign = bool(w_tanh.all()), bool(w_sign.all())
    has_ki = bool(np.any(ki))
    v_trim = batch.trim_state[:, 1].copy()
    d_trim = batch.u_trim[:, 0].copy()
    course: CourseBatch = batch.course
    dist: DisturbanceBatch = batch.disturbance
    has_dist = not dist.is_zero
    M_inv = np.broadcast_to(model.M_inv, (B, 6, 6)) if model.M_inv.ndim == 3 else model.M_inv
    Mc = M_inv[..., :, [1, 5]]                 # (6, 2) or (B, 6, 2): acceleration per unit (Y, N)
    Mvr_inv = yaw_block_inverse(model.M)       # (2, 2) or (B, 2, 2): for the reported ||Delta f||
    current = batch.current_ned
    if current is not None and not np.any(current):
        current = None
    f_cache: list = [None, None]

    def force(t: float) -> np.ndarray:  # the disturbance at t, each stage time evaluated once
        if f_cache[0] != t:
            f_cache[0], f_cache[1] = t, dist.force(t)
        return f_cache[1]

    if plant == "nonlinear":
        x = np.array(batch.x0, dtype=float, copy=True)
        iv, ir, ip = 1, 5, 11
        u_stage = np.array(batch.u_trim, dtype=float, copy=True)
        from auvcli.benchmark.backend import plant_derivative

        rhs = plant_derivative(model, B, backend, Mc if has_dist else None)

        def f(xs: np.ndarray, rud: np.ndarray, t: float) -> np.ndarray:
            u_stage[:, 0] = rud
            return rhs(xs, u_stage, current, force(t) if has_dist else None)
        names = STATE_NAMES
    else:
        x = np.stack([batch.x0[:, 1] - v_trim, batch.x0[:, 5], batch.x0[:, 11]], -1)
        iv, ir, ip = 0, 1, 2
        A, bb = ctl.A, ctl.b
        Mlin = Mc[..., [1, 5], :]                # rows v, r of M^-1, columns (Y, N)

        def f(xs: np.ndarray, rud: np.ndarray, t: float) -> np.ndarray:
            out = np.matmul(A, xs[:, :, None])[:, :, 0]
            out += bb * (rud - d_trim)[:, None]
            if has_dist:
                fd = force(t)
                out[:, :2] += fd[:, 0, None] * Mlin[..., :, 0] + fd[:, 1, None] * Mlin[..., :, 1]
            return out
        names = ("v", "r", "psi")
        if current is not None:
            raise UsageError("the linear yaw model has no ocean current: set current_ned_mps = [0, 0, 0]")

    rb = ctl.phi if reaching_band is None else np.broadcast_to(np.asarray(reaching_band, float), (B,))
    met = StreamingMetrics(B, h, n_steps, course.last_change, course.last_step,
                           np.broadcast_to(np.asarray(settling_band, float), (B,)), rb, ctl.eta,
                           s_norm=np.linalg.norm(ctl.S, axis=1))
    xs = np.empty_like(x)
    z = np.zeros(B)
    lag = x[:, 0] * 0.0 + d_trim if actuator_lag else None  # actual rudder state (starts at trim)
    tr: dict[str, list] | None = (
        {k: [] for k in ("t", "x", "psid", "err", "cmd", "act", "sigma", "sw")} if trace else None)

    water_sway = plant == "nonlinear" and sway_reference == "water" and current is not None
    flag = on_divergence == "flag"
    diverged_t = np.full(B, np.nan)
    x_prev = np.empty_like(x) if flag else None

    for k in range(n_steps + 1):
        t = k * h
        psid = course.reference(t)
        ev = x[:, iv] - v_trim if plant == "nonlinear" else x[:, iv]
        if water_sway:
            ev = ev - current_sway(x, current)
        er = x[:, ir]
        ep = np.remainder(x[:, ip] - psid + math.pi, _TWO_PI) - math.pi
        sigma = S0 * ev + S1 * er + S2 * ep
        cmd = d_trim - (K0 * ev + K1 * er + K2 * ep)
        if has_ki:
            cmd -= ki * z
        if all_tanh:
            sw = np.tanh(sigma * inv_phi)
        elif all_sign:
            sw = np.sign(sigma)
        else:
            sw = np.zeros(B)
            if has_tanh:
                sw += w_tanh * np.tanh(sigma * inv_phi)
            if has_sign:
                sw += w_sign * np.sign(sigma)
        cmd += gain * sw
        if rudder_saturation:
            c = np.clip(cmd, -fin, fin)
            saturated = c != cmd
        else:
            c, saturated = cmd, None
        act = lag if actuator_lag else c
        dfn = None
        if has_dist:
            fd = force(t)
            acc = np.einsum("...ij,...j->...i", Mvr_inv, fd) if Mvr_inv.ndim == 3 else fd @ Mvr_inv.T
            dfn = np.sqrt(acc[:, 0] ** 2 + acc[:, 1] ** 2)
        met.update(k, t, ep, sigma, act, saturated, dfn)
        if tr is not None and k % trace_every == 0:
            for key, val in (("t", t), ("x", x.copy()), ("psid", psid), ("err", ep), ("cmd", cmd),
                             ("act", np.array(act, copy=True)), ("sigma", sigma), ("sw", sw)):
                tr[key].append(val)
        if k == n_steps:
            break
        # --- one RK4 step, controller held ------------------------------------------------
        if actuator_lag:
            a0 = lag
            ah = c + (a0 - c) * e_half
            a1 = c + (a0 - c) * e_full
        else:
            a0 = ah = a1 = c
        if flag:
            x_prev[...] = x
        if flag:  # a diverging run must not flood the output with overflow warnings
            with np.errstate(over="ignore", invalid="ignore"):
                rk4_step(f, x, xs, a0, ah, a1, t, h, h2)
        else:
            rk4_step(f, x, xs, a0, ah, a1, t, h, h2)
        if has_ki:
            z += ep * h
        if actuator_lag:
            lag = a1
        if not math.isfinite(float(x.sum())):
            bad = ~np.isfinite(x).all(axis=-1)
            if bad.any() and flag:
                diverged_t[bad & np.isnan(diverged_t)] = t + h
                x[bad] = x_prev[bad]  # freeze at the last finite state
            elif bad.any():
                i = int(np.flatnonzero(bad)[0])
                raise SimulationDiverged(
                    f"simulation diverged: state of run {i} ({batch.labels[i]}) became non-finite at "
                    f"t = {t + h:.4g} s (step {k + 1}; {int(bad.sum())} of {B} runs affected)")

    trace_obj = None
    if tr is not None:
        trace_obj = Trace(np.array(tr["t"]), np.array(tr["x"]), tuple(names), np.array(tr["psid"]),
                          np.array(tr["err"]), np.array(tr["cmd"]), np.array(tr["act"]),
                          np.array(tr["sigma"]), np.array(tr["sw"]))
    metrics = met.finish()
    gone = np.isfinite(diverged_t)
    if gone.any():
        for key, val in metrics.items():
            metrics[key] = np.where(gone, np.nan, val.astype(float))
    metrics["diverged_time_s"] = diverged_t
    return SimResult(tuple(batch.labels), np.asarray(batch.speed, float).copy(), ctl.switching, plant, h,
                     n_steps * h, metrics, ctl.eta.copy(), trace_obj)


def rk4_step(f, x: np.ndarray, xs: np.ndarray, a0, ah, a1, t: float, h: float, h2: float) -> None:
    """One classical RK4 step of ``x`` in place (inputs a0 at t, ah at t + h/2, a1 at t + h)."""
    k1 = f(x, a0, t)
    np.multiply(k1, h2, out=xs)
    xs += x
    k2 = f(xs, ah, t + h2)
    np.multiply(k2, h2, out=xs)
    xs += x
    k3 = f(xs, ah, t + h2)
    np.multiply(k3, h, out=xs)
    xs += x
    k4 = f(xs, a1, t + h)
    k2 += k3
    k2 *= 2.0
    k2 += k1
    k2 += k4
    k2 *= h / 6.0
    x += k2


def current_sway(x: np.ndarray, current_ned: np.ndarray) -> np.ndarray:
    """Body-frame sway component of a NED current, (R^T v_c)_y, m/s, for states ``x`` (B, 12)."""
    c = np.asarray(current_ned, float)
    cf, sf = np.cos(x[:, 9]), np.sin(x[:, 9])
    ct, st = np.cos(x[:, 10]), np.sin(x[:, 10])
    cp, sp = np.cos(x[:, 11]), np.sin(x[:, 11])
    return ((-sp * cf + cp * st * sf) * c[..., 0] + (cp * cf + sf * st * sp) * c[..., 1]
            + ct * sf * c[..., 2])
