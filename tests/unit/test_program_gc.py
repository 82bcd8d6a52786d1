"""The program's garbage-collector thresholds (auvcli._early.early_gc): the program only, not a library user."""

from __future__ import annotations

import subprocess
import sys


def _thresholds(code: str) -> list[int]:
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120)
    assert out.returncode == 0, out.stderr
    return [int(v) for v in out.stdout.split()]


def test_the_program_collects_the_oldest_generation_less_often():
    # as in `python -m auvcli`, while runpy imports the package (argv[0] is '-m')
    code = ("import sys; sys.argv = ['-m']; sys.orig_argv = [sys.executable, '-m', 'auvcli']; "
            "import gc, auvcli; print(*gc.get_threshold())")
    from auvcli._early import PROGRAM_GC_THRESHOLDS

    assert _thresholds(code) == list(PROGRAM_GC_THRESHOLDS)  # regression: the documented setting (700, 10, 100)
    assert PROGRAM_GC_THRESHOLDS[2] > 10  # analytic: fewer full collections than Python's default (10)


def test_a_library_user_keeps_the_interpreter_thresholds():
    default = _thresholds("import gc; print(*gc.get_threshold())")
    assert _thresholds("import gc, auvcli; print(*gc.get_threshold())") == default  # regression: untouched
