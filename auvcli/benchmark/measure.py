"""Closed-loop throughput of the batch engine (vehicle-steps per second) against a per-vehicle loop.

Workload: the config's nominal sliding-mode design (``[design]``, at the ``[montecarlo]`` speed)
flying the ``[simulation]`` manoeuvre (course step, disturbance, rudder saturation) on the full
6-DOF model with RK4, for B random vehicles of the Monte Carlo draw (batched parameters, each
with its own ocean current): exactly the work of ``auvcli montecarlo``. A vehicle-step is one
RK4 step (4 derivative evaluations, controller, metrics) of one vehicle.

Measured in the same process:

- the engine at each batch size B with the ``numpy`` reference derivative and the ``numba``
  kernel (``threads`` kernel threads), best of ``repeat`` runs of ``steps`` steps, after a
  warm-up run (numba compile time excluded);
- the baseline: a plain per-vehicle Python loop, i.e. the engine called once per vehicle
  (B = 1) with the NumPy model, over ``loop_vehicles`` vehicles and the same steps, timed the
  same way as the batches: after a warm-up run, each vehicle's run is the best of ``repeat``
  runs (the loop time is the sum of those bests).

No timing is asserted anywhere (tests check correctness; this module only reports).
"""

from __future__ import annotations

import dataclasses
import os
import platform
import time
from collections.abc import Callable, Sequence
from typing import TYPE_CHECKING

import numpy as np

from auvcli.errors import UsageError
from auvcli.vehicle.plant import numba_available, numba_threads

if TYPE_CHECKING:
    from auvcli.simulate.engine import ScenarioBatch

DEFAULT_BATCHES = (1, 16, 256, 1024, 4096, 16384)
DEFAULT_STEPS = 40
TARGET_STEPS_PER_S = 1e6
TARGET_RATIO = 1000.0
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


def machine() -> dict:
    """The machine the numbers were measured on."""
    cpu = None
    try:
        with open("/proc/cpuinfo", encoding="utf-8") as fh:
            for line in fh:
                if line.startswith("model name"):
                    cpu = line.split(":", 1)[1].strip()
                    break
    except OSError:
        pass
    try:
        load = [round(x, 2) for x in os.getloadavg()]
    except OSError:  # pragma: no cover
        load = None
    out = {"nproc": os.cpu_count(), "cpu": cpu or platform.processor() or None, "load_average": load,
           "python": platform.python_version(), "numpy": np.__version__, "numba": None}
    if numba_available():
        import numba

        out["numba"] = numba.__version__
    return out


@dataclasses.dataclass(frozen=True)
class WorkloadSpec:
    """What the benchmark workload is built from (parsed from the config by the CLI).

    Attributes
    ----------
    params : VehicleParams
        The nominal vehicle.
    design : DesignSpec
        The nominal design.
    montecarlo : MonteCarloSection
        Speed and uncertainty of the random vehicles.
    manoeuvre : SimulationSection
        The manoeuvre (its dt is the benchmark's step).
    """

    params: object
    design: object
    montecarlo: object
    manoeuvre: object


@dataclasses.dataclass(frozen=True)
class Workload:
    """Everything needed to build a batch of B Monte Carlo runs."""

    spec: WorkloadSpec
    design: object
    samples: object
    manoeuvre: object

    def batch(self, B: int) -> ScenarioBatch:
        """Scenario batch of the first B samples (samples repeat when B exceeds the draw)."""
        from auvcli.simulate.pipeline import build_batch

        idx = np.arange(B) % len(self.samples)
        m = self.manoeuvre
        return build_batch(self.samples.params.select(idx), self.design.trim, self.design.law, "tanh",
                           index=np.zeros(B, int), course=m.course, disturbance=m.disturbance,
                           current_ned=self.samples.current_ned[idx], initial_heading=m.initial_heading,
                           labels=[f"vehicle {i}" for i in idx])


def workload(spec: WorkloadSpec, max_batch: int, seed: int = 1) -> Workload:
    """The benchmark workload (the one nominal design, ``max_batch`` random vehicles).

    Parameters
    ----------
    spec : WorkloadSpec
        Vehicle, design spec, Monte Carlo and simulation sections.
    max_batch : int
        Random vehicles to draw.
    seed : int
        Seed of the draw.
    """
    from auvcli.control.design_stage import design_at_speeds
    from auvcli.montecarlo.sampling import draw

    mc = spec.montecarlo
    des = design_at_speeds(spec.params, [mc.speed], spec.design)
    samples = draw(spec.params, mc, n=max_batch, seed=seed)
    return Workload(spec, des, samples, spec.manoeuvre)


def _time_run(batch, steps: int, dt: float, backend: str, model, repeat: int) -> float:
    from auvcli.simulate import simulate

    best = float("inf")
    for _ in range(repeat):
        t0 = time.perf_counter()
        simulate(batch, duration=steps * dt, dt=dt, backend=backend, model=model)
        best = min(best, time.perf_counter() - t0)
    return best


def run_bench(
    spec: WorkloadSpec, *, batches: Sequence[int] = DEFAULT_BATCHES, steps: int = DEFAULT_STEPS, repeat: int = 2,
    loop_vehicles: int = 4, threads: int | None = 1, backends: Sequence[str] | None = None,
    on_progress: Callable[[str], None] | None = None, ratios: bool = True,
) -> dict:
    """Measure the throughput; return a JSON-ready dict.

    Parameters
    ----------
    spec : WorkloadSpec
        What the workload is built from.
    batches : sequence of int
        Batch sizes B (each >= 1).
    steps : int
        RK4 steps per timed run.
    repeat : int
        Timed runs per (B, backend); the best counts.
    loop_vehicles : int
        Vehicles of the per-vehicle loop baseline.
    threads : int or None
        numba kernel threads.
    backends : sequence of str, optional
        Default: numpy, and numba when installed.
    on_progress : callable, optional
        Called with a short description before each measurement.
    ratios : bool
        Also measure the speed ratios (:func:`run_ratios`, B = max(4096, largest batch), short
        B = 1 runs of 10 x ``steps`` steps, best of max(3, ``repeat``)) when numba is installed;
        key ``ratios``.
    """
    from auvcli.vehicle.dynamics import compile_model

    bs = sorted({int(b) for b in batches})
    if not bs or bs[0] < 1 or bs[-1] > 1_000_000:
        raise UsageError(f"--batches: value {list(batches)} not allowed: batch sizes must be 1 .. 1000000")
    if steps < 1:
        raise UsageError(f"--steps: value {steps} not allowed: must be >= 1")
    names = list(backends) if backends is not None else ["numpy"] + (["numba"] if numba_available() else [])
    say = on_progress or (lambda s: None)
    wl = workload(spec, max(bs[-1], loop_vehicles))
    dt = float(wl.manoeuvre.dt)
    rows = []
    with numba_threads(threads) as nthreads:
        # per-vehicle loop baseline: the engine at B = 1 with the NumPy model, vehicle after vehicle
        say("per-vehicle loop")
        loop_batches = []
        b = wl.batch(loop_vehicles)
        for i in range(loop_vehicles):
            sel = [i]
            one = dataclasses.replace(
                b, params=b.params.select(sel), speed=b.speed[sel], x0=b.x0[sel], trim_state=b.trim_state[sel],
                u_trim=b.u_trim[sel], controller=_rows(b.controller, sel), course=_rows(b.course, sel),
                disturbance=_rows(b.disturbance, sel),
                current_ned=None if b.current_ned is None else b.current_ned[sel], labels=(b.labels[i],))
            loop_batches.append((one, compile_model(one.params)))
        _time_run(loop_batches[0][0], 2, dt, "numpy", loop_batches[0][1], 1)  # warm-up, as for the batches
        t_loop = 0.0
        for one, m in loop_batches:  # best of `repeat` per vehicle: the same timing rule as the batches
            t_loop += _time_run(one, steps, dt, "numpy", m, repeat)
        loop_rate = loop_vehicles * steps / t_loop
        for B in bs:
            batch = wl.batch(B)
            model = compile_model(batch.params)
            row = {"batch": B}
            for name in names:
                say(f"B = {B}, {name}")
                _time_run(batch, 2, dt, name, model, 1)  # warm-up (numba compile, caches)
                t = _time_run(batch, steps, dt, name, model, repeat)
                row[f"{name}_steps_per_s"] = B * steps / t
                row[f"{name}_s_per_step"] = t / steps
            rows.append(row)
    best = max(((r[f"{n}_steps_per_s"], r["batch"], n) for r in rows for n in names), key=lambda x: x[0])
    ratio = best[0] / loop_rate
    extra = {}
    if ratios and numba_available():
        extra["ratios"] = run_ratios(spec, batch=max(4096, bs[-1]), steps=steps, repeat=max(3, repeat),
                                     one_steps=10 * steps, loop_vehicles=loop_vehicles, on_progress=on_progress)
    return {
        "machine": machine(),
        "workload": "nominal tanh design, [simulation] manoeuvre, Monte Carlo vehicles (batched params, currents), "
                    "6-DOF RK4",
        "dt_s": dt,
        "steps": steps,
        "repeat": repeat,
        "threads": nthreads,
        "backends": names,
        "loop": {"vehicles": loop_vehicles, "backend": "numpy", "steps_per_s": loop_rate, "repeat": repeat},
        "batches": rows,
        "best_steps_per_s": best[0],
        "best_batch": best[1],
        "best_backend": best[2],
        "ratio_vs_loop": ratio,
        "targets": {"steps_per_s": TARGET_STEPS_PER_S, "ratio_vs_loop": TARGET_RATIO,
                    "met": bool(best[0] >= TARGET_STEPS_PER_S and ratio >= TARGET_RATIO)},
        **extra,
    }


def _best(fn: Callable[[], object], repeat: int) -> float:
    """Best of ``repeat`` wall times of ``fn()`` after one untimed warm-up call."""
    return _best_interleaved({"f": fn}, repeat)["f"]


def _best_interleaved(fns: dict[str, Callable[[], object]], repeat: int) -> dict[str, float]:
    """Best of ``repeat`` wall times of each function, the functions timed in turn in every round.

    One untimed warm-up call each, then ``repeat`` rounds in which every function is timed once,
    in the given order. A slow spell of a shared machine then hits a measurement and its
    baseline alike (both are timed in the same rounds), instead of all the repeats of one of them.

    Parameters
    ----------
    fns : dict of str -> callable
        The measurements, by name.
    repeat : int
        Rounds (>= 1).

    Returns
    -------
    dict of str -> float
        Best wall time of each, s.
    """
    for fn in fns.values():
        fn()
    best = dict.fromkeys(fns, float("inf"))
    for _ in range(max(1, int(repeat))):
        for name, fn in fns.items():
            t0 = time.perf_counter()
            fn()
            best[name] = min(best[name], time.perf_counter() - t0)
    return best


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
    from auvcli.simulate.compiled import run_compiled
    from auvcli.simulate.engine import closed_loop
    from auvcli.simulate.loop import run
    from auvcli.vehicle.dynamics import compile_model
    from auvcli.vehicle.dynamics_numba import CompiledDerivative

    say = on_progress or (lambda s: None)
    wl = workload(spec, max(batch, loop_vehicles))
    dt = float(wl.manoeuvre.dt)
    full_steps = max(1, int(round(float(wl.manoeuvre.duration) / dt)))
    t: dict = {}

    def loop_of(B: int, backend: str, sel=None):
        b = wl.batch(B)
        if sel is not None:
            b = dataclasses.replace(
                b, params=b.params.select(sel), speed=b.speed[sel], x0=b.x0[sel], trim_state=b.trim_state[sel],
                u_trim=b.u_trim[sel], controller=_rows(b.controller, sel), course=_rows(b.course, sel),
                disturbance=_rows(b.disturbance, sel),
                current_ned=None if b.current_ned is None else b.current_ned[sel], labels=(b.labels[sel[0]],))
        return closed_loop(b, model=compile_model(b.params), backend=backend)

    with numba_threads(1):
        cl, x0 = loop_of(1, "numba")
        cln, x0n = loop_of(1, "numpy")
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
        say(f"B = {batch}: compiled loop on 1 and 2 threads, kernel-only ceiling")
        clb, xb = loop_of(batch, "numba")
        kern = CompiledDerivative(clb.plant.model)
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

        loops = [loop_of(loop_vehicles, "numpy", [i]) for i in range(loop_vehicles)]
        tt = _best_interleaved({
            "per_vehicle_numpy_loop": per_vehicle,
            "batch_compiled_2_threads_again": lambda: run_compiled(clb, xb, dt=dt, n_steps=steps, threads=2),
            "batch_compiled_1_thread_again": lambda: run_compiled(clb, xb, dt=dt, n_steps=steps, threads=1),
        }, repeat)
        t.update(tt)
    batch_rate = batch * steps / t["batch_compiled_1_thread"]
    best_batch = min(t["batch_compiled_1_thread"], t["batch_compiled_2_threads_again"])
    loop_rate = loop_vehicles * steps / t["per_vehicle_numpy_loop"]
    ratios = {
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
    return {"machine": machine(), "batch": batch, "steps": steps, "one_steps": one_steps,
            "one_full_steps": full_steps, "repeat": repeat, "dt_s": dt, "loop_vehicles": loop_vehicles,
            "times_s": t, "batch_steps_per_s": batch_rate, "ratios": ratios, "targets": dict(RATIO_TARGETS),
            "met": {k: bool(ratios[k] >= v) for k, v in RATIO_TARGETS.items()}}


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


def _rows(obj, sel):
    """Rows ``sel`` of every array field of a batch dataclass (controller, course, disturbance)."""
    changes = {f.name: getattr(obj, f.name)[sel] for f in dataclasses.fields(obj)
               if isinstance(getattr(obj, f.name), np.ndarray) and np.ndim(getattr(obj, f.name)) >= 1}
    return dataclasses.replace(obj, **changes)


def markdown(res: dict) -> str:
    """The result as a markdown table (plus the machine line)."""
    m = res["machine"]
    names = res["backends"]
    head = "| batch B | " + " | ".join(f"{n} vehicle-steps/s" for n in names) + " | best / per-vehicle loop |"
    sep = "|---:|" + "---:|" * len(names) + "---:|"
    lines = [head, sep]
    loop = res["loop"]["steps_per_s"]
    for r in res["batches"]:
        rates = [r[f"{n}_steps_per_s"] for n in names]
        lines.append(f"| {r['batch']} | " + " | ".join(f"{v:.3g}" for v in rates) + f" | {max(rates) / loop:.0f}x |")
    lines.append("")
    lines.append(f"Per-vehicle Python loop (engine at B = 1, NumPy model, {res['loop']['vehicles']} vehicles, best of "
                 f"{res['loop'].get('repeat', res['repeat'])} per vehicle): "
                 f"{loop:.3g} vehicle-steps/s. Best: {res['best_steps_per_s']:.3g} vehicle-steps/s "
                 f"({res['best_backend']}, B = {res['best_batch']}), {res['ratio_vs_loop']:.0f}x the loop "
                 f"(this table: --batches, --steps, --repeat as given; the ratios below have their own sizes).")
    lines.append("")
    lines.append(f"Machine: {m['nproc']} cores, {m['cpu']}, load average {m['load_average']}; Python {m['python']}, "
                 f"NumPy {m['numpy']}, numba {m['numba']} ({res['threads']} kernel thread(s)); {res['steps']} RK4 "
                 f"steps of {res['dt_s']:g} s per run, best of {res['repeat']}.")
    if "ratios" in res:
        lines += ["", "Speed ratios of the compiled closed loop (each against a baseline timed the same way in this "
                  "run; B = max(4096, largest batch), best of max(3, --repeat)):", "",
                  ratios_markdown(res["ratios"]).rstrip("\n")]
    return "\n".join(lines) + "\n"
