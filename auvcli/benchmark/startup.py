"""Start-up of whole commands against the floor of what each needs, timed in turn in one run.

Each command runs as a fresh process (the ``auvcli`` program beside this interpreter, else
``python -m auvcli``) after one warm-up run of each (numba's disk cache and the page cache warm),
and so does its *floor*: a Python process that does only what the command cannot avoid.

- ``simulate --speed 0.75 --json``: python + NumPy + numba + one call of a cached njit function
  (numba's import and its first dispatch, paid by every compiled run; the issue's floor);
- ``trim --speed 0.75`` and ``design --speed 0.75``: python + NumPy + typer parsing one command
  (``trim --speed 0.75``: a one-command Typer app, its float option read by
  :mod:`auvcli.cli.fastparams` as the program reads it). Their computation is NumPy only, and a
  Typer program cannot avoid importing typer (~25-35 ms here) and parsing its command line; without
  fastparams typer would also build a pydantic adapter (~50 ms), which no auvcli command pays, so
  the floor does not either. The plain ``numpy`` floor stays in :data:`FLOORS` for comparison;
- ``check --quick``: python + NumPy + pandas + typer parsing one command (the paper checks read the
  published table with pandas and compute their independent opinions with NumPy's LAPACK; SciPy is
  not loaded).

What a command does beyond its floor is its own: the auvcli modules it imports, reading and
checking the whole config (every section's reader, which every command does before its work:
``tests/integration/test_properties.py``), the vehicle file and the computation.

One round times every floor and command once, in turn; the ratio of a command is the median over
the rounds of its CPU time (user + system) over its floor's CPU time in the same round (the wall
time is printed too: on a shared machine a process gets about one core, and CPU time is what a
start-up costs). Nothing is asserted anywhere.

What the CPU time holds besides the main thread: NumPy's OpenBLAS starts a worker thread per core
at import, which busy-waits for work a while. Both a floor and its command pay it, so the floors
stay as they are, but it is a large part of them: on the 2-core machine (loaded, 9 pairs,
2026-12-24) the ``numpy + typer`` floor took 163 ms of CPU and 88 ms with ``OPENBLAS_NUM_THREADS=1``,
``trim --speed 0.75`` 196 and 122 ms: the same ~34 ms beyond the floor, a ratio of 1.21 over the
default floor and 1.38 over the one-thread floor. A program that set one BLAS thread would make its
floors need the same setting. SciPy bundles its own OpenBLAS with its own threads: one
``scipy.linalg.solve`` or ``expm``, even on a 6 x 6 matrix, wakes them to spin ~0.1 s of CPU (NumPy's
``solve``, ``eigvals``, ``svd``, ``inv`` and small products wake none), which is why ``check --quick``
does its linear algebra with NumPy only.
"""

from __future__ import annotations

import os
import resource
import shutil
import statistics
import subprocess
import sys
import tempfile
import time
from collections.abc import Callable
from pathlib import Path

#: Target of the issue: each command's CPU time at most this multiple of its floor's.
TARGET_RATIO = 1.2

#: A Typer command line as the commands have it: ``auvcli trim --speed 0.75`` parsed into one float option,
#: read as auvcli reads it (:mod:`auvcli.cli.fastparams`, loaded alone from its file: without it typer
#: builds a pydantic adapter, ~50 ms that no auvcli command pays).
_TYPER = (
    "import importlib.util\nimport sys\n\nimport typer\n\n"
    "_spec = importlib.util.spec_from_file_location('fastparams', {fastparams!r})\n"
    "_fp = sys.modules['fastparams'] = importlib.util.module_from_spec(_spec)\n_spec.loader.exec_module(_fp)\n"
    "assert _fp.install()\n"
    "app = typer.Typer(add_completion=False, pretty_exceptions_enable=False, rich_markup_mode=None)\n\n\n"
    "@app.callback()\ndef _start() -> None:\n    pass\n\n\n"
    "@app.command('trim')\ndef trim(speed: float = typer.Option(..., '--speed', help='Surge speed, m/s.')) -> None:\n"
    "    typer.echo(f'{{speed:g}}')\n\n\n"
    "app(args=['trim', '--speed', '0.75'], standalone_mode=False, prog_name='auvcli')\n")
#: Floor programs (``{name}.py`` in a scratch folder, so numba can cache the njit function).
FLOORS = {
    "numpy + numba + one cached njit call": (
        "import numpy as np\nimport numba\n\n\n@numba.njit(cache=True)\ndef f(x):\n    return x + 1.0\n\n\n"
        "f(np.float64(1.0))\n"),
    "numpy": "import numpy\n",
    "numpy + typer parsing one command": "import numpy\n" + _TYPER,
    "numpy + pandas + typer parsing one command": "import numpy\nimport pandas\n" + _TYPER,
}
#: The commands timed and the floor each is compared with.
COMMANDS = {
    "simulate --speed 0.75 --json": "numpy + numba + one cached njit call",
    "trim --speed 0.75": "numpy + typer parsing one command",
    "design --speed 0.75": "numpy + typer parsing one command",
    "check --quick": "numpy + pandas + typer parsing one command",
}


def floor_program(name: str) -> str:
    """The Python source of the floor ``name`` (a key of :data:`FLOORS`)."""
    fastparams = Path(__file__).resolve().parents[1] / "cli" / "fastparams.py"  # the file, not the CLI package
    return FLOORS[name].format(fastparams=str(fastparams))


def program() -> list[str]:
    """The ``auvcli`` program of this interpreter: its console script, else ``python -m auvcli``."""
    script = Path(sys.executable).with_name("auvcli")
    return [str(script)] if script.is_file() else [sys.executable, "-m", "auvcli"]


def _once(cmd: list[str], env: dict, cwd: str) -> tuple[float, float]:
    """(wall s, CPU s: user + system) of one run of ``cmd``; a failing run ends the benchmark."""
    r0 = resource.getrusage(resource.RUSAGE_CHILDREN)
    t0 = time.perf_counter()
    proc = subprocess.run(cmd, capture_output=True, text=True, env=env, cwd=cwd)
    wall = time.perf_counter() - t0
    r1 = resource.getrusage(resource.RUSAGE_CHILDREN)
    if proc.returncode != 0:
        raise RuntimeError(f"{' '.join(cmd)}: exit {proc.returncode}: {proc.stderr.strip()[-400:]}")
    return wall, (r1.ru_utime - r0.ru_utime) + (r1.ru_stime - r0.ru_stime)


def run_startup(*, repeat: int = 5, commands: dict[str, str] | None = None,
                on_progress: Callable[[str], None] | None = None) -> dict:
    """Time each command and its floor in turn, ``repeat`` rounds after a warm-up; return a JSON-ready dict.

    Parameters
    ----------
    repeat : int
        Rounds (>= 1); the medians count.
    commands : dict, optional
        Command line (after ``auvcli``) -> floor name (a key of :data:`FLOORS`); default :data:`COMMANDS`.
    on_progress : callable, optional
        Called with a short description before each round.

    Returns
    -------
    dict
        ``commands``: per command its floor, the median CPU and wall times of both, the ratio (median
        of the per-round CPU ratios) and whether it meets :data:`TARGET_RATIO`; ``load_average``.
    """
    from auvcli.benchmark.measure import machine

    cmds = dict(COMMANDS if commands is None else commands)
    say = on_progress or (lambda s: None)
    work = tempfile.mkdtemp(prefix="auvcli-bench-startup-")
    try:
        env = dict(os.environ)  # the commands: the user's numba cache; the floors: a private one (no litter)
        floor_env = dict(env, NUMBA_CACHE_DIR=os.path.join(work, "numba-cache"))
        runs: dict[str, tuple[list[str], dict]] = {}
        for name in dict.fromkeys(cmds.values()):
            path = Path(work) / f"floor_{len(runs)}.py"
            path.write_text(floor_program(name), encoding="utf-8")
            runs["floor: " + name] = ([sys.executable, str(path)], floor_env)
        for line in cmds:
            runs[line] = ([*program(), *line.split()], env)
        for cmd, e in runs.values():  # warm-up: numba compiles into the cache once
            _once(cmd, e, work)
        times: dict[str, list[tuple[float, float]]] = {k: [] for k in runs}
        for i in range(max(1, int(repeat))):
            say(f"round {i + 1} of {repeat}")
            for k, (cmd, e) in runs.items():
                times[k].append(_once(cmd, e, work))
    finally:
        shutil.rmtree(work, ignore_errors=True)
    out = {}
    for line, floor in cmds.items():
        mine, base = times[line], times["floor: " + floor]
        ratio = statistics.median(c / b for (_, c), (_, b) in zip(mine, base, strict=True))
        out[line] = {"floor": floor, "cpu_s": statistics.median(c for _, c in mine),
                     "wall_s": statistics.median(w for w, _ in mine),
                     "floor_cpu_s": statistics.median(c for _, c in base),
                     "floor_wall_s": statistics.median(w for w, _ in base),
                     "ratio_cpu": ratio, "target": TARGET_RATIO, "met": bool(ratio <= TARGET_RATIO)}
    return {"repeat": int(repeat), "commands": out, "machine": machine()}


def startup_markdown(res: dict) -> str:
    """The result of :func:`run_startup` as a markdown table (with the machine and load)."""
    lines = ["| command | floor | CPU s | floor CPU s | ratio (CPU) | target | met | wall s | floor wall s |",
             "|---|---|---:|---:|---:|---:|---|---:|---:|"]
    for line, r in res["commands"].items():
        lines.append(f"| auvcli {line} | {r['floor']} | {r['cpu_s']:.3f} | {r['floor_cpu_s']:.3f} | "
                     f"{r['ratio_cpu']:.2f} | {r['target']:g} | {'yes' if r['met'] else 'NO'} | {r['wall_s']:.3f} | "
                     f"{r['floor_wall_s']:.3f} |")
    m = res["machine"]
    lines += ["", f"Fresh processes, warm numba cache, median of {res['repeat']} rounds (each command and its floor "
              f"timed in turn); machine: {m['nproc']} cores, {m['cpu']}, load average {m['load_average']}."]
    return "\n".join(lines) + "\n"
