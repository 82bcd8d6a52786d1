"""Speed ratios of the compiled closed loop, each against a baseline timed in turn in the same run.

The workload is that of :mod:`auvcli.benchmark.measure` (:func:`~auvcli.benchmark.measure.workload`);
every timing is the best of ``repeat`` rounds after a warm-up, the two timings of a ratio
interleaved (:func:`~auvcli.benchmark.measure._best_interleaved`). No timing is asserted anywhere.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

from auvcli.benchmark.measure import WorkloadSpec, _best_interleaved, machine, workload
from auvcli.errors import UsageError
from auvcli.vehicle.plant import numba_available, numba_threads

#: What each ratio of :func:`run_ratios` compares (numerator time / denominator time).
RATIO_WHAT = {
    "one_vehicle_compiled_vs_numpy_engine": "B = 1, whole manoeuvre: NumPy loop (numba derivative) / compiled loop",
    "one_vehicle_compiled_vs_numpy_engine_numpy_model_short_run":
        "B = 1, short run: NumPy loop (NumPy derivative) / compiled loop",
    "one_vehicle_compiled_vs_numpy_engine_short_run": "B = 1, short run: NumPy loop (numba derivative) / compiled loop",
    "batch_engine_vs_kernel_ceiling": "large B: 4 derivative-kernel calls per step alone / compiled loop",
    "batch_vs_per_vehicle_numpy_loop": "large B: compiled loop (best of 1, 2 threads) vs one vehicle at a time "
                                       "(NumPy loop, NumPy derivative), vehicle-steps/s",
    "threads_2_vs_1": "large B: compiled loop on 1 thread / on 2 threads",
}


#: Targets for the ratios of :func:`run_ratios`.
RATIO_TARGETS = {"one_vehicle_compiled_vs_numpy_engine": 100.0, "batch_engine_vs_kernel_ceiling": 0.85,
                 "batch_vs_per_vehicle_numpy_loop": 2000.0, "threads_2_vs_1": 1.7}


def run_ratios(spec: WorkloadSpec, *, batch: int = 4096, steps: int = 40, one_steps: int = 400, repeat: int = 5,
               loop_vehicles: int = 4, on_progress: Callable[[str], None] | None = None) -> dict:
    """The speed ratios of the compiled closed loop, every timing the best of ``repeat`` (after a warm-up) in this run.

    Each ratio's two timings are interleaved (:func:`_best_interleaved`: one of each per round).

    - ``one_vehicle_compiled_vs_numpy_engine``: B = 1 over the whole ``[simulation]`` manoeuvre
      (duration / dt steps: the single-vehicle run of ``simulate`` and ``reproduce-paper``),
      compiled loop vs the NumPy loop on the numba derivative kernel (the faster NumPy-loop
      configuration); ``..._short_run``: the same over ``one_steps`` steps only, where the
      compiled loop's fixed set-up cost per call (~1 ms) weighs more; ``..._numpy_model_short_run``:
      vs the NumPy loop on the NumPy derivative, over ``one_steps`` steps;
    - ``batch_engine_vs_kernel_ceiling``: at B = ``batch``, the time of 4 calls of the batch
      derivative kernel per RK4 step (nothing else) over the compiled engine's time;
    - ``batch_vs_per_vehicle_numpy_loop``: vehicle-steps/s of the compiled engine at B = ``batch``
      (the faster of 1 and 2 threads) over the per-vehicle loop (the NumPy engine at B = 1 with
      the NumPy model, vehicle after vehicle, ``loop_vehicles`` vehicles);
    - ``threads_2_vs_1``: the compiled engine at B = ``batch`` on 1 thread over 2 threads, each
      the best of both rounds that time it (2 ``repeat`` runs each: one run of 1 and one of 2
      threads per round of the ceiling and per round of the per-vehicle loop). The same 2-thread
      call measured 0.99 s in one round and 0.81 s in the other of one run on this VM (its
      second core wakes up late after a long single-threaded stretch), so a single pairing
      understates it.

    Parameters
    ----------
    spec : WorkloadSpec
    batch : int
        Batch size of the batch ratios (>= 1).
    steps : int
        RK4 steps of the batch timings.
    one_steps : int
        RK4 steps of the short B = 1 timings.
    repeat : int
        Timed rounds per measurement (best counts).
    loop_vehicles : int
        Vehicles of the per-vehicle loop.
    on_progress : callable, optional

    Returns
    -------
    dict
        ``ratios`` (name -> value), ``targets``, ``met``, the timings and the machine.

    Raises
    ------
    UsageError
        numba is not installed (the compiled loop needs it).
    """
    if not numba_available():
        raise UsageError("bench ratios: numba is not installed (pip install numba)")
    say = on_progress or (lambda s: None)
    wl = workload(spec, max(batch, loop_vehicles))
    dt = float(wl.manoeuvre.dt)
    full_steps = max(1, int(round(float(wl.manoeuvre.duration) / dt)))
    with numba_threads(1):
        t = _time_one_vehicle(wl, dt, full_steps=full_steps, one_steps=one_steps, repeat=repeat, say=say)
        t.update(_time_batch(wl, dt, batch=batch, steps=steps, loop_vehicles=loop_vehicles, repeat=repeat, say=say))
    batch_rate = batch * steps / t["batch_compiled_1_thread"]
    ratios = _ratios(t, batch=batch, steps=steps, loop_vehicles=loop_vehicles)
    return {"machine": machine(), "batch": batch, "steps": steps, "one_steps": one_steps,
            "one_full_steps": full_steps, "repeat": repeat, "dt_s": dt, "loop_vehicles": loop_vehicles,
            "times_s": t, "batch_steps_per_s": batch_rate, "ratios": ratios, "targets": dict(RATIO_TARGETS),
            "met": {k: bool(ratios[k] >= v) for k, v in RATIO_TARGETS.items()}}


def _loop_of(wl, B: int, backend: str, vehicle: int | None = None):
    """The closed loop of the workload's first ``B`` runs (``vehicle``: only that run) on ``backend``."""
    from auvcli.vehicle.models import compile_model

    idx = wl.vehicles(B)
    if vehicle is not None:
        idx = idx[[vehicle]]
    return wl.loop(idx, backend, compile_model(wl.params(idx)))


def _time_one_vehicle(wl, dt: float, *, full_steps: int, one_steps: int, repeat: int,
                      say: Callable[[str], None]) -> dict[str, float]:
    """The B = 1 timings of :func:`run_ratios`: compiled loop against the NumPy loop, full and short runs."""
    from auvcli.simulate.compiled import run_compiled
    from auvcli.simulate.loop import run

    t: dict[str, float] = {}
    cl, x0 = _loop_of(wl, 1, "numba")
    cln, x0n = _loop_of(wl, 1, "numpy")
    say(f"B = 1, {full_steps} steps: compiled loop, NumPy loop (numba kernel)")
    tt = _best_interleaved({
        "one_compiled": lambda: run_compiled(cl, x0, dt=dt, n_steps=full_steps, threads=1),
        "one_numpy_loop_numba_kernel": lambda: run(cl, x0, dt=dt, n_steps=full_steps, compiled=False),
    }, max(1, min(repeat, 3)))  # the NumPy loop takes seconds here: 3 rounds at most
    t.update(tt)
    say(f"B = 1, {one_steps} steps: compiled loop, NumPy loop (numba kernel, NumPy model)")
    tt = _best_interleaved({
        "one_short_compiled": lambda: run_compiled(cl, x0, dt=dt, n_steps=one_steps, threads=1),
        "one_short_numpy_loop_numba_kernel": lambda: run(cl, x0, dt=dt, n_steps=one_steps, compiled=False),
        "one_short_numpy_loop_numpy_model": lambda: run(cln, x0n, dt=dt, n_steps=one_steps, compiled=False),
    }, repeat)
    t.update(tt)
    return t


def _time_batch(wl, dt: float, *, batch: int, steps: int, loop_vehicles: int, repeat: int,
                say: Callable[[str], None]) -> dict[str, float]:
    """The batch timings of :func:`run_ratios`: 1 and 2 threads, the kernel-only ceiling, the per-vehicle loop."""
    from auvcli.simulate.compiled import run_compiled
    from auvcli.simulate.loop import run
    from auvcli.vehicle.models import for_model

    t: dict[str, float] = {}
    say(f"B = {batch}: compiled loop on 1 and 2 threads, kernel-only ceiling")
    clb, xb = _loop_of(wl, batch, "numba")
    kern = for_model(clb.plant.model).compiled(clb.plant.model)
    xk = np.array(xb, float)
    uk = np.ascontiguousarray(clb.u_hold)
    cur = clb.plant.current_ned
    out = np.empty_like(xk)

    def kernel_only():
        for _ in range(steps):
            for _ in range(4):
                kern(xk, uk, cur, out)

    tt = _best_interleaved({
        "batch_compiled_1_thread": lambda: run_compiled(clb, xb, dt=dt, n_steps=steps, threads=1),
        "batch_kernel_only": kernel_only,
        "batch_compiled_2_threads": lambda: run_compiled(clb, xb, dt=dt, n_steps=steps, threads=2),
    }, repeat)
    t.update(tt)
    say("per-vehicle NumPy loop")

    def per_vehicle():
        for cl1, x1 in loops:
            run(cl1, x1, dt=dt, n_steps=steps, compiled=False)

    loops = [_loop_of(wl, loop_vehicles, "numpy", vehicle=i) for i in range(loop_vehicles)]
    tt = _best_interleaved({
        "per_vehicle_numpy_loop": per_vehicle,
        "batch_compiled_2_threads_again": lambda: run_compiled(clb, xb, dt=dt, n_steps=steps, threads=2),
        "batch_compiled_1_thread_again": lambda: run_compiled(clb, xb, dt=dt, n_steps=steps, threads=1),
    }, repeat)
    t.update(tt)
    return t


def _ratios(t: dict[str, float], *, batch: int, steps: int, loop_vehicles: int) -> dict[str, float]:
    """The ratios of :func:`run_ratios` from its timings."""
    best_batch = min(t["batch_compiled_1_thread"], t["batch_compiled_2_threads_again"])
    loop_rate = loop_vehicles * steps / t["per_vehicle_numpy_loop"]
    return {
        "one_vehicle_compiled_vs_numpy_engine": t["one_numpy_loop_numba_kernel"] / t["one_compiled"],
        "one_vehicle_compiled_vs_numpy_engine_numpy_model_short_run": t["one_short_numpy_loop_numpy_model"]
        / t["one_short_compiled"],
        "one_vehicle_compiled_vs_numpy_engine_short_run": t["one_short_numpy_loop_numba_kernel"]
        / t["one_short_compiled"],
        "batch_engine_vs_kernel_ceiling": t["batch_kernel_only"] / t["batch_compiled_1_thread"],
        "batch_vs_per_vehicle_numpy_loop": (batch * steps / best_batch) / loop_rate,
        "threads_2_vs_1": min(t["batch_compiled_1_thread"], t["batch_compiled_1_thread_again"])
        / min(t["batch_compiled_2_threads"], t["batch_compiled_2_threads_again"]),
    }


def ratios_markdown(res: dict) -> str:
    """The ratios of :func:`run_ratios` as a markdown table (with the machine and load)."""
    m = res["machine"]
    lines = ["| ratio (JSON key) | what is compared | measured | target | met |", "|---|---|---:|---:|---|"]
    for k, v in res["ratios"].items():
        tgt = res["targets"].get(k)
        lines.append(f"| {k} | {RATIO_WHAT.get(k, '')} | {v:.3g} | {'' if tgt is None else f'{tgt:g}'} | "
                     f"{'' if tgt is None else ('yes' if res['met'][k] else 'NO')} |")
    lines.append("")
    lines.append(f"B = {res['batch']} ({res['steps']} steps), B = 1 ({res.get('one_full_steps', res['one_steps'])} "
                 f"steps, the whole manoeuvre; short run {res['one_steps']} steps), dt {res['dt_s']:g} s, "
                 f"best of {res['repeat']} (the timings of each ratio taken in turn in every round); "
                 f"machine: {m['nproc']} cores, {m['cpu']}, load average "
                 f"{m['load_average']}.")
    return "\n".join(lines) + "\n"
