"""Atomic outputs (auvcli.output): nothing half-written, foreign folders protected, bytes reproducible.

Expected values here are *analytic* (what the contract of atomic_file / OutputDir says
must be on disk) unless labelled otherwise.
"""

from __future__ import annotations

import json
import math
import os
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from auvcli.errors import OutputError, UsageError
from auvcli.output.atomic import atomic_file, write_text_atomic
from auvcli.output.folder import OutputDir
from auvcli.output.ownership import MARKER, is_auvcli_output
from auvcli.output.serialize import csv_text, dumps_json, json_safe
from auvcli.output.temporaries import TMP_RECORD


def listing(folder: Path) -> list[str]:
    """Every path under ``folder`` (relative), sorted: the whole on-disk state."""
    return sorted(str(p.relative_to(folder)) for p in folder.rglob("*"))


class Boom(Exception):
    pass


# ---------------------------------------------------------------------------- atomic_file


def test_atomic_file_writes_on_success(tmp_path):
    target = tmp_path / "a.txt"
    with atomic_file(target) as fh:
        fh.write("hello\n")
        assert not target.exists(), "the final name must not appear before the block ends"
    assert target.read_text() == "hello\n"
    assert listing(tmp_path) == ["a.txt"], f"temporary files left: {listing(tmp_path)}"


@pytest.mark.parametrize("exc", [Boom, KeyboardInterrupt])
def test_atomic_file_failure_leaves_nothing(tmp_path, exc):
    target = tmp_path / "a.txt"
    with pytest.raises(exc):
        with atomic_file(target) as fh:
            fh.write("partial")
            raise exc()
    assert listing(tmp_path) == [], f"a failed write left {listing(tmp_path)}"


@pytest.mark.parametrize("exc", [Boom, KeyboardInterrupt])
def test_atomic_file_failure_keeps_old_content(tmp_path, exc):
    target = tmp_path / "a.txt"
    target.write_text("old\n")
    with pytest.raises(exc):
        with atomic_file(target) as fh:
            fh.write("new but partial")
            raise exc()
    assert target.read_text() == "old\n"
    assert listing(tmp_path) == ["a.txt"]


def test_atomic_file_binary_and_permissions(tmp_path):
    target = tmp_path / "b.bin"
    with atomic_file(target, "wb") as fh:
        fh.write(b"\x00\x01")
    assert target.read_bytes() == b"\x00\x01"
    # mkstemp creates 0600; the result must have the permissions a plain open() gives.
    umask = os.umask(0)
    os.umask(umask)
    assert target.stat().st_mode & 0o777 == 0o666 & ~umask


def test_atomic_file_missing_folder_is_usage_error(tmp_path):
    with pytest.raises(UsageError, match="does not exist"):
        with atomic_file(tmp_path / "no" / "a.txt") as fh:
            fh.write("x")


def test_write_text_atomic_newlines(tmp_path):
    p = write_text_atomic(tmp_path / "t.txt", "a\nb\n")
    assert p.read_bytes() == b"a\nb\n"


# ---------------------------------------------------------------------------- OutputDir


def test_outputdir_success_creates_folder_with_marker(tmp_path):
    out = tmp_path / "reports" / "paper"
    with OutputDir(out, command="reproduce-paper") as od:
        od.write_text("index.html", "<html></html>\n")
        od.write_json("sub/checks.json", [{"id": "x"}])
        assert not out.exists(), "the final folder must not appear before the block ends"
        assert od.tmp.parent == out.parent and od.tmp.name.startswith(".paper.tmp-")
    assert listing(out) == [MARKER, "index.html", "sub", "sub/checks.json"]
    marker = json.loads((out / MARKER).read_text())
    assert marker["tool"] == "auvcli" and marker["command"] == "reproduce-paper" and marker["created"]
    assert is_auvcli_output(out)
    assert listing(tmp_path) == ["reports", "reports/paper", *[f"reports/paper/{p}" for p in listing(out)]]


@pytest.mark.parametrize("exc", [Boom, KeyboardInterrupt])
def test_outputdir_failure_leaves_nothing(tmp_path, exc):
    out = tmp_path / "reports" / "paper"
    with pytest.raises(exc):
        with OutputDir(out) as od:
            od.write_text("index.html", "partial")
            raise exc()
    # the parent "reports" was created for this output and must go too
    assert listing(tmp_path) == [], f"a failed command left {listing(tmp_path)}"


@pytest.mark.parametrize("exc", [Boom, KeyboardInterrupt])
def test_outputdir_failure_keeps_earlier_output(tmp_path, exc):
    out = tmp_path / "rep"
    with OutputDir(out) as od:
        od.write_text("a.txt", "first\n")
    before = {p: (out / p).read_bytes() for p in listing(out)}
    with pytest.raises(exc):
        with OutputDir(out) as od:
            od.write_text("a.txt", "second, partial")
            od.write_text("b.txt", "new file")
            raise exc()
    after = {p: (out / p).read_bytes() for p in listing(out)}
    assert after == before, "the earlier output must be untouched by a failed run"
    assert listing(tmp_path) == ["rep", *[f"rep/{p}" for p in listing(out)]]


def test_outputdir_replaces_earlier_auvcli_output(tmp_path):
    out = tmp_path / "rep"
    with OutputDir(out) as od:
        od.write_text("old-only.txt", "old\n")
        od.write_text("a.txt", "first\n")
    with OutputDir(out) as od:
        od.write_text("a.txt", "second\n")
    assert listing(out) == [MARKER, "a.txt"], "files of the earlier output must not survive"
    assert (out / "a.txt").read_text() == "second\n"
    assert listing(tmp_path) == ["rep", f"rep/{MARKER}", "rep/a.txt"], "no .old/.tmp siblings left"


def test_outputdir_refuses_foreign_nonempty_folder(tmp_path):
    out = tmp_path / "mine"
    out.mkdir()
    (out / "thesis.tex").write_text("precious\n")
    with pytest.raises(UsageError) as ei:
        with OutputDir(out) as od:
            od.write_text("a.txt", "x")  # pragma: no cover - must not get here
    msg = str(ei.value)
    assert "--force" in msg and str(out) in msg and "\n" not in msg, msg
    assert listing(tmp_path) == ["mine", "mine/thesis.tex"]
    assert (out / "thesis.tex").read_text() == "precious\n"


def test_outputdir_refusal_happens_before_work(tmp_path):
    out = tmp_path / "mine"
    out.mkdir()
    (out / "x").write_text("x")
    entered = False
    with pytest.raises(UsageError):
        with OutputDir(out):
            entered = True
    assert not entered, "the refusal must come on entry, before the command does any work"


def test_outputdir_force_replaces_foreign_folder(tmp_path):
    out = tmp_path / "mine"
    out.mkdir()
    (out / "thesis.tex").write_text("gone\n")
    with OutputDir(out, force=True) as od:
        od.write_text("a.txt", "x\n")
    assert listing(out) == [MARKER, "a.txt"]
    assert listing(tmp_path) == ["mine", f"mine/{MARKER}", "mine/a.txt"]


def test_outputdir_empty_existing_folder_is_fine(tmp_path):
    out = tmp_path / "empty"
    out.mkdir()
    with OutputDir(out) as od:
        od.write_text("a.txt", "x\n")
    assert listing(out) == [MARKER, "a.txt"]


def test_outputdir_refuses_file_and_bad_marker(tmp_path):
    f = tmp_path / "afile"
    f.write_text("x")
    with pytest.raises(UsageError, match="not a folder"):
        with OutputDir(f):
            pass
    d = tmp_path / "fake"
    d.mkdir()
    (d / MARKER).write_text("not json")
    (d / "data.csv").write_text("1,2\n")
    assert not is_auvcli_output(d), "a marker that is not auvcli's JSON must not count"
    with pytest.raises(UsageError):
        with OutputDir(d):
            pass


def test_outputdir_symlink_target_force_removes_link_only(tmp_path):
    real = tmp_path / "real"
    real.mkdir()
    (real / "keep.txt").write_text("keep")
    link = tmp_path / "link"
    link.symlink_to(real)
    with pytest.raises(UsageError, match="symbolic link"):
        with OutputDir(link):
            pass
    with OutputDir(link, force=True) as od:
        od.write_text("a.txt", "x")
    assert not link.is_symlink() and listing(link) == [MARKER, "a.txt"]
    assert listing(real) == ["keep.txt"], "force must not delete what the link pointed to"


def test_outputdir_rejects_paths_outside(tmp_path):
    with pytest.raises(ValueError):
        with OutputDir(tmp_path / "o") as od:
            od.file("../escape.txt")
    assert listing(tmp_path) == []


def test_outputdir_removes_stale_temp_of_dead_process(tmp_path):
    # a temp folder left by a process killed with SIGKILL (pid that cannot exist)
    # (issue 10: with its ownership record; a look-alike without one is kept, see test_output_ownership.py)
    stale = tmp_path / ".rep.tmp-999999999-deadbeef"
    stale.mkdir()
    (stale / "x").write_text("x")
    (stale / TMP_RECORD).write_text(json.dumps({"tool": "auvcli", "pid": 999999999, "token": "deadbeef"}))
    with OutputDir(tmp_path / "rep") as od:
        od.write_text("a.txt", "x")
    assert listing(tmp_path) == ["rep", f"rep/{MARKER}", "rep/a.txt"]


# ---------------------------------------------------------------------------- determinism


def _table() -> pd.DataFrame:
    rng = np.random.default_rng(7)
    return pd.DataFrame({
        "speed_mps": np.linspace(0.5, 2.0, 16),
        "k": rng.normal(size=16) * 1e-7,
        "feasible": np.arange(16) < 14,
        "reason": ["ok"] * 14 + ["propeller limit"] * 2,
        "n": np.arange(16),
    })


def _write(out: Path) -> None:
    with OutputDir(out, command="test") as od:
        od.write_csv("t.csv", _table())
        od.write_json("r.json", {"b": 1, "a": np.float64(1 / 3), "arr": np.arange(3), "flag": np.bool_(True)})


def test_same_inputs_byte_identical_csv_json(tmp_path):
    _write(tmp_path / "one")
    _write(tmp_path / "two")
    for name in ("t.csv", "r.json"):
        a, b = (tmp_path / "one" / name).read_bytes(), (tmp_path / "two" / name).read_bytes()
        assert a == b, f"{name} differs between two runs with the same inputs"


def test_csv_format_fixed(tmp_path):
    text = csv_text(pd.DataFrame({"x": [0.1, 1 / 3, np.nan, 1e-300], "y": [1, 2, 3, 4]}))
    # analytic: %.12g, NaN as an empty cell, \n line ends, no index
    assert text == "x,y\n0.1,1\n0.333333333333,2\n,3\n1e-300,4\n", repr(text)


def test_dumps_json_rules():
    assert dumps_json({"b": 1, "a": 2}) == '{\n  "b": 1,\n  "a": 2\n}\n', "insertion order, indent 2, newline"
    assert dumps_json({"b": 1, "a": 2}, sort_keys=True).index('"a"') < dumps_json({"b": 1, "a": 2}).index('"a"')
    with pytest.raises(ValueError):
        dumps_json({"x": math.nan})
    with pytest.raises(ValueError):
        dumps_json({"x": np.float64(np.inf)})
    assert json.loads(dumps_json(json_safe({"x": math.nan, "y": np.array([1.0, np.inf])}))) == {"x": None,
                                                                                                 "y": [1.0, None]}


def test_save_figure_deterministic(tmp_path):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    def draw(out):
        fig, ax = plt.subplots(figsize=(3, 2))
        ax.plot([0, 1, 2], [0, 1, 4])
        with OutputDir(out) as od:
            od.save_figure("f.png", fig, dpi=50)
        plt.close(fig)

    draw(tmp_path / "a")
    draw(tmp_path / "b")
    a, b = (tmp_path / "a" / "f.png").read_bytes(), (tmp_path / "b" / "f.png").read_bytes()
    assert a[:8] == b"\x89PNG\r\n\x1a\n" and a == b, "same figure must give the same PNG bytes"


# ---------------------------------------------------------------------------- the swap itself


def test_ctrl_c_during_swap_is_held_until_swap_done(tmp_path, monkeypatch):
    import signal

    # a test process started with Ctrl-C ignored (nohup, a background job) must still see it
    old_handler = signal.signal(signal.SIGINT, signal.default_int_handler)
    try:
        _ctrl_c_during_swap(tmp_path, monkeypatch)
    finally:
        signal.signal(signal.SIGINT, old_handler)


def _ctrl_c_during_swap(tmp_path, monkeypatch):
    import signal

    out = tmp_path / "rep"
    with OutputDir(out) as od:
        od.write_text("a.txt", "first\n")
    real_rename = os.rename
    calls = []

    def rename_with_sigint(src, dst):
        calls.append((Path(src).name, Path(dst).name))
        if len(calls) == 1:  # Ctrl-C between "move old aside" and "move new in"
            os.kill(os.getpid(), signal.SIGINT)
        real_rename(src, dst)

    monkeypatch.setattr(os, "rename", rename_with_sigint)
    with pytest.raises(KeyboardInterrupt):
        with OutputDir(out) as od:
            od.write_text("a.txt", "second\n")
    assert len(calls) == 2, f"both renames must run before the interrupt is raised: {calls}"
    assert (out / "a.txt").read_text() == "second\n", "the complete new output is in place"
    assert listing(tmp_path) == ["rep", f"rep/{MARKER}", "rep/a.txt"], "no temp or old folder left"


def test_failed_move_in_restores_earlier_output(tmp_path, monkeypatch):
    out = tmp_path / "rep"
    with OutputDir(out) as od:
        od.write_text("a.txt", "first\n")
    real_rename = os.rename

    def failing_second(src, dst):
        if Path(src).name.startswith(".rep.tmp-"):
            raise OSError(28, "No space left on device")
        real_rename(src, dst)

    monkeypatch.setattr(os, "rename", failing_second)
    with pytest.raises(OutputError, match="No space left"):  # one line, exit 1 (issue 10), not a traceback
        with OutputDir(out) as od:
            od.write_text("a.txt", "second\n")
    assert (out / "a.txt").read_text() == "first\n", "the earlier output must be put back"
    assert listing(tmp_path) == ["rep", f"rep/{MARKER}", "rep/a.txt"]


def test_sigterm_inside_block_is_like_ctrl_c(tmp_path):
    """analytic: SIGTERM while the block runs raises Terminated (a KeyboardInterrupt), the temporary
    folder is removed, the earlier output is kept, and the previous SIGTERM handler is back afterwards."""
    import signal

    from auvcli.output.signals import Terminated

    out = tmp_path / "rep"
    with OutputDir(out) as od:
        od.write_text("a.txt", "first\n")
    before = signal.getsignal(signal.SIGTERM)
    with pytest.raises(KeyboardInterrupt) as info:
        with OutputDir(out) as od:
            od.write_text("a.txt", "second\n")
            assert signal.getsignal(signal.SIGTERM) is not before, "a SIGTERM handler is installed in the block"
            os.kill(os.getpid(), signal.SIGTERM)
            for _ in range(1000):  # the handler runs between bytecodes
                pass
            pytest.fail("SIGTERM must interrupt the block")
    assert isinstance(info.value, Terminated)
    assert signal.getsignal(signal.SIGTERM) is before, "the previous SIGTERM handler must be restored"
    assert (out / "a.txt").read_text() == "first\n", "the earlier output must be untouched"
    assert listing(tmp_path) == ["rep", f"rep/{MARKER}", "rep/a.txt"], "no temporary sibling left"


def test_sigterm_handler_restored_after_success(tmp_path):
    import signal

    before = signal.getsignal(signal.SIGTERM)
    with OutputDir(tmp_path / "ok") as od:
        od.write_text("a.txt", "x\n")
    assert signal.getsignal(signal.SIGTERM) is before
