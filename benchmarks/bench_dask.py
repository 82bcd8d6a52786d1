"""Benchmark (not a test): Monte Carlo in-process vs on a Dask LocalCluster; per-chunk overhead; projection.

    python benchmarks/bench_dask.py [--samples 100000] [--workers 2] [--chunk-size 1024]
                                    [--duration-s 200] [--repeat 3]

Measures, on this machine:

1. ``T1``: wall time of ``--samples`` samples in-process (one core), after a warm-up run (JIT).
2. ``TN``: the same samples on a ``LocalCluster`` of ``--workers`` single-threaded processes
   (cluster started and its workers warmed up before timing; start-up time printed apart).
   Scaling efficiency ``E = T1 / (N * TN)``. The results are checked byte-identical.
3. Per-chunk overhead: (a) Dask round trip of an empty chunk (``run_chunks`` of a no-op over
   200 chunks on the cluster, per chunk); (b) the fixed cost of a Monte Carlo chunk in-process
   (draw, model compile, trim check, engine set-up) from the best-of-``--repeat`` times of
   chunks of 1 and 33 samples: ``T(k) = f + k s``.
4. A projection of samples per hour on N workers, with its assumptions printed.

The load average is printed before and after: on a shared machine the efficiency measured
with N processes on fewer free cores is a lower bound.
"""

from __future__ import annotations

import argparse
import dataclasses
import hashlib
import logging
import os
import time

from auvcli.config.scenario import load_config
from auvcli.config.sections.design import design_spec
from auvcli.distributed import Executor, run_chunks
from auvcli.montecarlo.chunks import make_plan, run_chunk, run_montecarlo_chunked


def _digest(result) -> str:
    return hashlib.sha256(result.to_pandas().to_csv().encode()).hexdigest()[:16]


def _noop(chunk, shared):
    return chunk


def _best(fn, repeat: int) -> float:
    best = float("inf")
    for _ in range(repeat):
        t0 = time.perf_counter()
        fn()
        best = min(best, time.perf_counter() - t0)
    return best


def main() -> None:
    import distributed

    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--samples", type=int, default=100_000)
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--chunk-size", type=int, default=1024)
    ap.add_argument("--duration-s", type=float, default=None, help="Manoeuvre length (default: the config's).")
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--config", default=None)
    a = ap.parse_args()
    print(f"load average before: {' '.join(f'{x:.2f}' for x in os.getloadavg())}   cpus: {os.cpu_count()}")
    cfg = load_config(a.config)
    man = cfg.section("simulation")
    if a.duration_s is not None:
        man = dataclasses.replace(man, duration=float(a.duration_s))
    steps = man.duration / man.dt
    spec = dataclasses.replace(cfg.section("montecarlo"), samples=a.samples)
    print(f"manoeuvre {man.duration:g} s at dt {man.dt:g} s ({steps:.0f} steps), {a.samples} samples x 3 laws, "
          f"chunk size {a.chunk_size}")

    # warm-up (JIT, caches), then in-process
    run_montecarlo_chunked(cfg.vehicle.load(), design_spec(cfg), dataclasses.replace(spec, samples=8), man)
    t0 = time.perf_counter()
    ref = run_montecarlo_chunked(cfg.vehicle.load(), design_spec(cfg), spec, man,
                                 executor=Executor(a.chunk_size))
    t1 = time.perf_counter() - t0
    print(f"in-process: {t1:.1f} s  ({1e3 * t1 / a.samples:.2f} ms/sample)")

    # fixed and per-sample cost of a chunk, in-process
    plan = make_plan(cfg.vehicle.load(), design_spec(cfg), dataclasses.replace(spec, samples=33), man)
    k = 33
    tk1 = _best(lambda: run_chunk((0, 1), plan), a.repeat)
    tkk = _best(lambda: run_chunk((0, k), plan), a.repeat)
    s = (tkk - tk1) / (k - 1)
    f = tk1 - s
    print(f"chunk cost in-process: fixed f = {1e3 * f:.1f} ms, per sample s = {1e3 * s:.2f} ms "
          f"(chunks of 1 and {k}, best of {a.repeat})")

    t0 = time.perf_counter()
    cluster = distributed.LocalCluster(n_workers=a.workers, threads_per_worker=1, processes=True,
                                       dashboard_address="127.0.0.1:0", silence_logs=logging.ERROR)
    client = distributed.Client(cluster, set_as_default=False)
    client.wait_for_workers(a.workers)
    t_start = time.perf_counter() - t0
    try:
        t0 = time.perf_counter()
        run_montecarlo_chunked(cfg.vehicle.load(), design_spec(cfg), dataclasses.replace(spec, samples=4 * a.workers),
                               man, executor=Executor(4, client=client))
        t_warm = time.perf_counter() - t0
        print(f"cluster of {a.workers}: start {t_start:.1f} s, worker warm-up run {t_warm:.1f} s")
        t0 = time.perf_counter()
        got = run_montecarlo_chunked(cfg.vehicle.load(), design_spec(cfg), spec, man,
                                     executor=Executor(a.chunk_size, client=client))
        tn = time.perf_counter() - t0
        same = _digest(got) == _digest(ref)
        eff = t1 / (a.workers * tn)
        print(f"{a.workers} workers: {tn:.1f} s  speed-up {t1 / tn:.2f}, efficiency {100 * eff:.0f} %, "
              f"results identical: {same}")
        n_noop = 201
        t_one = _best(lambda: list(run_chunks(_noop, [0], client=client)), a.repeat)
        t_many = _best(lambda: list(run_chunks(_noop, list(range(n_noop)), client=client)), a.repeat)
        d = max(t_many - t_one, 0.0) / (n_noop - 1)
        d_local = _best(lambda: list(run_chunks(_noop, list(range(n_noop)))), a.repeat) / n_noop
        print(f"Dask overhead: per call (version probe, scatter, first round trip) {1e3 * t_one:.0f} ms; "
              f"per extra chunk (empty chunk, (T({n_noop}) - T(1)) / {n_noop - 1}) {1e3 * d:.2f} ms "
              f"(in-process loop: {1e6 * d_local:.1f} us)")
    finally:
        client.close()
        cluster.close()

    print(f"load average after: {' '.join(f'{x:.2f}' for x in os.getloadavg())}")
    K = a.chunk_size
    per_sample = s + (f + d) / K
    full = cfg.section("simulation")
    scale = (full.duration / full.dt) / steps
    e = min(eff, 1.0)
    print("\nprojection (samples per hour on N workers = 3600 * N * E / (s + (f + d) / K)):")
    print(f"  s = {1e3 * s:.2f} ms/sample ({steps:.0f} steps), f = {1e3 * f:.1f} ms/chunk, d = {1e3 * d:.2f} ms/chunk, "
          f"K = {K}, E = {100 * e:.0f} % (measured at {a.workers} workers, capped at 100 %)")
    print(f"  samples/h at this manoeuvre | for the config's {full.duration:g} s / {full.dt:g} s manoeuvre "
          f"(x {1 / scale:.3g}); E as measured ({100 * e:.0f} %) and E = 100 % (dedicated cores)")
    for n in (1, 2, 8, 32, 128):
        en = 1.0 if n == 1 else e
        rate = 3600.0 * n * en / per_sample
        ideal = 3600.0 * n / per_sample
        print(f"  N = {n:>4}: {rate:10.3g} | {rate / scale:10.3g}     ideal: {ideal:10.3g} | {ideal / scale:10.3g}")
    print("  assumptions: each worker has a core of its own as fast as this one was during the run (s, f "
          "measured here, under the load above); the efficiency measured at the benchmark's worker count "
          "holds at N (chunks are independent; a Dask scheduler handles thousands of tasks/s, far more than "
          "N / chunk time here); cost is linear in manoeuvre steps; cluster start-up, the client-side "
          "reduction (O(n) concatenation) and writing the report (3n CSV rows) are not included.")


if __name__ == "__main__":
    main()
