"""Benchmark (not a test): wall time of ``auvcli reproduce-paper`` as a user runs it.

Each repeat is a fresh process (``python -m auvcli reproduce-paper --out <tmp>``), so the
time includes interpreter start-up and imports. Target (issue 4): within 5 s on the 2-core
machine. Prints every repeat, the best and the median, and the machine load before the
runs (the machine is shared; a busy machine inflates the numbers). Nothing is asserted.

    python benchmarks/bench_reproduce.py [--repeat 5] [--config configs/paper.toml]
"""

from __future__ import annotations

import argparse
import os
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path


def run_once(out: Path, config: str | None) -> tuple[float, float, int]:
    cmd = [sys.executable, "-m", "auvcli", "reproduce-paper", "--out", str(out)]
    if config:
        cmd += ["--config", config]
    t0 = time.perf_counter()
    r0 = os.times()
    proc = subprocess.run(cmd, capture_output=True, text=True)
    wall = time.perf_counter() - t0
    r1 = os.times()
    cpu = (r1.children_user - r0.children_user) + (r1.children_system - r0.children_system)
    if proc.returncode not in (0, 1):
        sys.stderr.write(proc.stderr)
    return wall, cpu, proc.returncode


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--repeat", type=int, default=5)
    ap.add_argument("--config", default=None)
    a = ap.parse_args()
    load = os.getloadavg()[0] if hasattr(os, "getloadavg") else float("nan")
    print(f"load average (1 min) before: {load:.2f} on {os.cpu_count()} cores")
    walls, cpus = [], []
    with tempfile.TemporaryDirectory() as d:
        out = Path(d) / "paper"
        run_once(out, a.config)  # warm-up: numba cache, page cache
        for i in range(a.repeat):
            wall, cpu, rc = run_once(out, a.config)
            walls.append(wall)
            cpus.append(cpu)
            print(f"run {i + 1}: wall {wall:.2f} s, cpu {cpu:.2f} s, exit {rc}")
    print(f"reproduce-paper wall time: best {min(walls):.2f} s, median {statistics.median(walls):.2f} s "
          f"(target 5 s); CPU (parent + figure jobs) median {statistics.median(cpus):.2f} s")


if __name__ == "__main__":
    main()
