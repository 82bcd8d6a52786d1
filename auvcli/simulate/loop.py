"""The closed-loop engine: ONE fixed-step time loop over composable blocks.

:func:`run` advances B runs of a :class:`ClosedLoop` (blocks of :mod:`auvcli.simulate.blocks`)
together, one (B, nx) array, no per-run Python loop. Per sample k (t_k = k dt):

0. sensors (when the loop has any): the measured state and current at t_k, which references and
   channels then read in the place of the true ones (observers keep the true state);
1. references: every reference block writes its named references from (t_k, x_k);
2. channels: the command u (B, 3) = [rudder, stern_plane, propeller] starts at the hold
   inputs (trim); each channel writes its slot(s) and its signals;
3. actuator: saturation, rate limit and lag give the inputs at the RK4 stage times
   t_k, t_k + h/2, t_k + h (the command held over the step);
4. observers (metrics, recorder) see the sample;
5. one classical RK4 step of the plant (:func:`rk4_step`), then the divergence check.

The loop knows no block type, so a new channel, guidance law or metric is a new block. A block
with a kernel (every shipped one but the plant) runs here through :mod:`auvcli.simulate.adapter`
(its kernel over the rows), a user's plain-NumPy block through its own methods.

A compiled step plugs in through :data:`COMPILED_LOOPS`: a factory ``factory(loop) -> runner |
None`` returns a runner with the signature of :func:`run` when every block of ``loop`` has a
compiled form (a ``kernel`` method: its typed record and numba kernels, see
:mod:`auvcli.simulate.kernel`), and ``None`` otherwise — then this NumPy loop runs (the factory
says so in a one-line notice). Registered: :func:`auvcli.simulate.compiled.compiled_runner`
(numba; imported on the first run, so importing the engine loads no numba).
"""

from __future__ import annotations

import contextlib
import dataclasses
import math

import numpy as np

from auvcli.errors import AuvcliError
from auvcli.simulate import adapter


def _numba_loop(loop: ClosedLoop) -> object:
    """The compiled loop of :mod:`auvcli.simulate.compiled` for ``loop`` (None: no compiled form)."""
    from auvcli.simulate.compiled import compiled_runner

    return compiled_runner(loop)


class SimulationDiverged(AuvcliError):
    """The simulated state became non-finite (exit status 3)."""

    exit_code = 3


@dataclasses.dataclass(frozen=True)
class LoopContext:
    """What blocks may know about the run when they start.

    Attributes
    ----------
    B : int
        Number of runs.
    dt : float
        Step, s.
    n_steps : int
        Number of steps (samples k = 0 .. n_steps).
    state_names : tuple of str
        The plant's state names (channels index the state by name).
    current_ned : ndarray (B, 3) or None
        Ocean current of the plant.
    """

    B: int
    dt: float
    n_steps: int
    state_names: tuple[str, ...]
    current_ned: np.ndarray | None

    def index(self, name: str) -> int:
        """Column of state ``name`` in x.

        Parameters
        ----------
        name : str

        Raises
        ------
        KeyError
            The plant has no such state.
        """
        if name not in self.state_names:
            raise KeyError(f"state {name!r} not in the plant's states {self.state_names}")
        return self.state_names.index(name)


@dataclasses.dataclass
class StepView:
    """One sample as the observers see it.

    Attributes
    ----------
    k : int
    t : float
    x : ndarray, (B, nx)
        State at t (do not keep: the loop integrates it in place).
    refs, signals : dict of ndarray (B,)
    cmd, act : ndarray, (B, 3)
        Commands (before saturation) and actual inputs at t.
    saturated : ndarray of bool, (B, 3)
    force : callable
        ``force(t)``: the plant's disturbance (B, 2), or None.
    """

    k: int
    t: float
    x: np.ndarray
    refs: dict
    signals: dict
    cmd: np.ndarray
    act: np.ndarray
    saturated: np.ndarray
    force: object


@dataclasses.dataclass(frozen=True)
class ClosedLoop:
    """The blocks of B closed-loop runs.

    Attributes
    ----------
    plant : SixDofPlant or LinearPlant (or any plant block)
    references : tuple of reference blocks
    channels : tuple of controller channels
    actuator : Actuator
    observers : tuple of observer blocks
    u_hold : ndarray, (B, 3)
        Inputs of the slots no channel commands (the trim inputs); initial actuator positions.
    labels : tuple of str
        One per run (named in the divergence error).
    sensors : tuple of sensor blocks
        The sensor stage (:mod:`auvcli.simulate.blocks.sensors`; each with a kernel): references and
        channels read the measured state and current they write. Empty (the default): the true ones.
    """

    plant: object
    references: tuple
    channels: tuple
    actuator: object
    observers: tuple
    u_hold: np.ndarray
    labels: tuple[str, ...]
    sensors: tuple = ()


#: Factories of compiled loops, tried in order by :func:`run` (``run(..., compiled=False)`` skips them).
COMPILED_LOOPS: list = [_numba_loop]


@dataclasses.dataclass(frozen=True)
class LoopResult:
    """What :func:`run` returns.

    Attributes
    ----------
    outputs : dict
        ``observer.name -> dict`` (observers with the same name are merged).
    diverged_time : ndarray, (B,)
        Time the run's state became non-finite (NaN: it did not; only with ``on_divergence="flag"``).
    x : ndarray, (B, nx)
        Final state.
    backend : str
        The plant stage's backend name.
    """

    outputs: dict
    diverged_time: np.ndarray
    x: np.ndarray
    backend: str


def run(loop: ClosedLoop, x0: np.ndarray, *, dt: float, n_steps: int, on_divergence: str = "raise",
        compiled: bool = True) -> LoopResult:
    """Fly the closed loop from ``x0`` (B, nx) for ``n_steps`` RK4 steps of ``dt``.

    Parameters
    ----------
    loop : ClosedLoop
    x0 : ndarray, (B, nx)
    dt : float
        Step, s.
    n_steps : int
    on_divergence : {"raise", "flag"}
        ``flag``: freeze a run whose state becomes non-finite at its last finite state and
        carry on (its time is in ``diverged_time``); ``raise``: :class:`SimulationDiverged`.
    compiled : bool
        Use a compiled loop from :data:`COMPILED_LOOPS` when one accepts ``loop``.

    Returns
    -------
    LoopResult

    Raises
    ------
    SimulationDiverged
        If a state becomes non-finite under ``raise`` (names the run and the time).
    """
    for factory in COMPILED_LOOPS if compiled else ():
        runner = factory(loop)
        if runner is not None:
            quiet = [c.quiet for c in loop.channels if hasattr(c, "quiet")]  # a user's law: its prints to stderr
            try:
                with quiet[0]() if quiet else contextlib.nullcontext():
                    return runner(loop, x0, dt=dt, n_steps=n_steps, on_divergence=on_divergence)
            except Exception as exc:  # a block's own code raised (a user's law: one line naming it)
                errs = [e for e in (getattr(c, "failed", lambda _e: None)(exc) for c in loop.channels) if e]
                if errs:
                    raise errs[0] from None
                raise
    x = np.array(x0, dtype=float, copy=True)
    B, h = len(x), float(dt)
    plant = loop.plant
    ctx = LoopContext(B, h, n_steps, tuple(plant.state_names), getattr(plant, "current_ned", None))
    stage = plant.start(ctx)
    board = adapter.Board(ctx, x, loop.u_hold, plant, stage)
    sensed = adapter.Sensors(loop.sensors, board) if loop.sensors else None
    refs_st = [(b, b.start(ctx, x)) for b in adapter.adapt(loop.references, "reference", board)]
    chan_st = [(c, c.start(ctx, x)) for c in adapter.adapt(loop.channels, "channel", board)]
    (actuator,) = adapter.adapt((loop.actuator,), "actuator", board)
    act_st = actuator.start(ctx, loop.u_hold)
    obs_st = [(o, o.start(ctx)) for o in adapter.adapt(loop.observers, "observer", board)]
    flag = on_divergence == "flag"
    diverged_t = np.full(B, np.nan)
    xs, x_prev = np.empty_like(x), (np.empty_like(x) if flag else None)
    for k in range(n_steps + 1):
        t = k * h
        refs, signals = {}, {}
        xm = x if sensed is None else sensed.measure(k, t, x)
        for blk, st in refs_st:
            blk.reference(t, xm, st, refs)
        cmd = np.array(loop.u_hold, dtype=float, copy=True)
        for ch, st in chan_st:
            ch.command(t, xm, refs, st, cmd, signals)
        u0, uh, u1, saturated = actuator.stages(cmd, act_st)
        view = StepView(k, t, x, refs, signals, cmd, u0, saturated, stage.force)
        for ob, st in obs_st:
            ob.observe(view, st)
        if k == n_steps:
            break
        if flag:  # a diverging run must not flood the output with overflow warnings
            x_prev[...] = x
            with np.errstate(over="ignore", invalid="ignore"):
                rk4_step(stage.f, x, xs, u0, uh, u1, t, h, 0.5 * h)
        else:
            rk4_step(stage.f, x, xs, u0, uh, u1, t, h, 0.5 * h)
        actuator.advance(act_st, u1)
        if not math.isfinite(float(x.sum())):
            _diverged(x, x_prev, diverged_t, t + h, k, loop.labels)
    outputs: dict = {}
    for ob, st in obs_st:
        outputs.setdefault(ob.name, {}).update(ob.finish(st))
    return LoopResult(outputs, diverged_t, x, getattr(stage, "name", ""))


def _diverged(x, x_prev, diverged_t, t_new: float, k: int, labels) -> None:
    """Freeze (flag mode: ``x_prev`` given) or raise for the runs whose state is non-finite."""
    bad = ~np.isfinite(x).all(axis=-1)
    if not bad.any():
        return
    if x_prev is not None:
        diverged_t[bad & np.isnan(diverged_t)] = t_new
        x[bad] = x_prev[bad]  # freeze at the last finite state
        return
    i = int(np.flatnonzero(bad)[0])
    raise SimulationDiverged(
        f"simulation diverged: state of run {i} ({labels[i]}) became non-finite at "
        f"t = {t_new:.4g} s (step {k + 1}; {int(bad.sum())} of {len(x)} runs affected)")


def rk4_step(f, x: np.ndarray, xs: np.ndarray, a0, ah, a1, t: float, h: float, h2: float) -> None:
    """One classical RK4 step of ``x`` in place (inputs a0 at t, ah at t + h/2, a1 at t + h).

    Parameters
    ----------
    f : callable
        ``f(x, u, t) -> x_dot``.
    x : ndarray, (B, nx)
        State, advanced in place.
    xs : ndarray, (B, nx)
        Stage buffer.
    a0, ah, a1 : ndarray
        Inputs at the stage times.
    t, h, h2 : float
        Time, step and half step.
    """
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
