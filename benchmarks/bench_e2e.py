"""Benchmark (not a test): end-to-end commands against importing their dependencies (issue 13).

In one run, best and median of ``--repeat`` fresh processes each (after one warm-up of each,
so numba's disk cache and the page cache are warm):

- baseline: ``python -c "import numpy, scipy.optimize, matplotlib.pyplot, control, pandas, numba"``
  (matplotlib with the Agg backend, as auvcli draws);
- ``auvcli reproduce-paper --out <tmp>``: target <= 1.5x the baseline;
- ``auvcli sweep --speeds 0.5:2.0 --out <tmp>``: target <= 2x the baseline.

Prints each best and median time, the ratios, the targets and the load average (the machine is shared;
a busy machine inflates every number, the ratios less so), and the least CPU time of each
(user + system of the process and its children) as a ratio to the import's: on Linux the
scheduler shares the CPU between sessions, so while another session computes a command gets
about one core and its wall time approaches its CPU time, whatever it runs in parallel.
Nothing is asserted.

``--against DIR`` also times the same commands from another checkout (``PYTHONPATH=DIR``,
e.g. the code before a change), round by round with this one (baseline, this, other, ...),
so both ratios see the same load; it also prints each command's median as a ratio to the
other checkout's median (same run, rounds in turn). ``--cold`` adds one run of each command with an empty
``NUMBA_CACHE_DIR`` (what the first run after installing pays for compiling).

``--parallel on|off`` is for an ``--against`` checkout that has a parallel path (a fork worker
that older checkouts start by the load average: ``auvcli.worker.spare_core``, or
``auvcli.sweep.outputs.spare_core``): it forces that path on or off whatever the load, in that
checkout only (run as the program: ``sys.argv[0]`` is ``auvcli``, so its start-up is the
program's). This checkout runs every command in one process, always as ``python -m auvcli``.
With ``--against``, each round's pair (this, then the other) gives a ratio; the median, least
and largest of those ratios are printed (the spread a shared machine gives).

    python benchmarks/bench_e2e.py [--repeat 5] [--only reproduce|sweep] [--against DIR] [--cold]
                                   [--parallel auto|on|off]
"""

from __future__ import annotations

import argparse
import json
import os
import resource
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

IMPORTS = ("import numpy, scipy.optimize, matplotlib; matplotlib.use('Agg'); "
           "import matplotlib.pyplot, control, pandas, numba")
TARGETS = {"reproduce-paper": 1.5, "sweep": 2.0}
#: ``python -c`` program running the CLI with the parallel paths forced on or off (argv after it).
FORCED = ("import importlib, sys\n"
          "value = sys.argv.pop(1) == 'on'\n"
          "sys.argv[0] = 'auvcli'  # the program (auvcli._early.PROGRAM), as python -m auvcli\n"
          "import importlib.util\n"
          "for mod in ('auvcli.worker', 'auvcli.sweep.outputs'):\n"
          "    spec = importlib.util.find_spec(mod)\n"
          "    # imported only when it has the switch (auvcli.sweep.outputs loads pandas and matplotlib)\n"
          "    if spec is None or 'def spare_core' not in open(spec.origin).read():\n"
          "        continue\n"
          "    m = importlib.import_module(mod)\n"
          "    if hasattr(m, 'spare_core'):\n"
          "        m.spare_core = lambda: value\n"
          "        break\n"
          "from auvcli.cli import main\n"
          "main(sys.argv[1:])\n")


#: This checkout (its package comes first on PYTHONPATH for the commands of this run).
ROOT = Path(__file__).resolve().parents[1]
#: Where the commands run: a neutral folder, because ``python -m`` and ``python -c`` put the
#: current folder first on sys.path, ahead of PYTHONPATH (regression: run from a checkout, the
#: ``--against`` commands imported that checkout's package, not the other one).
_CWD = tempfile.mkdtemp(prefix="auvcli-bench-cwd-")


def _once(cmd: list[str], env: dict) -> tuple[float, int, str, float]:
    """Wall time, exit status, stderr and CPU time (user + system, the process and every child it waited for)."""
    r0 = resource.getrusage(resource.RUSAGE_CHILDREN)
    t0 = time.perf_counter()
    proc = subprocess.run(cmd, capture_output=True, text=True, env=env, cwd=_CWD)
    wall = time.perf_counter() - t0
    r1 = resource.getrusage(resource.RUSAGE_CHILDREN)
    cpu = (r1.ru_utime - r0.ru_utime) + (r1.ru_stime - r0.ru_stime)
    return wall, proc.returncode, proc.stderr, cpu


def best(cmd: list[str], repeat: int, env: dict) -> float:
    """Best wall time of ``repeat`` runs of ``cmd`` after one warm-up run."""
    _, rc, err, _ = _once(cmd, env)
    if rc not in (0, 1):
        sys.stderr.write(f"{' '.join(cmd)}: exit {rc}\n{err}")
    return min(_once(cmd, env)[0] for _ in range(repeat))


def interleaved(cmds: dict[str, tuple[list[str], dict]], repeat: int) -> dict[str, tuple[float, float, list]]:
    """(best wall time, least CPU time, wall times of the rounds) of each command over ``repeat`` rounds
    (one run of each per round) after a warm-up round."""
    for cmd, env in cmds.values():
        _, rc, err, _ = _once(cmd, env)
        if rc not in (0, 1):
            sys.stderr.write(f"{' '.join(cmd)}: exit {rc}\n{err}")
    times: dict[str, list[tuple[float, float]]] = {k: [] for k in cmds}
    for _ in range(repeat):
        for k, (cmd, env) in cmds.items():
            wall, _, _, cpu = _once(cmd, env)
            times[k].append((wall, cpu))
    return {k: (min(w for w, _ in v), min(c for _, c in v), [w for w, _ in v]) for k, v in times.items()}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--repeat", type=int, default=5)
    ap.add_argument("--only", choices=("reproduce", "sweep"), default=None)
    ap.add_argument("--against", default=None, help="another checkout to time the same way (PYTHONPATH)")
    ap.add_argument("--cold", action="store_true", help="also one run with an empty NUMBA_CACHE_DIR")
    ap.add_argument("--parallel", choices=("auto", "on", "off"), default="auto",
                    help="force the commands' parallel paths on or off (default: as the load decides)")
    ap.add_argument("--json", action="store_true")
    a = ap.parse_args()
    env = dict(os.environ, MPLBACKEND="Agg", PYTHONPATH=str(ROOT))
    py = sys.executable
    load0 = os.getloadavg()
    res: dict = {"load_average_before": [round(x, 2) for x in load0], "cores": os.cpu_count(), "repeat": a.repeat}
    with tempfile.TemporaryDirectory() as d:
        other_prog = [py, "-m", "auvcli"] if a.parallel == "auto" else [py, "-c", FORCED, a.parallel]
        args = {"reproduce-paper": ["reproduce-paper", "--out", str(Path(d) / "paper"), "--force"],
                "sweep": ["sweep", "--speeds", "0.5:2.0", "--out", str(Path(d) / "sweep"), "--force"]}
        res["parallel"] = a.parallel
        runs: dict[str, tuple[list[str], dict]] = {"import": ([py, "-c", IMPORTS], env)}
        # which package each command imports (printed, so a mix-up shows)
        where = "import auvcli, os; print(os.path.dirname(os.path.dirname(auvcli.__file__)))"
        res["checkouts"] = {"this": subprocess.run([py, "-c", where], capture_output=True, text=True, env=env,
                                                   cwd=_CWD).stdout.strip()}
        other_env = None
        if a.against:
            other_env = dict(env, PYTHONPATH=str(Path(a.against).resolve()))
            res["checkouts"]["against"] = subprocess.run([py, "-c", where], capture_output=True, text=True,
                                                         env=other_env, cwd=_CWD).stdout.strip()
        for name, cmd in args.items():
            if a.only and not name.startswith(a.only):
                continue
            runs[name] = ([py, "-m", "auvcli", *cmd], env)
            if other_env is not None:
                runs[f"{name} (--against)"] = ([*other_prog, *cmd[:-2], cmd[-2] + "-against", cmd[-1]], other_env)
        best_s = interleaved(runs, a.repeat)
        res["import_s"], res["import_cpu_s"], walls = best_s.pop("import")
        res["import_median_s"] = statistics.median(walls)
        for key, (t, cpu, walls) in best_s.items():
            name = key.split(" ")[0]
            res[key] = {"s": t, "median_s": statistics.median(walls), "walls_s": walls, "ratio": t / res["import_s"],
                        "target": TARGETS[name], "met": t / res["import_s"] <= TARGETS[name], "cpu_s": cpu,
                        "cpu_ratio": cpu / res["import_cpu_s"]}
        for key in list(res):
            if isinstance(res[key], dict) and f"{key} (--against)" in res:
                other = res[f"{key} (--against)"]
                res[key]["median_vs_against"] = res[key]["median_s"] / other["median_s"]
                pairs = [w / o for w, o in zip(res[key]["walls_s"], other["walls_s"], strict=True)]
                res[key]["pair_ratios"] = {"median": statistics.median(pairs), "min": min(pairs), "max": max(pairs)}
        if a.cold:
            for key, (cmd, e) in list(runs.items()):
                if key == "import":
                    continue
                with tempfile.TemporaryDirectory() as cache:
                    t, rc, _, _ = _once(cmd, dict(e, NUMBA_CACHE_DIR=cache))
                res[key]["cold_s"] = t
    res["load_average_after"] = [round(x, 2) for x in os.getloadavg()]
    if a.json:
        print(json.dumps(res, indent=2))
        return
    print(f"import of the dependencies: {res['import_s']:.2f} s (best of {a.repeat}; median "
          f"{res['import_median_s']:.2f} s; CPU {res['import_cpu_s']:.2f} s)")
    for key, r in res.items():
        if isinstance(r, dict) and "ratio" in r:
            cold = f"; cold (empty NUMBA_CACHE_DIR) {r['cold_s']:.2f} s" if "cold_s" in r else ""
            vs = ""
            if "median_vs_against" in r:
                pr = r["pair_ratios"]
                vs = (f"; median {r['median_vs_against']:.3f}x the --against one (per round: median "
                      f"{pr['median']:.3f}x, {pr['min']:.3f}-{pr['max']:.3f}x)")
            print(f"{key}: {r['s']:.2f} s (median {r['median_s']:.2f} s) = {r['ratio']:.2f}x the import (target "
                  f"<= {r['target']}x: {'met' if r['met'] else 'NOT met'}); CPU {r['cpu_s']:.2f} s = "
                  f"{r['cpu_ratio']:.2f}x{cold}{vs}")
    print(f"load average before {res['load_average_before']}, after {res['load_average_after']} "
          f"on {res['cores']} cores; parallel paths: {res['parallel']}; packages: {res['checkouts']}")


if __name__ == "__main__":
    main()
