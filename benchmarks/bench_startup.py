"""Benchmark (not a test): whole-command start-up against the floor each command needs (issue 26, item 1).

``auvcli simulate --speed 0.75 --json``, ``trim --speed 0.75``, ``design --speed 0.75`` and ``check --quick`` in
fresh processes, each against its floor (python + NumPy + numba + one cached njit call for
``simulate``; see :mod:`auvcli.benchmark.startup`), timed in turn, median of ``--repeat`` rounds.
Prints the CPU ratios and the target (<= 1.2x). Also ``auvcli bench --startup``.

    python benchmarks/bench_startup.py [--repeat 5] [--json]
"""

from __future__ import annotations

import argparse
import json
import sys

from auvcli.benchmark.startup import run_startup, startup_markdown


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--repeat", type=int, default=5)
    ap.add_argument("--json", action="store_true")
    a = ap.parse_args()
    res = run_startup(repeat=a.repeat, on_progress=lambda s: print(s, file=sys.stderr))
    print(json.dumps(res, indent=2) if a.json else startup_markdown(res), end="" if not a.json else "\n")


if __name__ == "__main__":
    main()
