"""Benchmark (not a test): the first run after install with and without the deep frame data stack.

Times ``auvcli simulate --speed 0.75 --json`` in fresh processes, each with an empty
``NUMBA_CACHE_DIR`` (so every run compiles what the command needs), in pairs timed in turn:

- ``deep``: the program as shipped (:func:`auvcli._stack.with_deep_stack` around the command and
  around every compile of a ``cached_njit`` function);
- ``shallow``: the same program with ``auvcli._stack.DEEP = False`` set before the CLI loads (CPython
  then maps and unmaps a 16 KiB frame chunk each time numba's recursion crosses a chunk boundary).

Prints the median wall, user and system CPU of each, and the ratios shallow / deep (median of the
pairs' ratios). Nothing is asserted; the machine is shared, so the load average is printed too.

    python benchmarks/bench_deep_stack.py [--repeat 3] [--json]
"""

from __future__ import annotations

import argparse
import json
import os
import resource
import shutil
import statistics
import subprocess
import sys
import tempfile
import time

PROGRAM = ("import sys\n"
           "import auvcli._stack as s\n"
           "s.DEEP = sys.argv.pop(1) == 'deep'\n"
           "from auvcli.cli import main\n"
           "sys.argv[0] = 'auvcli'\n"
           "sys.exit(main())\n")
COMMAND = ["simulate", "--speed", "0.75", "--json"]


def first_run(mode: str) -> dict:
    """Wall, user and system seconds of one first run (empty numba cache) in mode ``deep`` or ``shallow``."""
    cache = tempfile.mkdtemp(prefix="auvcli-bench-nbcache-")
    try:
        env = dict(os.environ, NUMBA_CACHE_DIR=cache)
        r0 = resource.getrusage(resource.RUSAGE_CHILDREN)
        t0 = time.perf_counter()
        proc = subprocess.run([sys.executable, "-c", PROGRAM, mode, *COMMAND], capture_output=True, text=True,
                              env=env, cwd=cache)
        wall = time.perf_counter() - t0
        r1 = resource.getrusage(resource.RUSAGE_CHILDREN)
    finally:
        shutil.rmtree(cache, ignore_errors=True)
    if proc.returncode != 0:
        raise SystemExit(f"{mode}: exit {proc.returncode}: {proc.stderr.strip()[-500:]}")
    return {"wall_s": wall, "user_s": r1.ru_utime - r0.ru_utime, "sys_s": r1.ru_stime - r0.ru_stime}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--repeat", type=int, default=3, help="pairs (each pair: one shallow, one deep run)")
    ap.add_argument("--json", action="store_true")
    args = ap.parse_args()
    runs: dict[str, list[dict]] = {"shallow": [], "deep": []}
    for _ in range(max(1, args.repeat)):
        for mode in runs:
            runs[mode].append(first_run(mode))
    med = {m: {k: statistics.median(r[k] for r in rs) for k in rs[0]} for m, rs in runs.items()}
    cpu = {m: [r["user_s"] + r["sys_s"] for r in rs] for m, rs in runs.items()}
    ratios = {
        "wall_shallow_over_deep": statistics.median(a["wall_s"] / b["wall_s"]
                                                    for a, b in zip(runs["shallow"], runs["deep"], strict=True)),
        "cpu_shallow_over_deep": statistics.median(a / b for a, b in zip(cpu["shallow"], cpu["deep"], strict=True)),
    }
    out = {"command": "auvcli " + " ".join(COMMAND), "pairs": len(runs["deep"]), "median": med, "ratios": ratios,
           "load_average": list(os.getloadavg())}
    if args.json:
        print(json.dumps(out, indent=2))
        return
    print(f"first run of `{out['command']}` (empty NUMBA_CACHE_DIR), median of {out['pairs']} pairs timed in turn")
    for m, v in med.items():
        print(f"  {m:>7}: wall {v['wall_s']:.2f} s, user {v['user_s']:.2f} s, sys {v['sys_s']:.2f} s")
    print(f"  shallow / deep: wall {ratios['wall_shallow_over_deep']:.2f}x, "
          f"CPU {ratios['cpu_shallow_over_deep']:.2f}x")
    print(f"  load average {', '.join(f'{x:.2f}' for x in out['load_average'])}")


if __name__ == "__main__":
    main()
