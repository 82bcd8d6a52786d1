"""Peak memory of ``auvcli montecarlo`` against the number of samples (issue 26, item 3).

Usage::

    python benchmarks/bench_montecarlo_rss.py [--samples 1000,100000] [--config FILE] [--repeat 1]

Runs ``auvcli montecarlo --config FILE --samples N --out TMP`` for each N, each in its own child
process, and reads that child's peak resident set size from :func:`os.wait4` (``ru_maxrss``, the
whole command: imports, flight, results.csv, figures, index.html). Default config:
``benchmarks/montecarlo_short.toml`` next to this file, a short manoeuvre (2 s at dt 0.05 s, a
30 deg course step at 0.5 s; the other sections at their defaults), so 10^5 samples take about a
minute; the memory per sample does not depend on the manoeuvre's length (metrics stream, no trace).
Prints peak RSS and wall time per N and the ratio of each peak to the first one's (target: 100 000
against 1 000 <= 1.2). With ``--repeat R`` each N is run R times in turn and the median is printed.
Not a test: nothing asserts.
"""

from __future__ import annotations

import argparse
import os
import shutil
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

HERE = Path(__file__).resolve().parent
#: The short manoeuvre's config (a test config: see its header).
SHORT_CONFIG = HERE / "montecarlo_short.toml"


def peak_rss_mib(samples: int, config: Path, workdir: Path) -> tuple[float, float]:
    """``(peak RSS MiB, wall s)`` of one ``auvcli montecarlo --samples samples`` in a child process."""
    out = workdir / f"mc{samples}"
    cmd = [sys.executable, "-m", "auvcli", "montecarlo", "--config", str(config), "--samples", str(samples),
           "--out", str(out), "--force"]
    t0 = time.perf_counter()
    proc = subprocess.Popen(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)
    _, status, usage = os.wait4(proc.pid, 0)
    wall = time.perf_counter() - t0
    err = proc.stderr.read().decode(errors="replace") if proc.stderr else ""
    proc.returncode = os.waitstatus_to_exitcode(status)
    if proc.returncode != 0:
        raise SystemExit(f"auvcli montecarlo --samples {samples} failed (exit {proc.returncode}): {err.strip()}")
    shutil.rmtree(out, ignore_errors=True)
    return usage.ru_maxrss / 1024.0, wall  # ru_maxrss is in KiB on Linux


def main(argv: list[str] | None = None) -> int:
    """Measure and print the peak RSS per sample count and the ratios."""
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--samples", default="1000,100000", help="comma-separated sample counts (first = baseline)")
    ap.add_argument("--config", type=Path, default=SHORT_CONFIG)
    ap.add_argument("--repeat", type=int, default=1)
    a = ap.parse_args(argv)
    counts = [int(x) for x in a.samples.split(",") if x.strip()]
    rss: dict[int, list[float]] = {n: [] for n in counts}
    wall: dict[int, list[float]] = {n: [] for n in counts}
    with tempfile.TemporaryDirectory(prefix="auvcli-mc-rss-") as tmp:
        for _ in range(max(1, a.repeat)):
            for n in counts:  # in turn, so a load change hits every count alike
                r, w = peak_rss_mib(n, a.config, Path(tmp))
                rss[n].append(r)
                wall[n].append(w)
    base = statistics.median(rss[counts[0]])
    print(f"auvcli montecarlo --config {a.config} (peak RSS of the whole command, median of {max(1, a.repeat)})")
    print(f"{'samples':>9} {'peak RSS MiB':>13} {'wall s':>8} {'ratio':>7}")
    for n in counts:
        m = statistics.median(rss[n])
        print(f"{n:>9} {m:>13.1f} {statistics.median(wall[n]):>8.1f} {m / base:>7.3f}")
    if len(counts) > 1:
        print(f"ratio {counts[-1]} / {counts[0]} samples: {statistics.median(rss[counts[-1]]) / base:.3f} "
              "(target <= 1.2)")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
