"""First command after install: CPU of a command on a fresh numba cache, this tree against a baseline program.

Usage::

    python benchmarks/bench_first_run.py --baseline /path/to/base/.venv/bin/auvcli [--pairs 5]
        [--only simulate|reproduce-paper]

Each run is a new process with an empty ``NUMBA_CACHE_DIR`` (so numba compiles everything the command
flies) and bytecode written (``PYTHONDONTWRITEBYTECODE`` unset; one warm-up of each program first
writes its ``.pyc``, so the pairs time the compile, not Python's). This tree runs as
``python -m auvcli`` with ``PYTHONPATH`` = this checkout; the baseline is the ``auvcli`` program of
another install (e.g. today's main in its own venv). The two run in turn, ``--pairs`` times; the CPU
(user + system of the child, ``os.wait4``) is compared as the median of the pair ratios. Commands:
``simulate --speed 0.75 --json`` and ``reproduce-paper --out DIR`` (issue 23: at most half of today's;
issue 26: at most 15 s of CPU). Not a test: nothing here asserts a speed.
"""

from __future__ import annotations

import argparse
import os
import statistics
import subprocess
import sys
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
COMMANDS = {"simulate": ["simulate", "--speed", "0.75", "--json"], "reproduce-paper": ["reproduce-paper", "--out"]}


def _cpu_wait4(cmd: list[str], env: dict, cwd: str) -> float:
    """CPU of ``cmd`` read by ``os.wait4`` (the child reaped here, not by ``subprocess``)."""
    pid = os.fork()
    if pid == 0:  # pragma: no cover - the child
        try:
            fd = os.open(os.devnull, os.O_WRONLY)
            os.dup2(fd, 1)
            os.dup2(fd, 2)
            os.chdir(cwd)
            os.execvpe(cmd[0], cmd, env)
        finally:
            os._exit(127)
    _, status, ru = os.wait4(pid, 0)
    if status:
        raise RuntimeError(f"{' '.join(cmd)} failed (status {status})")
    return ru.ru_utime + ru.ru_stime


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--baseline", required=True, help="the baseline's auvcli program (another install)")
    ap.add_argument("--pairs", type=int, default=5)
    ap.add_argument("--only", choices=tuple(COMMANDS), default=None)
    a = ap.parse_args(argv)
    base_env = {k: v for k, v in os.environ.items() if k not in ("PYTHONPATH", "PYTHONDONTWRITEBYTECODE")}
    progs = {"base": [a.baseline], "this": [sys.executable, "-m", "auvcli"]}
    envs = {"base": base_env, "this": dict(base_env, PYTHONPATH=str(ROOT))}
    subprocess.run([sys.executable, "-m", "compileall", "-q", str(ROOT / "auvcli")], check=True,
                   stdout=subprocess.DEVNULL, env=envs["this"])
    names = [a.only] if a.only else list(COMMANDS)
    print(f"# First run on a fresh numba cache: CPU s (user + system), {a.pairs} pairs in turn")
    print("| command | base (median) | this (median) | this / base (median of pairs) | target |")
    print("|---|---|---|---|---|")
    for name in names:
        for k in progs:  # warm-up: each program's .pyc written, its imports in the page cache
            _cpu_wait4_cmd(progs[k], COMMANDS[name], envs[k])
        t: dict[str, list[float]] = {k: [] for k in progs}
        for _ in range(a.pairs):
            for k in progs:
                t[k].append(_cpu_wait4_cmd(progs[k], COMMANDS[name], envs[k]))
        ratio = statistics.median(x / y for x, y in zip(t["this"], t["base"], strict=True))
        print(f"| {name} | {statistics.median(t['base']):.2f} | {statistics.median(t['this']):.2f} | {ratio:.2f} "
              f"| <= 0.5 (issue 23), this <= 15 s (issue 26) |")
    return 0


def _cpu_wait4_cmd(prog: list[str], args: list[str], env: dict) -> float:
    """CPU of one run of command ``args`` by ``prog`` on a fresh cache, in a temporary folder."""
    with tempfile.TemporaryDirectory() as tmp:
        full = args + [str(Path(tmp) / "out")] if args[-1] == "--out" else list(args)
        return _cpu_wait4(prog + full, dict(env, NUMBA_CACHE_DIR=str(Path(tmp) / "nbcache")), tmp)


if __name__ == "__main__":
    raise SystemExit(main())
