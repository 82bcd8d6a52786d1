"""``auvcli.cli.fastparams``: plain option values read without pydantic give typer's own results (analytic:
the same conversion), and every other value takes typer's own path (its messages)."""

from __future__ import annotations

import os
import sys
from pathlib import Path

import pytest

from auvcli.cli import fastparams
from auvcli.cli.fastparams import SLOW, fast_path, fast_value

NUMBERS = ["0.75", "-0.5", "+1.5", "1e3", "1E-3", ".5", "5.", "007", "0", "-0", "12345678901234567890",
           "1e400", "-1e-400", "3.141592653589793238462643383279", "1.5e+2", "2.0", "10", "-7"]
NOT_FAST = ["abc", "", " 1", "1 ", "1_0", "0x10", "inf", "nan", "１", "1e", "e5", "1.2.3", "--1", "1" * 101]


def _typer(annotation, value):
    """Typer's own coercion of ``value`` for a plain ``annotation`` (its pydantic adapter)."""
    from typer._adapters import try_build_adapter
    from typer.models import OptionInfo

    return try_build_adapter(annotation, OptionInfo()).validate_python(value)


@pytest.mark.parametrize("annotation", [float, int])
def test_numbers_read_as_typer_reads_them(annotation):
    fast = 0
    for text in NUMBERS + NOT_FAST:
        got = fast_value(annotation, text)
        if got is SLOW:
            continue
        fast += 1
        want = _typer(annotation, text)
        assert type(got) is type(want) and repr(got) == repr(want), (text, got, want)
    assert fast >= {float: 15, int: 6}[annotation]  # regression: the common forms take the fast path
    for text in NOT_FAST:  # analytic: none of these is in the fast path's grammar
        assert fast_value(annotation, text) is SLOW, text


def test_other_values_and_types_take_typers_path():
    assert fast_value(float, 3) == 3.0 == _typer(float, 3)
    assert isinstance(fast_value(float, 3), float) and isinstance(_typer(float, 3), float)
    assert fast_value(str, "x y") == _typer(str, "x y") == "x y"
    assert fast_value(bool, True) is True and fast_value(bool, "yes") is SLOW
    assert fast_value(int, "1.5") is SLOW and fast_value(int, 2.0) is SLOW
    assert fast_value(str, None) is SLOW and fast_value(complex, "1") is SLOW


def test_paths_read_as_typer_reads_them(tmp_path):
    f = tmp_path / "a.toml"
    f.write_text("x = 1\n")
    for value in (str(f), str(tmp_path), str(tmp_path / "missing.toml"), "", ".", "a//b/", f):
        got = fast_path(value)
        assert got == _typer(Path, value) and isinstance(got, Path), value
    assert fast_path(3) is SLOW and fast_path("a\x00b") is SLOW


@pytest.mark.skipif(sys.platform == "win32" or os.geteuid() == 0, reason="root reads any file")
def test_an_unreadable_file_takes_typers_path_and_message(tmp_path):
    f = tmp_path / "secret.toml"
    f.write_text("x = 1\n")
    f.chmod(0)
    try:
        assert fast_path(str(f)) is SLOW
    finally:
        f.chmod(0o600)


def test_every_option_of_the_cli_is_read_as_typer_reads_it():
    """analytic: for every option of every command, a sample value converts to typer's own result."""
    import typer.main

    from auvcli.cli import load_commands

    assert fastparams.install()  # the typer installed is the one whose internals are known
    root = typer.main.get_command(load_commands())
    sample = {float: "0.75", int: "7", str: "tanh", bool: True, Path: "configs/paper.toml"}
    plain = 0
    for cmd in root.commands.values():
        for p in cmd.params:
            d = p.type_descriptor
            if not fastparams._plain(d):
                continue
            plain += 1
            rp = p.get_runtime_param()
            assert type(rp).__name__ == "FastRuntimeParam"
            value = sample[d.annotation]
            assert rp.coerce(value, param=p, ctx=None) == _typer(d.annotation, value), (cmd.name, p.name)
    assert plain >= 50  # regression: the commands' options are plain ones
