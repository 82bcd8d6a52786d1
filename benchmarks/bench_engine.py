"""Closed-loop engine throughput as a markdown table (the same measurement as ``auvcli bench``).

Usage::

    python benchmarks/bench_engine.py [--batches 1,16,256,1024,4096,16384] [--steps 40] [--threads 1]
                                      [--out benchmarks/bench_engine.md]

Writes the table (vehicle-steps per second of the NumPy and numba backends per batch size, the
per-vehicle Python loop measured in the same run, the ratio, the machine) to stdout and, with
``--out``, to a file. Not a test: nothing here asserts a speed.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--batches", default="1,16,256,1024,4096,16384")
    ap.add_argument("--steps", type=int, default=40)
    ap.add_argument("--repeat", type=int, default=2)
    ap.add_argument("--loop-vehicles", type=int, default=4)
    ap.add_argument("--threads", type=int, default=1)
    ap.add_argument("--config", type=Path, default=None)
    ap.add_argument("--out", type=Path, default=None)
    a = ap.parse_args(argv)

    from auvcli.benchmark.measure import WorkloadSpec, markdown, run_bench
    from auvcli.config.scenario import load_config
    from auvcli.output.atomic import write_text_atomic

    cfg = load_config(a.config)
    work = WorkloadSpec(cfg.vehicle.load(), cfg.section("design").spec(), cfg.section("montecarlo"),
                        cfg.section("simulation"))
    res = run_bench(work, batches=[int(x) for x in a.batches.split(",")], steps=a.steps,
                    repeat=a.repeat, loop_vehicles=a.loop_vehicles, threads=a.threads,
                    on_progress=lambda s: print(f"bench: {s}", file=sys.stderr))
    text = "## Batch engine throughput (closed-loop 6-DOF RK4)\n\n" + markdown(res)
    sys.stdout.write(text)
    if a.out is not None:
        write_text_atomic(a.out, text)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
