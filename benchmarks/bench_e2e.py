"""Benchmark (not a test): end-to-end commands against importing their dependencies (issue 13).

In one run, best of ``--repeat`` fresh processes each (after one warm-up of each, so numba's
disk cache and the page cache are warm):

- baseline: ``python -c "import numpy, scipy.optimize, matplotlib.pyplot, control, pandas, numba"``
  (matplotlib with the Agg backend, as auvcli draws);
- ``auvcli reproduce-paper --out <tmp>``: target <= 1.5x the baseline;
- ``auvcli sweep --speeds 0.5:2.0 --out <tmp>``: target <= 2x the baseline.

Prints each best time, the ratios, the targets and the load average (the machine is shared;
a busy machine inflates every number, the ratios less so). Nothing is asserted.

``--against DIR`` also times the same commands from another checkout (``PYTHONPATH=DIR``,
e.g. the code before a change), round by round with this one (baseline, this, other, ...),
so both ratios see the same load. ``--cold`` adds one run of each command with an empty
``NUMBA_CACHE_DIR`` (what the first run after installing pays for compiling).

    python benchmarks/bench_e2e.py [--repeat 5] [--only reproduce|sweep] [--against DIR] [--cold]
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

IMPORTS = ("import numpy, scipy.optimize, matplotlib; matplotlib.use('Agg'); "
           "import matplotlib.pyplot, control, pandas, numba")
TARGETS = {"reproduce-paper": 1.5, "sweep": 2.0}


def _once(cmd: list[str], env: dict) -> tuple[float, int, str]:
    t0 = time.perf_counter()
    proc = subprocess.run(cmd, capture_output=True, text=True, env=env)
    return time.perf_counter() - t0, proc.returncode, proc.stderr


def best(cmd: list[str], repeat: int, env: dict) -> float:
    """Best wall time of ``repeat`` runs of ``cmd`` after one warm-up run."""
    _, rc, err = _once(cmd, env)
    if rc not in (0, 1):
        sys.stderr.write(f"{' '.join(cmd)}: exit {rc}\n{err}")
    return min(_once(cmd, env)[0] for _ in range(repeat))


def interleaved(cmds: dict[str, tuple[list[str], dict]], repeat: int) -> dict[str, float]:
    """Best wall time of each command over ``repeat`` rounds (one run of each per round) after a warm-up round."""
    for cmd, env in cmds.values():
        _, rc, err = _once(cmd, env)
        if rc not in (0, 1):
            sys.stderr.write(f"{' '.join(cmd)}: exit {rc}\n{err}")
    times: dict[str, list[float]] = {k: [] for k in cmds}
    for _ in range(repeat):
        for k, (cmd, env) in cmds.items():
            times[k].append(_once(cmd, env)[0])
    return {k: min(v) for k, v in times.items()}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--repeat", type=int, default=5)
    ap.add_argument("--only", choices=("reproduce", "sweep"), default=None)
    ap.add_argument("--against", default=None, help="another checkout to time the same way (PYTHONPATH)")
    ap.add_argument("--cold", action="store_true", help="also one run with an empty NUMBA_CACHE_DIR")
    ap.add_argument("--json", action="store_true")
    a = ap.parse_args()
    env = dict(os.environ, MPLBACKEND="Agg")
    py = sys.executable
    load0 = os.getloadavg()
    res: dict = {"load_average_before": [round(x, 2) for x in load0], "cores": os.cpu_count(), "repeat": a.repeat}
    with tempfile.TemporaryDirectory() as d:
        cmds = {"reproduce-paper": [py, "-m", "auvcli", "reproduce-paper", "--out", str(Path(d) / "paper"), "--force"],
                "sweep": [py, "-m", "auvcli", "sweep", "--speeds", "0.5:2.0", "--out", str(Path(d) / "sweep"),
                          "--force"]}
        runs: dict[str, tuple[list[str], dict]] = {"import": ([py, "-c", IMPORTS], env)}
        other_env = None
        if a.against:
            other_env = dict(env, PYTHONPATH=str(Path(a.against).resolve()))
        for name, cmd in cmds.items():
            if a.only and not name.startswith(a.only):
                continue
            runs[name] = (cmd, env)
            if other_env is not None:
                runs[f"{name} (--against)"] = ([*cmd[:-2], cmd[-2] + "-against", cmd[-1]], other_env)
        best_s = interleaved(runs, a.repeat)
        res["import_s"] = best_s.pop("import")
        for key, t in best_s.items():
            name = key.split(" ")[0]
            res[key] = {"s": t, "ratio": t / res["import_s"], "target": TARGETS[name],
                        "met": t / res["import_s"] <= TARGETS[name]}
        if a.cold:
            for key, (cmd, e) in list(runs.items()):
                if key == "import":
                    continue
                with tempfile.TemporaryDirectory() as cache:
                    t, rc, _ = _once(cmd, dict(e, NUMBA_CACHE_DIR=cache))
                res[key]["cold_s"] = t
    res["load_average_after"] = [round(x, 2) for x in os.getloadavg()]
    if a.json:
        print(json.dumps(res, indent=2))
        return
    print(f"import of the dependencies: {res['import_s']:.2f} s (best of {a.repeat})")
    for key, r in res.items():
        if isinstance(r, dict) and "ratio" in r:
            cold = f"; cold (empty NUMBA_CACHE_DIR) {r['cold_s']:.2f} s" if "cold_s" in r else ""
            print(f"{key}: {r['s']:.2f} s = {r['ratio']:.2f}x the import (target <= {r['target']}x: "
                  f"{'met' if r['met'] else 'NOT met'}){cold}")
    print(f"load average before {res['load_average_before']}, after {res['load_average_after']} "
          f"on {res['cores']} cores")


if __name__ == "__main__":
    main()
