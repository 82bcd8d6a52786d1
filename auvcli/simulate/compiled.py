"""Compiled (numba) form of the closed-loop engine :func:`auvcli.simulate.loop.run`.

Registered in :data:`auvcli.simulate.loop.COMPILED_LOOPS`: :func:`compiled_runner` accepts a
:class:`~auvcli.simulate.loop.ClosedLoop` whose blocks all have a compiled form (a ``kernel``
method, see :mod:`auvcli.simulate.kernel`); :func:`run_compiled` packs their records and flies
every run (any B, including 1) in the fused loop :mod:`auvcli.simulate.fused` writes from the
block list. It knows no block type: the shipped blocks, and any user block with a kernel, fly the
same way. The B runs are independent, so each is integrated over all its steps while its state
stays in cache, and ``threads`` > 1 splits the runs into contiguous chunks flown by Python threads
(the compiled loop releases the GIL; the result does not depend on the thread count).

A block without a compiled form (a guidance law of another class, the linear plant, a user's
NumPy-only block) keeps the NumPy loop, with a one-line notice on stderr (once per process).
"""

from __future__ import annotations

import sys

import numpy as np

from auvcli.simulate.kernel import NOT_COMPILED

_NOTICES: set[str] = set()

#: Runs flown in lockstep by one compiled call (see :mod:`auvcli.simulate.fused`): each RK4 stage
#: evaluates their derivatives together, so the CPU overlaps independent vehicles. The result does
#: not depend on it.
LANES = 8
#: A call of fewer vehicle-steps (a fraction of a second) is flown on the caller's thread (no helper thread).
SHORT_RUN_STEPS = 100_000


#: The compiled loop of each block combination flown in this process (the kernels loaded in a process
#: stay what they are; a new process writes the loop's source again and so sees any edit).
_FLY: dict[str, object] = {}


def _notice(text: str) -> None:
    if text in _NOTICES:
        return
    _NOTICES.add(text)
    if text.startswith("compiling"):  # progress on a terminal, now (see run_compiled)
        try:
            sys.stderr.write(f"auvcli: note: {text}\n")
        except (OSError, ValueError, AttributeError):  # pragma: no cover
            pass
        return
    from auvcli.errors import note

    note(text)


_NOTICES_COMPILE: list[bool] = []


def _to_terminal() -> bool:
    try:
        return bool(sys.stderr.isatty())
    except (AttributeError, ValueError, OSError):
        return False


def _unsupported(loop) -> str | None:
    """Name of the first block of ``loop`` without a compiled form (None: all have one)."""
    from auvcli.simulate import fused

    return fused.without_kernel(loop)


def compiled_runner(loop) -> object:
    """The compiled runner for ``loop``, or None (then the NumPy loop runs; a notice says why).

    Parameters
    ----------
    loop : ClosedLoop

    Returns
    -------
    callable or None
        With the signature of :func:`auvcli.simulate.loop.run` (minus ``compiled``).
    """
    from auvcli.vehicle.plant import numba_available

    if not numba_available():
        return None
    bad = _unsupported(loop)
    if bad is not None:
        _notice(f"block {bad} has no compiled form: running the NumPy loop")
        return None
    return run_compiled


def _threads() -> int:
    from auvcli.vehicle import plant as vp

    return int(vp._chosen[-1]) if vp._chosen else int(vp.DEFAULT_THREADS)


def run_compiled(loop, x0: np.ndarray, *, dt: float, n_steps: int, on_divergence: str = "raise",
                 threads: int | None = None) -> object:
    """Fly ``loop`` in the fused loop written from its blocks' kernels (:mod:`auvcli.simulate.fused`;
    same contract as :func:`auvcli.simulate.loop.run`); a block without a compiled form for this run
    gives the NumPy loop (with a notice).

    Parameters
    ----------
    loop : ClosedLoop
    x0 : ndarray, (B, 12)
    dt : float
    n_steps : int
    on_divergence : {"raise", "flag"}
    threads : int, optional
        Python threads flying contiguous chunks of runs (default: the count of
        :func:`auvcli.vehicle.plant.numba_threads`, else 1).

    Returns
    -------
    LoopResult
    """
    from auvcli.simulate import fused
    from auvcli.simulate.loop import LoopResult, SimulationDiverged, run
    from auvcli.vehicle.dynamics_numba import has_disk_cache

    X = np.array(x0, dtype=float, copy=True, order="C")
    B, h, n_steps = len(X), float(dt), int(n_steps)
    packed = fused.pack(loop, X, h, n_steps)
    if not isinstance(packed, tuple):  # the block that has no compiled form for this run, or NOT_COMPILED
        if packed is not NOT_COMPILED:  # (the user's choice of the NumPy form: no notice)
            _notice(f"block {packed} has no compiled form: running the NumPy loop")
        return run(loop, x0, dt=dt, n_steps=n_steps, on_divergence=on_divergence, compiled=False)
    kctx, plant, refs, chans, act, obs, sens = packed
    w = fused._where
    pv = plant.advance_data if plant.advance_data is not None else plant.data
    spec = {"plant": (w(plant.step), w(plant.advance), len(plant.data), len(pv)),
            "act": (w(act.step), w(act.advance), len(act.data), 0),
            "refs": [(w(k.step), len(k.data)) for k in refs],
            "chans": [(w(k.step), len(k.data)) for k in chans],
            "obs": [(w(k.step), len(k.data)) for k in obs]}
    if sens:  # the sensor stage (a loop without sensors: the spec, source and loop of before)
        spec["sens"] = [(w(k.step), len(k.data)) for k in sens]
    key = repr(spec)  # the kernels of this process do not change: one generated loop per combination
    fly = _FLY.get(key)
    if fly is None:
        fly = _FLY[key] = fused.compiled(fused.source(spec))
    if not _NOTICES_COMPILE and has_disk_cache(fly) is False and _to_terminal():
        _NOTICES_COMPILE.append(True)
        _notice("compiling the closed loop for this machine (first run after installing or upgrading; "
                "a few seconds, cached for later runs)")
    divt = np.full(B, np.nan)
    divk = np.full(B, -1, np.int64)
    stop = np.zeros(1, np.int64)
    flag = on_divergence == "flag"
    run_t = (h, n_steps, flag, len(kctx.names), np.ascontiguousarray(np.broadcast_to(kctx.u_hold, (B, 3))),
             divt, divk, stop)
    data = ((plant.data, pv), tuple(k.data for k in refs), tuple(k.data for k in chans), act.data,
            tuple(k.data for k in obs)) + ((tuple(k.data for k in sens),) if sens else ())
    nth = min(max(1, int(threads if threads is not None else _threads())), B)

    def fly_chunk(lo: int, hi: int) -> None:
        fly(lo, hi, X, run_t, fused.work(max(1, min(int(LANES), hi - lo)), len(kctx.names), bool(sens),
                                         kctx.lanes_contiguous), *data)

    def fly_all() -> None:
        if nth == 1:
            fly_chunk(0, B)
            return
        from concurrent.futures import ThreadPoolExecutor

        chunk = (B + nth - 1) // nth
        with ThreadPoolExecutor(nth) as ex:
            for f in [ex.submit(fly_chunk, lo, min(B, lo + chunk)) for lo in range(0, B, chunk)]:
                f.result()

    interruptible(fly_all, stop, short=B * n_steps < SHORT_RUN_STEPS)
    if not flag and (divk >= 0).any():
        kk = int(divk[divk >= 0].min())
        bad = divk == kk
        i = int(np.flatnonzero(bad)[0])
        raise SimulationDiverged(
            f"simulation diverged: state of run {i} ({loop.labels[i]}) became non-finite at "
            f"t = {(kk + 1) * h:.4g} s (step {kk + 1}; {int(bad.sum())} of {B} runs affected)")
    outputs: dict = {}
    for o, k in zip(loop.observers, obs, strict=True):
        outputs.setdefault(o.name, {}).update(k.finish(k.data))
    return LoopResult(outputs, divt, X, "numba-compiled-loop")


def interruptible(fn, stop: np.ndarray, *, short: bool = False) -> None:
    """Call ``fn()`` (a compiled run that looks at ``stop[0]`` every
    :data:`auvcli.simulate.fused.STOP_EVERY` steps) so that a Ctrl-C or SIGTERM stops it within milliseconds.

    On the main thread ``fn`` runs in a helper thread (the kernel releases the GIL) while the main
    thread waits in short joins, where Python's signal handlers run; when one raises
    (KeyboardInterrupt, :class:`~auvcli.output.Terminated`), ``stop[0]`` is set, the helper
    returns at its next look and the exception goes on. Elsewhere (a worker thread, which
    receives no signals), and for a ``short`` call, ``fn`` is called directly.

    Parameters
    ----------
    fn : callable
        No arguments; its exceptions are raised here.
    stop : ndarray of int64, (1,)
        The kernel's stop flag.
    short : bool
        The call ends within a fraction of a second anyway.
    """
    import threading

    if short or threading.current_thread() is not threading.main_thread():
        fn()
        return
    failed: list[BaseException] = []

    def target() -> None:
        try:
            fn()
        except BaseException as exc:  # noqa: BLE001 - raised on the caller's thread below
            failed.append(exc)

    th = threading.Thread(target=target, name="auvcli-compiled-loop", daemon=True)
    th.start()
    try:
        while th.is_alive():
            th.join(0.2)
    except BaseException:
        stop[0] = 1
        th.join()
        raise
    if failed:
        raise failed[0]
