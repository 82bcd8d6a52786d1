"""Where auvcli writes, through the real CLI (issue 22, rows T1-T6, T12, T21): ``init`` is all or
nothing and never replaces what is not a regular file; report folders keep the user's empty folders,
refuse another command's output without ``--force`` and refuse a bad ``--out`` before any work.

Expected outcomes are *analytic*: what the rules of README "Where auvcli writes" (and the module
docstring of :mod:`auvcli.output`) say must be on disk afterwards, and the project's exit statuses
(2 usage, 1 failed write).
"""

from __future__ import annotations

import errno
import json
import os
import socket
import stat
from pathlib import Path

import pytest

from auvcli.output.ownership import MARKER
from auvcli.output.temporaries import TMP_RECORD
from auvcli.resources import configs_dir

#: What ``auvcli init`` writes (relative paths).
INIT_FILES = ("auvcli.toml", "sweep.toml", "study.toml", "autopilot.toml", "vehicles/nps_auv_ii.toml",
              "missions/example.toml", "vehicles/remus100.toml", "remus100_scenario.toml")

EDITED = b"# my edited config\n"


def snapshot(folder: Path) -> dict[str, object]:
    """Every entry under ``folder``: relative path -> bytes (file), 'dir', ('link', target) or the file type."""
    out: dict[str, object] = {}
    for p in sorted(folder.rglob("*")):
        rel = p.relative_to(folder).as_posix()
        st = os.lstat(p)
        if stat.S_ISLNK(st.st_mode):
            out[rel] = ("link", os.readlink(p))
        elif stat.S_ISDIR(st.st_mode):
            out[rel] = "dir"
        elif stat.S_ISREG(st.st_mode):
            out[rel] = p.read_bytes()
        else:
            out[rel] = stat.S_IFMT(st.st_mode)
    return out


@pytest.fixture
def initialised(tmp_path, cli):
    """A folder after ``auvcli init`` whose auvcli.toml the user edited."""
    d = tmp_path / "d"
    assert cli("init", str(d)).code == 0
    (d / "auvcli.toml").write_bytes(EDITED)
    return d


def _fifo(path: Path) -> None:
    os.mkfifo(path)


def _socket(path: Path) -> None:
    s = socket.socket(socket.AF_UNIX, socket.SOCK_STREAM)
    try:
        s.bind(str(path))
    except OSError:
        pytest.skip("cannot bind a UNIX socket here (path too long?)")
    finally:
        s.close()


def _chardev(path: Path) -> None:
    try:
        os.mknod(path, 0o666 | stat.S_IFCHR, os.makedev(1, 3))
    except (PermissionError, OSError):
        pytest.skip("creating a device node needs root")


# ------------------------------------------------------------------ T1: nodes are never replaced


@pytest.mark.parametrize("make, name", [(_chardev, "auvcli.toml"), (_fifo, "sweep.toml"), (_socket, "sweep.toml")])
@pytest.mark.parametrize("force", [False, True])
def test_init_never_replaces_a_device_fifo_or_socket(initialised, cli, one_line_error, make, name, force):
    node = initialised / name
    node.unlink()
    make(node)
    before = snapshot(initialised)
    res = cli("init", str(initialised), *(["--force"] if force else []))
    one_line_error(res, 2, str(node), "never replaces devices")
    assert snapshot(initialised) == before, "nothing written, the node still a node"


# ------------------------------------------------------------------ T2: all or nothing


@pytest.mark.parametrize("blocker, needle", [("study.toml", "it is a folder"), ("vehicles", "not a folder")])
def test_init_refused_target_writes_nothing(initialised, cli, one_line_error, blocker, needle):
    # a folder named study.toml / a file named vehicles: refused before the edited auvcli.toml is touched
    p = initialised / blocker
    if blocker == "study.toml":
        p.unlink()
        p.mkdir()
    else:
        for name in ("nps_auv_ii.toml", "remus100.toml"):
            (p / name).unlink()
        p.rmdir()
        p.write_text("a file named vehicles\n")
    before = snapshot(initialised)
    one_line_error(cli("init", str(initialised), "--force"), 2, str(p), needle)
    assert snapshot(initialised) == before
    assert (initialised / "auvcli.toml").read_bytes() == EDITED


def test_init_full_disk_changes_nothing(initialised, cli, one_line_error, monkeypatch):
    before = snapshot(initialised)
    real, calls = os.fsync, []

    def full(fd):  # the disk fills up while the fifth file is written
        calls.append(fd)
        if len(calls) == 5:
            raise OSError(errno.ENOSPC, "No space left on device")
        return real(fd)

    monkeypatch.setattr(os, "fsync", full)
    one_line_error(cli("init", str(initialised), "--force"), 1, "No space left on device",
                   str(initialised / "vehicles" / "nps_auv_ii.toml"))
    assert snapshot(initialised) == before, "the edited auvcli.toml kept, no file written, no temporary left"


def test_init_failed_rename_takes_everything_back(initialised, cli, one_line_error, monkeypatch):
    before = snapshot(initialised)
    real, calls = os.rename, []

    def flaky(a, b):  # the 7th rename (the 4th file moved into place) fails: 3 files are already replaced
        calls.append((a, b))
        if len(calls) == 7:
            raise OSError(errno.EIO, "Input/output error", str(a))
        return real(a, b)

    monkeypatch.setattr(os, "rename", flaky)
    one_line_error(cli("init", str(initialised), "--force"), 1, "Input/output error", "autopilot.toml")
    assert len(calls) > 7, "the replaced files were put back"
    assert snapshot(initialised) == before


def test_init_into_a_new_folder_that_fails_leaves_no_folder(tmp_path, cli, one_line_error, monkeypatch):
    real, calls = os.fsync, []

    def full(fd):
        calls.append(fd)
        if len(calls) == 2:
            raise OSError(errno.ENOSPC, "No space left on device")
        return real(fd)

    monkeypatch.setattr(os, "fsync", full)
    one_line_error(cli("init", str(tmp_path / "new" / "d")), 1, "No space left on device", "sweep.toml")
    assert list(tmp_path.iterdir()) == []


# ------------------------------------------------------------------ T3: temporary names


def test_init_temporaries_never_touch_a_users_file(initialised, cli):
    # a user's file with the old fixed temporary name, a look-alike of the new one without a record,
    # and a stale staging folder of a dead process (pid that cannot exist) with its record
    user = initialised / "auvcli.toml.tmp-auvcli"
    user.write_bytes(b"mine\n")
    lookalike = initialised / ".auvcli-files.tmp-999999998-beef"
    lookalike.mkdir()
    (lookalike / "notes.txt").write_text("precious\n")
    stale = initialised / ".auvcli-files.tmp-999999999-deadbeef"
    stale.mkdir()
    (stale / TMP_RECORD).write_text(json.dumps({"tool": "auvcli", "pid": 999999999, "token": "deadbeef"}))
    res = cli("init", str(initialised), "--force")
    assert res.code == 0, res.stderr
    assert user.read_bytes() == b"mine\n"
    assert (lookalike / "notes.txt").read_text() == "precious\n"
    assert not stale.exists(), "the stale staging folder auvcli provably made is removed"
    assert (initialised / "auvcli.toml").read_bytes() == (configs_dir() / "paper.toml").read_bytes()
    names = sorted(p.name for p in initialised.iterdir())
    assert names == sorted(["auvcli.toml", "sweep.toml", "study.toml", "autopilot.toml", "remus100_scenario.toml",
                            "vehicles", "missions", user.name, lookalike.name]), names


# ------------------------------------------------------------------ T4: symlinked sub-folders


@pytest.mark.parametrize("force", [False, True])
def test_init_refuses_a_subfolder_linked_outside(tmp_path, cli, one_line_error, force):
    outside = tmp_path / "outside"
    outside.mkdir()
    (outside / "example.toml").write_bytes(b"the user's file elsewhere\n")
    d = tmp_path / "d"
    d.mkdir()
    (d / "missions").symlink_to(outside)
    one_line_error(cli("init", str(d), *(["--force"] if force else [])), 2, str(d / "missions"), "symbolic link")
    assert (outside / "example.toml").read_bytes() == b"the user's file elsewhere\n"
    assert sorted(p.name for p in d.iterdir()) == ["missions"]


# ------------------------------------------------------------------ T21: bad folder names


def test_init_bad_folder_is_one_line_exit_2(tmp_path, cli, one_line_error):
    one_line_error(cli("init", str(tmp_path / ("x" * 300))), 2, "init", "bytes long")
    (tmp_path / "dangling").symlink_to(tmp_path / "nowhere")
    one_line_error(cli("init", str(tmp_path / "dangling")), 2, "dangling", "symbolic link")
    (tmp_path / "f").write_text("a file\n")
    one_line_error(cli("init", str(tmp_path / "f")), 2, str(tmp_path / "f"), "not a folder")
    assert sorted(p.name for p in tmp_path.iterdir()) == ["dangling", "f"]


# ------------------------------------------------------------------ T12: --out before any work


class WorkStarted(Exception):
    """Raised by the first piece of work (loading the vehicle) in the tests below."""


#: An early expensive step of each report command (module, function), looked up when the command runs.
FIRST_WORK = {"sweep": ("auvcli.sweep.validate", "check_sweep"),
              "montecarlo": ("auvcli.montecarlo.chunks", "run_montecarlo_chunked"),
              "study": ("auvcli.study.run", "run_study"),
              "autopilot": ("auvcli.autopilot.study", "design_autopilot"),
              "follow": ("auvcli.mission.run", "run_follow")}


@pytest.fixture
def no_work(monkeypatch):
    """Any report command that starts its work (:data:`FIRST_WORK`) fails the test."""
    import importlib

    def refuse(*args, **kwargs):
        raise WorkStarted("work started before --out was checked")

    importlib.import_module("auvcli.autopilot.montecarlo")  # it imports design_autopilot: not the stand-in
    for module, name in FIRST_WORK.values():
        monkeypatch.setattr(importlib.import_module(module), name, refuse)


REPORT_COMMANDS = {
    "sweep": ["sweep", "--config", str(configs_dir() / "sweep.toml")],
    "montecarlo": ["montecarlo", "--samples", "2"],
    "study": ["study", "--config", str(configs_dir() / "study.toml")],
    "autopilot": ["autopilot", "--config", str(configs_dir() / "autopilot.toml")],
    "follow": ["follow"],
}


@pytest.mark.parametrize("target", ["fifo", "foreign folder"])
@pytest.mark.parametrize("command", sorted(REPORT_COMMANDS))
def test_bad_out_refused_before_any_work(tmp_path, cli, one_line_error, no_work, command, target):
    out = tmp_path / "out"
    if target == "fifo":
        os.mkfifo(out)
        needle = "FIFO"
    else:
        out.mkdir()
        (out / "thesis.tex").write_text("mine\n")
        needle = "not written by auvcli"
    one_line_error(cli(*REPORT_COMMANDS[command], "--out", str(out)), 2, "--out", str(out), needle)
    assert stat.S_ISFIFO(os.lstat(out).st_mode) if target == "fifo" else (out / "thesis.tex").is_file()


# ------------------------------------------------------------------ T6: another command's output


def _paper_output(folder: Path) -> Path:
    """A folder as `auvcli reproduce-paper` leaves it (marker naming the command and its files)."""
    import hashlib

    folder.mkdir()
    (folder / "checks.json").write_text("[]\n")
    marker = {"tool": "auvcli", "version": "0", "command": f"auvcli reproduce-paper --out {folder}",
              "created": "2026-01-01T00:00:00+00:00",
              "files": {"checks.json": hashlib.sha256(b"[]\n").hexdigest()}}
    (folder / MARKER).write_text(json.dumps(marker))
    return folder


def test_output_of_another_command_needs_force(tmp_path, cli, one_line_error, no_work):
    out = _paper_output(tmp_path / "paper")
    before = snapshot(out)
    one_line_error(cli("follow", "--out", str(out)), 2, "--out", str(out), "auvcli reproduce-paper", "--force")
    assert snapshot(out) == before


SHORT_MC = """[vehicle]
file = "{vehicle}"
water_density_kg_m3 = 1000.0

[simulation]
duration_s = 6.0
dt_s = 0.05

[[simulation.course]]
time_s = 1.0
heading_deg = 10.0
"""


@pytest.fixture
def short_mc(tmp_path):
    """``montecarlo`` arguments of a cheap run (2 samples of a 6 s manoeuvre)."""
    p = tmp_path / "short.toml"
    p.write_text(SHORT_MC.format(vehicle=(configs_dir() / "vehicles" / "nps_auv_ii.toml").as_posix()))
    return ["montecarlo", "--config", str(p), "--samples", "2"]


def test_another_commands_output_replaced_with_force(tmp_path, cli, short_mc):
    out = _paper_output(tmp_path / "paper")
    res = cli(*short_mc, "--out", str(out), "--force")
    assert res.code == 0, res.stderr
    assert json.loads((out / MARKER).read_text())["command"] == "montecarlo"
    assert not (out / "checks.json").exists() and (out / "results.csv").is_file()


# ------------------------------------------------------------------ T5: the user's empty folders


def test_rerun_keeps_and_names_the_users_empty_folders(tmp_path, cli, short_mc):
    out = tmp_path / "mc"
    assert cli(*short_mc, "--out", str(out)).code == 0
    (out / "notes").mkdir()
    (out / "drafts" / "later").mkdir(parents=True)
    res = cli(*short_mc, "--out", str(out))
    assert res.code == 0, res.stderr
    assert (out / "notes").is_dir() and (out / "drafts" / "later").is_dir(), "the user's folders are kept"
    assert "kept 2 empty folder(s) you added" in res.stderr and "notes/" in res.stderr, res.stderr
    assert "drafts/later/" in res.stderr, res.stderr
    assert sorted(p.name for p in tmp_path.iterdir()) == ["mc", "short.toml"], "no .old sibling left"


# ------------------------------------------------------------------ paths in messages; failed folder creation


def test_refusals_show_paths_relative_to_the_working_folder(tmp_path, monkeypatch, cli, one_line_error):
    """README: paths are shown relative to the current folder, also when the user named them absolute."""
    monkeypatch.chdir(tmp_path)
    res = cli("init", str(tmp_path / "d"))
    assert res.code == 0 and res.stdout.splitlines()[0].startswith("wrote d/auvcli.toml  ("), res.stdout
    res = cli("init", str(tmp_path / "d"))
    one_line_error(res, 2, "init: 'd/auvcli.toml' is an existing file")
    os.mkfifo(tmp_path / "f")
    res = cli("follow", "--out", str(tmp_path / "f"))
    one_line_error(res, 2, "--out: 'f' is a FIFO")
    assert str(tmp_path) not in res.stderr


def test_init_folder_that_cannot_be_created_is_a_failed_write(tmp_path, cli, one_line_error, monkeypatch):
    """A folder the file system refuses to create (read-only, EROFS) is a failed write: exit 1, one line naming
    it, nothing left behind. (Patched in-process: the tests run as root, for whom chmod 0o555 does not bind.)"""
    real = os.mkdir
    target = tmp_path / "ro" / "i6"

    def read_only(path, *args, **kwargs):
        if Path(path) == target:
            raise OSError(errno.EROFS, "Read-only file system", str(path))
        return real(path, *args, **kwargs)

    monkeypatch.setattr(os, "mkdir", read_only)
    one_line_error(cli("init", str(target)), 1, "init", str(target), "Read-only file system")
    assert list(tmp_path.iterdir()) == [], "the parent folder made for it is removed again"


def test_init_below_a_file_stays_a_usage_error(tmp_path, cli, one_line_error):
    """A refused target (a folder below a regular file: ENOTDIR) keeps exit 2."""
    (tmp_path / "file").write_text("a file\n")
    one_line_error(cli("init", str(tmp_path / "file" / "sub")), 2, "init", "Not a directory")
