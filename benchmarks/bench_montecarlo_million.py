"""10^6 samples of the paper manoeuvre through ``auvcli montecarlo``: wall, CPU, peak RSS (issue 26, item 3).

Usage::

    python benchmarks/bench_montecarlo_million.py [--samples 1000000] [--threads 2 | --workers 2]
                                                  [--chunk-size 1024] [--out DIR] [--keep]

Runs the command the README documents, in a child process::

    auvcli montecarlo --config PAPER+LIMITS --samples N --seed 1 --threads T --out DIR --force

where PAPER+LIMITS is the shipped paper config (``configs/paper.toml``: 200 s at dt 0.05 s, 3 laws,
so 12 000 RK4 steps per sample) with ``[limits]`` raised for the run (``max_steps``, ``max_output_mb``:
results.csv is about 1.6 kB per (sample, law) row, 4.8 GB at 10^6 samples; the config is written to
a temporary folder and the vehicle file resolves to the shipped copy). ``--threads T`` is the
in-process run (one process, the compiled kernel on T numba threads; the default, 2 for the 2-core
machine); ``--workers N`` a local Dask cluster of N single-threaded processes instead
(``auvcli[dask]``).

Prints the wall time, the CPU time and peak RSS from :func:`os.wait4` of the child (``ru_utime +
ru_stime``; ``ru_maxrss``: the largest of the command and the worker processes it waited for, not
their sum), samples/s, CPU ms per sample, and, when ``N`` < 10^6, the extrapolation to 10^6 samples:
``wall(10^6) = wall(N) + (10^6 - N) * marginal``, with the marginal wall per sample taken from a
second, smaller run (``N / 4`` samples, run first) so that the fixed cost (imports, design, report)
is not scaled up. Peak RSS at 10^6 is not extrapolated (state: measure it), only the difference of
the two runs is printed. On a loaded machine the wall is not the CPU-bound time: the line
"CPU-bound on T quiet cores" prints CPU(10^6) / T as well. Not a test: nothing asserts. Do not run
several benchmarks at once on the 2-core machine; the numbers of a loaded machine are noisy.
"""

from __future__ import annotations

import argparse
import os
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

HERE = Path(__file__).resolve().parent
#: The paper config shipped with the repository.
PAPER = HERE.parent / "configs" / "paper.toml"
#: Samples of the target run.
MILLION = 1_000_000


def config_with_limits(samples: int, folder: Path) -> Path:
    """The paper config with ``[limits]`` raised for ``samples`` samples, written into ``folder``."""
    steps = 3 * samples * 4000 * 1.5 + 1e6  # 3 laws x 4000 RK4 steps, with room
    output_mb = samples * 3 * 2.0e-3 * 1.5 + 100.0  # ~1.6 kB a row (guards estimate 1.7 kB), with room
    text = PAPER.read_text(encoding="utf-8")
    if "[limits]" in text:
        raise SystemExit(f"{PAPER} has a [limits] section already: this benchmark adds its own")
    path = folder / "paper_million.toml"
    path.write_text(text + f"\n[limits]\nmax_steps = {steps:.6g}\nmax_output_mb = {output_mb:.6g}\n",
                    encoding="utf-8")
    return path


def run_once(samples: int, args: argparse.Namespace, workdir: Path) -> dict:
    """Wall, CPU, peak RSS and output size of one ``auvcli montecarlo --samples samples`` in a child process."""
    out = (args.out or workdir) / f"mc{samples}"
    cmd = [sys.executable, "-m", "auvcli", "montecarlo", "--config", str(config_with_limits(samples, workdir)),
           "--samples", str(samples), "--seed", "1", "--out", str(out), "--force",
           "--chunk-size", str(args.chunk_size)]
    cmd += ["--workers", str(args.workers)] if args.workers else ["--threads", str(args.threads)]
    t0 = time.perf_counter()
    proc = subprocess.Popen(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)
    _, status, usage = os.wait4(proc.pid, 0)
    wall = time.perf_counter() - t0
    err = proc.stderr.read().decode(errors="replace") if proc.stderr else ""
    code = os.waitstatus_to_exitcode(status)
    if code != 0:
        raise SystemExit(f"auvcli montecarlo --samples {samples} failed (exit {code}): {err.strip()}")
    size = (out / "results.csv").stat().st_size
    if not args.keep:
        shutil.rmtree(out, ignore_errors=True)
    return {"samples": samples, "wall": wall, "cpu": usage.ru_utime + usage.ru_stime,
            "rss": usage.ru_maxrss / 1024.0, "csv": size, "lanes": args.workers or args.threads}


def args_lanes(runs: list[dict]) -> int:
    """Threads or workers the runs flew on (at most the machine's cores)."""
    return min(int(runs[-1]["lanes"]), os.cpu_count() or 1)


def report(runs: list[dict], how: str) -> None:
    """Print every run and, for fewer than 10^6 samples, the extrapolation to 10^6."""
    print(f"auvcli montecarlo, paper manoeuvre (200 s at dt 0.05 s, 3 laws), {how}")
    print(f"{'samples':>9} {'wall s':>9} {'CPU s':>9} {'peak RSS MiB':>13} {'samples/s':>10} {'CPU ms/sample':>14} "
          f"{'results.csv B/row':>18}")
    for r in runs:
        n = r["samples"]
        print(f"{n:>9} {r['wall']:>9.1f} {r['cpu']:>9.1f} {r['rss']:>13.1f} {n / r['wall']:>10.1f} "
              f"{1e3 * r['cpu'] / n:>14.2f} {r['csv'] / (3 * n):>18.1f}")
    big = runs[-1]
    if big["samples"] >= MILLION or len(runs) < 2:
        return
    small = runs[0]
    dn = big["samples"] - small["samples"]
    wall_m = (big["wall"] - small["wall"]) / dn  # marginal wall per sample (the fixed cost cancels)
    cpu_m = (big["cpu"] - small["cpu"]) / dn
    rest = MILLION - big["samples"]
    wall_1m, cpu_1m = big["wall"] + rest * wall_m, big["cpu"] + rest * cpu_m
    print(f"marginal: {1e3 * wall_m:.2f} ms wall and {1e3 * cpu_m:.2f} ms CPU per sample "
          f"(runs of {small['samples']} and {big['samples']})")
    print(f"extrapolated to {MILLION} samples: wall {wall_1m / 60:.1f} min (target <= 45), CPU {cpu_1m / 60:.1f} min, "
          f"results.csv {big['csv'] / big['samples'] * MILLION / 1e9:.2f} GB")
    lanes = max(1, args_lanes(runs))
    print(f"CPU-bound on {lanes} quiet core(s) (wall = CPU / {lanes}; what a loaded machine's wall hides): "
          f"{cpu_1m / lanes / 60:.1f} min")
    print(f"peak RSS: {small['rss']:.1f} MiB at {small['samples']}, {big['rss']:.1f} MiB at {big['samples']} "
          f"(+{big['rss'] - small['rss']:.1f} MiB; target <= 1024 MiB at {MILLION}: measure it, not extrapolated)")


def main(argv: list[str] | None = None) -> int:
    """Run the benchmark and print its table."""
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--samples", type=int, default=MILLION, help="samples of the measured run (default 10^6)")
    ap.add_argument("--threads", type=int, default=2, help="numba threads of the in-process run (default 2)")
    ap.add_argument("--workers", type=int, default=0, help="run on a local Dask cluster of N workers instead")
    ap.add_argument("--chunk-size", type=int, default=1024, help="samples per chunk (default 1024)")
    ap.add_argument("--out", type=Path, default=None, help="folder for the reports (default: a temporary one)")
    ap.add_argument("--keep", action="store_true", help="keep the report folders")
    a = ap.parse_args(argv)
    if a.samples < 1:
        raise SystemExit("--samples: must be >= 1")
    how = f"{a.workers} Dask workers" if a.workers else f"in-process, --threads {a.threads}"
    with tempfile.TemporaryDirectory(prefix="auvcli-mc-million-") as tmp:
        counts = [a.samples] if a.samples >= MILLION or a.samples < 8 else [max(1, a.samples // 4), a.samples]
        runs = [run_once(n, a, Path(tmp)) for n in counts]
    report(runs, how)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
