"""Compiled closed loop, vehicle-steps/s per thread: this tree against a baseline checkout, in turn.

Usage::

    python benchmarks/bench_simd_loop.py --baseline /path/to/base [--batch 1 8 256 4096] [--steps 100] [--pairs 5]

The loop's plant stage by the SoA kernel (this tree) cannot be switched back inside one process, so the
baseline is a checkout of the code before it (e.g. ``git archive BASE | tar -x -C /tmp/base``), flown in
child processes alternating with this tree's (``PYTHONPATH`` = the checkout, its own ``NUMBA_CACHE_DIR``),
one warm-up (compile) each, then ``--pairs`` pairs; each child times ``--repeat`` runs of ``--steps`` steps
of the first ``--batch`` runs of the default Monte Carlo workload on one thread (median of the process CPU
time: on a loaded machine the other processes' load does not count), for each batch size given. Prints the
medians, the median of the pair ratios and the largest relative difference of the final states and the
metrics of a full-length run (the equality vs the baseline). Not a test: nothing here asserts a speed.
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path


def _child(batch: int, steps: int, repeat: int, out: str) -> None:
    import numpy as np

    from auvcli.benchmark.measure import WorkloadSpec, workload
    from auvcli.benchmark.ratios import _loop_of
    from auvcli.config.scenario import load_config
    from auvcli.simulate.compiled import run_compiled

    cfg = load_config(None)
    wl = workload(WorkloadSpec(cfg.vehicle.load(), cfg.section("design").spec(), cfg.section("montecarlo"),
                               cfg.section("simulation")), batch)
    dt = float(wl.manoeuvre.dt)
    cl, x0 = _loop_of(wl, batch, "numba")
    run_compiled(cl, x0, dt=dt, n_steps=steps, threads=1)
    ts = []
    for _ in range(repeat):
        t0 = time.process_time()
        run_compiled(cl, x0, dt=dt, n_steps=steps, threads=1)
        ts.append(time.process_time() - t0)
    res = run_compiled(cl, x0, dt=dt, n_steps=int(round(float(wl.manoeuvre.duration) / dt)), threads=1)
    arrs = {"x": res.x, **{f"{o}.{k}": np.asarray(v, float) for o, d in res.outputs.items() for k, v in d.items()
                           if np.asarray(v).dtype.kind in "fib"}}
    np.savez(out, **arrs)
    print(json.dumps({"vsps": batch * steps / float(np.median(ts))}))


def _fly(tree: Path, args: argparse.Namespace, batch: int, out: str, cache: str) -> float:
    env = dict(os.environ, NUMBA_CACHE_DIR=cache, PYTHONPATH=str(tree))
    cmd = [sys.executable, __file__, "--child", out, "--batch", str(batch), "--steps", str(args.steps),
           "--repeat", str(args.repeat)]
    res = subprocess.run(cmd, env=env, capture_output=True, text=True, check=True, cwd=tempfile.gettempdir())
    return float(json.loads(res.stdout.strip().splitlines()[-1])["vsps"])


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--baseline", type=Path, default=None)
    ap.add_argument("--batch", type=int, nargs="+", default=[256])
    ap.add_argument("--steps", type=int, default=100)
    ap.add_argument("--repeat", type=int, default=5)
    ap.add_argument("--pairs", type=int, default=5)
    ap.add_argument("--child", default=None)
    a = ap.parse_args(argv)
    if a.child:
        _child(a.batch[0], a.steps, a.repeat, a.child)
        return 0
    if a.baseline is None:
        ap.error("--baseline PATH (a checkout of the code to compare with) is required")
    for batch in a.batch:
        _compare(a, batch)
    return 0


def _compare(a: argparse.Namespace, batch: int) -> None:
    """Time the two trees at ``batch`` vehicles in turn and print the table, the ratio and the difference."""
    import numpy as np

    with tempfile.TemporaryDirectory() as tmp:
        files = {k: str(Path(tmp) / f"{k}.npz") for k in ("base", "this")}
        trees = {"base": a.baseline.resolve(), "this": Path(__file__).resolve().parents[1]}
        caches = {k: str(Path(tmp) / f"cache_{k}") for k in trees}
        for k in trees:  # warm-up: compile each tree's loop into its own cache
            _fly(trees[k], a, batch, files[k], caches[k])
        v: dict[str, list[float]] = {k: [] for k in trees}
        for _ in range(a.pairs):
            for k in trees:
                v[k].append(_fly(trees[k], a, batch, files[k], caches[k]))
        base, this = np.load(files["base"]), np.load(files["this"])
        err = 0.0
        for k in base.files:
            x, y = this[k], base[k]
            fin = np.isfinite(y)
            if fin.any():
                err = max(err, float(np.max(np.abs(x[fin] - y[fin]) / np.maximum(np.abs(y[fin]), 1e-300))))
    ratio = float(np.median(np.array(v["this"]) / np.array(v["base"])))
    print(f"# Compiled loop, B = {batch}, {a.steps} steps, 1 thread; {a.pairs} pairs of child processes")
    print("| tree | vehicle-steps/s (median) |")
    print("|---|---|")
    for k in trees:
        print(f"| {k} ({trees[k]}) | {float(np.median(v[k])):.3g} |")
    print(f"\nthis / base (median of pair ratios): {ratio:.2f} (target >= 2)")
    print(f"largest relative difference of final states and metrics (full run): {err:.2g} (target <= 1e-12)\n")


if __name__ == "__main__":
    raise SystemExit(main())
