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
    from auvcli.simulate.loop import ClosedLoop
    from auvcli.vehicle.params import VehicleParams

DEFAULT_BATCHES = (1, 16, 256, 1024, 4096, 16384)
DEFAULT_STEPS = 40
TARGET_STEPS_PER_S = 1e6
TARGET_RATIO = 1000.0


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

    def vehicles(self, B: int) -> np.ndarray:
        """Sample index of the first B runs (samples repeat when B exceeds the draw)."""
        return np.arange(B) % len(self.samples)

    def params(self, idx: np.ndarray) -> VehicleParams:
        """Vehicle parameters of the runs ``idx`` (sample indices)."""
        return self.samples.params.select(idx)

    def loop(self, idx: np.ndarray, backend: str, model=None) -> tuple[ClosedLoop, np.ndarray]:
        """The yaw loop (tanh law, nominal design) of the runs ``idx`` (sample indices) on ``backend``."""
        from auvcli.simulate.build import RUDDER
        from auvcli.simulate.scenario import course_batch, disturbance_batch
        from auvcli.simulate.setup import LoopSetup
        from auvcli.simulate.yaw import law_rows, yaw_loop

        B = len(idx)
        m = self.manoeuvre
        cur = self.samples.current_ned[idx]
        setup = LoopSetup(switching="tanh", current_ned=cur if np.any(cur) else None, fin_slots=(RUDDER,),
                          initial_heading=float(m.initial_heading), initial_depth=None, backend=backend,
                          disturbance=disturbance_batch([m.disturbance] * B))
        zero = np.zeros(B, int)
        return yaw_loop(self.params(idx), self.design.trim.select(zero), law_rows(self.design.law, zero),
                        course=course_batch([m.course] * B, np.full(B, float(m.initial_heading))), setup=setup,
                        model=model, labels=[f"vehicle {i}" for i in idx])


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


def _time_run(wl: Workload, idx: np.ndarray, steps: int, dt: float, backend: str, model, repeat: int) -> float:
    """Best of ``repeat`` wall times of building and flying the runs ``idx`` for ``steps`` steps."""
    from auvcli.simulate.yaw import yaw_result

    best = float("inf")
    for _ in range(repeat):
        t0 = time.perf_counter()
        loop, x0 = wl.loop(idx, backend, model)
        yaw_result(loop, x0, dt=dt, duration=steps * dt, speed=np.zeros(len(idx)))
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
        Also measure the speed ratios (:func:`auvcli.benchmark.ratios.run_ratios`, B = max(4096, largest batch), short
        B = 1 runs of 10 x ``steps`` steps, best of max(3, ``repeat``)) when numba is installed;
        key ``ratios``.
    """
    from auvcli.vehicle.models import compile_model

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
        for i in wl.vehicles(loop_vehicles):
            one = np.array([i])
            loop_batches.append((one, compile_model(wl.params(one))))
        _time_run(wl, loop_batches[0][0], 2, dt, "numpy", loop_batches[0][1], 1)  # warm-up, as for the batches
        t_loop = 0.0
        for one, m in loop_batches:  # best of `repeat` per vehicle: the same timing rule as the batches
            t_loop += _time_run(wl, one, steps, dt, "numpy", m, repeat)
        loop_rate = loop_vehicles * steps / t_loop
        for B in bs:
            idx = wl.vehicles(B)
            model = compile_model(wl.params(idx))
            row = {"batch": B}
            for name in names:
                say(f"B = {B}, {name}")
                _time_run(wl, idx, 2, dt, name, model, 1)  # warm-up (numba compile, caches)
                t = _time_run(wl, idx, steps, dt, name, model, repeat)
                row[f"{name}_steps_per_s"] = B * steps / t
                row[f"{name}_s_per_step"] = t / steps
            rows.append(row)
    best = max(((r[f"{n}_steps_per_s"], r["batch"], n) for r in rows for n in names), key=lambda x: x[0])
    ratio = best[0] / loop_rate
    extra = {}
    if ratios and numba_available():
        from auvcli.benchmark.ratios import run_ratios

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
        from auvcli.benchmark.ratios import ratios_markdown

        lines += ["", "Speed ratios of the compiled closed loop (each against a baseline timed the same way in this "
                  "run; B = max(4096, largest batch), best of max(3, --repeat)):", "",
                  ratios_markdown(res["ratios"]).rstrip("\n")]
    return "\n".join(lines) + "\n"
