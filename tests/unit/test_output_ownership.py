"""Ownership rules of auvcli.output (issue 10, rows 1-5, 6, 13): never destroy what is not ours.

Expected outcomes are *analytic*: what the ownership rules in the module docstring of
:mod:`auvcli.output` (and README "Where auvcli writes") say must be on disk afterwards.
"""

from __future__ import annotations

import errno
import json
import os
import stat
from pathlib import Path

import pytest

from auvcli.errors import OutputError, UsageError
from auvcli.output.atomic import atomic_file, write_text_atomic
from auvcli.output.folder import OutputDir
from auvcli.output.ownership import MARKER
from auvcli.output.paths import check_file_target, note_input
from auvcli.output.temporaries import TMP_RECORD


def listing(folder: Path) -> list[str]:
    return sorted(str(p.relative_to(folder)) for p in folder.rglob("*"))


def _device(tmp_path: Path) -> Path:
    """A character device node like /dev/null (1, 3) inside tmp_path (needs root)."""
    node = tmp_path / "null"
    try:
        os.mknod(node, 0o666 | stat.S_IFCHR, os.makedev(1, 3))
    except (PermissionError, OSError):
        pytest.skip("creating a device node needs root")
    return node


def _fifo(tmp_path: Path) -> Path:
    f = tmp_path / "fifo"
    os.mkfifo(f)
    return f


# ------------------------------------------------------------------ row 1: devices, FIFOs


@pytest.mark.parametrize("make", [_device, _fifo])
@pytest.mark.parametrize("force", [False, True])
def test_single_file_never_replaces_device_or_fifo(tmp_path, make, force):
    node = make(tmp_path)
    mode = os.lstat(node).st_mode
    with pytest.raises(UsageError, match="never replaces devices"):
        check_file_target(node, force=force)
    with pytest.raises(UsageError):
        with atomic_file(node, "wb", force=force) as fh:
            fh.write(b"x")
    with pytest.raises(UsageError):  # internal writes (force=None) refuse them too
        write_text_atomic(node, "x")
    assert os.lstat(node).st_mode == mode, "the node must still be the same kind of file"
    assert sorted(p.name for p in tmp_path.iterdir()) == [node.name], "no temporary left"


@pytest.mark.parametrize("make", [_device, _fifo])
def test_output_folder_never_replaces_device_or_fifo_even_with_force(tmp_path, make):
    node = make(tmp_path)
    mode = os.lstat(node).st_mode
    with pytest.raises(UsageError, match="never replaces devices"):
        with OutputDir(node, force=True) as od:
            od.write_text("a.txt", "x")
    assert os.lstat(node).st_mode == mode
    assert sorted(p.name for p in tmp_path.iterdir()) == [node.name]


# ------------------------------------------------------------------ row 2: user's regular file


def test_existing_file_needs_force(tmp_path):
    f = tmp_path / "notes.txt"
    f.write_text("precious\n")
    with pytest.raises(UsageError, match="--force"):
        check_file_target(f, force=False)
    with pytest.raises(UsageError, match="--force"):
        with atomic_file(f, force=False) as fh:
            fh.write("new")
    assert f.read_text() == "precious\n"
    with atomic_file(f, force=True) as fh:
        fh.write("new\n")
    assert f.read_text() == "new\n"
    assert listing(tmp_path) == ["notes.txt"]


def test_symlink_output_file_force_replaces_link_not_target(tmp_path):
    real = tmp_path / "real.txt"
    real.write_text("keep\n")
    link = tmp_path / "link.mcap"
    link.symlink_to(real)
    with pytest.raises(UsageError, match="symbolic link"):
        check_file_target(link, force=False)
    with atomic_file(link, force=True) as fh:
        fh.write("new\n")
    assert not link.is_symlink() and link.read_text() == "new\n"
    assert real.read_text() == "keep\n"


# ------------------------------------------------------------------ row 3: user's files in our folder


def test_user_file_in_earlier_output_is_kept_and_named(tmp_path, capsys):
    out = tmp_path / "r"
    with OutputDir(out) as od:
        od.write_text("a.txt", "first\n")
        od.write_text("sub/b.txt", "first\n")
    (out / "notes.txt").write_text("precious\n")
    (out / "sub" / "mine.png").write_bytes(b"png")
    with OutputDir(out) as od:
        od.write_text("a.txt", "second\n")
    assert (out / "notes.txt").read_text() == "precious\n", "the user's file must survive the re-run"
    assert (out / "sub" / "mine.png").read_bytes() == b"png"
    assert (out / "a.txt").read_text() == "second\n"
    assert not (out / "sub" / "b.txt").exists(), "files of the earlier output that are not re-made go"
    err = capsys.readouterr().err
    assert "kept 2 file(s) you added" in err and "notes.txt" in err and "sub/mine.png" in err, err
    assert sorted(p.name for p in tmp_path.iterdir()) == ["r"], "no .old/.tmp sibling left"
    # the user's files are still the user's on the next run (not listed in the marker)
    marker = json.loads((out / MARKER).read_text())
    assert "notes.txt" not in marker["files"] and "a.txt" in marker["files"]
    with OutputDir(out) as od:
        od.write_text("a.txt", "third\n")
    assert (out / "notes.txt").read_text() == "precious\n"


def test_user_changed_file_or_name_clash_refused_without_force(tmp_path):
    out = tmp_path / "r"
    with OutputDir(out) as od:
        od.write_text("a.txt", "first\n")
    (out / "a.txt").write_text("edited by the user\n")
    with pytest.raises(UsageError, match="you changed 1 file.*a.txt"):
        with OutputDir(out) as od:
            od.write_text("a.txt", "second\n")
    assert (out / "a.txt").read_text() == "edited by the user\n"
    with OutputDir(out, force=True) as od:
        od.write_text("a.txt", "second\n")
    assert (out / "a.txt").read_text() == "second\n"
    (out / "b.txt").write_text("user's b\n")  # a user's file with the name of a new output file
    with pytest.raises(UsageError, match="you added have the names of new output files: b.txt"):
        with OutputDir(out) as od:
            od.write_text("a.txt", "third\n")
            od.write_text("b.txt", "auvcli's b\n")
    assert (out / "b.txt").read_text() == "user's b\n" and (out / "a.txt").read_text() == "second\n"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["r"]


def test_marker_without_file_list_is_not_trusted(tmp_path):
    out = tmp_path / "r"
    out.mkdir()
    (out / MARKER).write_text(json.dumps({"tool": "auvcli"}))  # an older auvcli: no "files"
    (out / "notes.txt").write_text("precious\n")
    with pytest.raises(UsageError, match="older auvcli"):
        with OutputDir(out) as od:
            od.write_text("a.txt", "x")
    assert (out / "notes.txt").read_text() == "precious\n"


# ------------------------------------------------------------------ row 4: cwd and inputs


def test_folder_holding_cwd_is_never_replaced(tmp_path, monkeypatch):
    work = tmp_path / "work"
    work.mkdir()
    (work / "my.toml").write_text("x = 1\n")
    monkeypatch.chdir(work)
    for target in ("../work", str(work), ".."):
        with pytest.raises(UsageError, match="current working folder|not allowed"):
            with OutputDir(target, force=True) as od:
                od.write_text("a.txt", "x")
    assert listing(tmp_path) == ["work", "work/my.toml"]


def test_folder_holding_an_input_is_never_replaced(tmp_path, monkeypatch):
    import auvcli.output.paths as output

    monkeypatch.setattr(output, "_INPUTS", set())
    d = tmp_path / "cfgs"
    d.mkdir()
    cfg = d / "my.toml"
    cfg.write_text("x = 1\n")
    note_input(cfg)
    with pytest.raises(UsageError, match="input file"):
        with OutputDir(d, force=True) as od:
            od.write_text("a.txt", "x")
    with pytest.raises(UsageError, match="in use by this run"):
        check_file_target(cfg, force=True)
    assert cfg.read_text() == "x = 1\n"


def test_loading_a_config_records_it_as_input(tmp_path, monkeypatch):
    import auvcli.output.paths as output
    from auvcli.config.reader import load_toml

    monkeypatch.setattr(output, "_INPUTS", set())
    f = tmp_path / "c.toml"
    f.write_text("a = 1\n")
    load_toml(f)
    assert os.path.realpath(f) in output._INPUTS


# ------------------------------------------------------------------ row 5: stale temporaries


def test_lookalike_temp_folder_without_record_is_kept(tmp_path):
    user = tmp_path / ".r.tmp-99999-abcd"
    user.mkdir()
    (user / "mine.txt").write_text("precious\n")
    forged = tmp_path / ".r.tmp-999999998-beef"  # a record that does not match its name
    forged.mkdir()
    (forged / TMP_RECORD).write_text(json.dumps({"tool": "auvcli", "pid": 1, "token": "beef"}))
    with OutputDir(tmp_path / "r") as od:
        od.write_text("a.txt", "x")
    assert (user / "mine.txt").read_text() == "precious\n"
    assert forged.is_dir()


def test_temp_folder_carries_ownership_record(tmp_path):
    with OutputDir(tmp_path / "r") as od:
        rec = json.loads((od.tmp / TMP_RECORD).read_text())
        assert rec["tool"] == "auvcli" and rec["pid"] == os.getpid() and od.tmp.name.endswith(rec["token"])
    assert not (tmp_path / "r" / TMP_RECORD).exists(), "the record is not part of the output"


# ------------------------------------------------------------------ row 6: full disk


def test_enospc_inside_block_is_one_line_output_error(tmp_path, monkeypatch):
    out = tmp_path / "r"
    with OutputDir(out) as od:
        od.write_text("a.txt", "first\n")

    def full(self, *a, **k):
        raise OSError(errno.ENOSPC, "No space left on device", str(self))

    with pytest.raises(OutputError) as ei:
        with OutputDir(out) as od:
            monkeypatch.setattr(Path, "write_bytes", full)
            od.write_bytes("fig.png", b"x")
    msg = str(ei.value)
    assert "No space left on device" in msg and repr(str(out)) in msg and "\n" not in msg, msg
    assert ei.value.exit_code == 1
    monkeypatch.undo()
    assert (out / "a.txt").read_text() == "first\n", "earlier output untouched"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["r"], "nothing half-written beside it"


def test_enospc_in_atomic_file_leaves_nothing(tmp_path):
    target = tmp_path / "run.mcap"
    with pytest.raises(OutputError, match="No space left"):
        with atomic_file(target, "wb", force=False) as fh:
            fh.write(b"partial")
            raise OSError(errno.ENOSPC, "No space left on device")
    assert listing(tmp_path) == []


def test_tmpfs_really_full(tmp_path):
    """The same on a real full file system (a 64 kB tmpfs; skipped where mounting is not allowed)."""
    import subprocess

    mnt = tmp_path / "full"
    mnt.mkdir()
    if subprocess.run(["mount", "-t", "tmpfs", "-o", "size=64k", "tmpfs", str(mnt)],
                      capture_output=True).returncode != 0:
        pytest.skip("mounting a tmpfs is not permitted here")
    try:
        out = mnt / "r"
        with OutputDir(out) as od:
            od.write_text("a.txt", "first\n")
        with pytest.raises(OutputError, match="No space left"):
            with OutputDir(out) as od:
                od.write_bytes("big.bin", b"\0" * 200_000)
        assert listing(mnt) == ["r", f"r/{MARKER}", "r/a.txt"]
        assert (out / "a.txt").read_text() == "first\n"
    finally:
        subprocess.run(["umount", str(mnt)], capture_output=True)


# ------------------------------------------------------------------ row 13: long names


def test_name_longer_than_name_max_is_usage_error(tmp_path):
    name = "r" * 300
    with pytest.raises(UsageError, match="300 bytes long"):
        with OutputDir(tmp_path / name) as od:
            od.write_text("a.txt", "x")
    with pytest.raises(UsageError, match="305 bytes long"):
        check_file_target(tmp_path / (name + ".mcap"))
    assert listing(tmp_path) == []


def test_legal_240_char_name_works(tmp_path):
    name = "r" * 240
    with OutputDir(tmp_path / name) as od:
        assert len(od.tmp.name.encode()) <= 255
        od.write_text("a.txt", "x")
    with OutputDir(tmp_path / name) as od:  # re-run: the "old" sibling is legal too
        od.write_text("a.txt", "y")
    assert (tmp_path / name / "a.txt").read_text() == "y"
    f = tmp_path / ("m" * 250 + ".mcap")
    write_text_atomic(f, "x")
    assert f.read_text() == "x"
    assert sorted(p.name for p in tmp_path.iterdir()) == sorted([name, f.name])


# ------------------------------------------------------------------ issue 22 T5, T6: empty folders, other commands


def test_users_empty_folders_are_kept_and_named(tmp_path, capsys):
    out = tmp_path / "r"
    with OutputDir(out, command="follow") as od:
        od.write_text("a.txt", "first\n")
        od.write_text("sub/b.txt", "first\n")
        od.write_text("gone/c.txt", "first\n")
    (out / "mine").mkdir()
    (out / "sub" / "empty").mkdir()
    (out / "figs").mkdir()  # the new output has a folder of that name: the user's empty one is merged into it
    (out / "gone" / "c.txt").unlink()  # a folder auvcli wrote into, emptied by the user: not the user's
    capsys.readouterr()
    with OutputDir(out, command="follow") as od:
        od.write_text("a.txt", "second\n")
        od.write_text("sub/b.txt", "second\n")
        od.write_text("figs/f.png", "png\n")
    assert (out / "mine").is_dir() and (out / "sub" / "empty").is_dir() and (out / "figs" / "f.png").is_file()
    assert not (out / "gone").exists()
    err = capsys.readouterr().err
    assert "kept 3 empty folder(s) you added" in err and "mine/" in err and "sub/empty/" in err, err
    assert sorted(p.name for p in tmp_path.iterdir()) == ["r"], "no .old sibling left"


def test_users_empty_folder_with_the_name_of_a_new_file_is_refused(tmp_path):
    out = tmp_path / "r"
    with OutputDir(out) as od:
        od.write_text("a.txt", "first\n")
    (out / "b.txt").mkdir()
    with pytest.raises(UsageError, match="you added have the names of new output files: b.txt"):
        with OutputDir(out) as od:
            od.write_text("b.txt", "auvcli's b\n")
    assert (out / "b.txt").is_dir()


def test_output_of_another_command_is_replaced_only_with_force(tmp_path):
    out = tmp_path / "r"
    with OutputDir(out, command="auvcli reproduce-paper --out r") as od:
        od.write_text("checks.json", "[]\n")
    with pytest.raises(UsageError, match=r"holds the output of `auvcli reproduce-paper`.*`auvcli follow`.*--force"):
        OutputDir(out, command="follow").precheck()
    with pytest.raises(UsageError, match="reproduce-paper"):
        with OutputDir(out, command="follow") as od:
            od.write_text("metrics.csv", "x\n")
    assert sorted(p.name for p in out.iterdir()) == [MARKER, "checks.json"]
    OutputDir(out, command="reproduce-paper").precheck()  # the same command: fine
    OutputDir(out, command="auvcli.reproduce_paper (Python API)").precheck()  # and its Python API function
    OutputDir(out).precheck()  # a writer that does not say its command: the marker is not compared
    with OutputDir(out, force=True, command="follow") as od:
        od.write_text("metrics.csv", "x\n")
    assert json.loads((out / MARKER).read_text())["command"] == "follow"
    assert sorted(p.name for p in out.iterdir()) == [MARKER, "metrics.csv"]


def test_file_set_never_deletes_a_replaced_file_it_cannot_put_back(tmp_path, monkeypatch):
    from auvcli.output.fileset import write_file_set

    d = tmp_path / "d"
    write_file_set(d, [("a.toml", b"first\n"), ("b.toml", b"first\n")])
    (d / "a.toml").write_bytes(b"edited\n")
    real = os.rename

    def broken(a, b):  # placing b.toml fails, and so does putting the user's a.toml back
        if str(b).endswith("b.toml") and ".old" not in str(b) or ".old" in str(a):
            raise OSError(errno.EIO, "Input/output error", str(a))
        return real(a, b)

    monkeypatch.setattr(os, "rename", broken)
    with pytest.raises(OutputError, match=r"b.toml.*Input/output error; the files it replaced are in") as exc:
        write_file_set(d, [("a.toml", b"second\n"), ("b.toml", b"second\n")], force=True)
    kept = Path(str(exc.value).split("are in ")[1].strip("'")) / "a.toml"
    assert kept.read_bytes() == b"edited\n", "the user's edit survives"
    assert not (kept.parent.parent / TMP_RECORD).exists(), "not removable as a stale temporary"


@pytest.mark.parametrize("spelling", ["r/../r", "r/./r/..", "link/r"])
def test_out_named_through_itself_or_a_link_replaces_the_one_folder(tmp_path, monkeypatch, spelling):
    """``--out r/../r`` names the folder through itself: the swap renamed ``r`` aside and then found
    no ``r/..`` to put the new output in, leaving the earlier output and the user's files in a
    hidden ``.r.old-*`` sibling (exit 1, "the earlier output is unchanged"). The path's folders are
    now read on disk first; a link to the parent folder reaches the same place."""
    monkeypatch.chdir(tmp_path)
    (tmp_path / "link").symlink_to(tmp_path, target_is_directory=True)
    with OutputDir("r", command="follow") as od:
        od.write_text("a.txt", "first\n")
    (tmp_path / "r" / "notes.txt").write_text("mine\n")
    with OutputDir(spelling, command="follow") as od:
        od.write_text("a.txt", "second\n")
    assert (tmp_path / "r" / "a.txt").read_text() == "second\n"
    assert (tmp_path / "r" / "notes.txt").read_text() == "mine\n"  # the user's file, carried over
    assert sorted(p.name for p in tmp_path.iterdir()) == ["link", "r"], "no hidden sibling left"
