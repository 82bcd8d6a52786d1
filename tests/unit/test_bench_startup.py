"""``auvcli.benchmark.startup``: the report's structure and arithmetic (never its speed)."""

from __future__ import annotations

import pytest

from auvcli.benchmark import startup


def test_run_startup_reports_each_command_against_its_floor():
    res = startup.run_startup(repeat=2, commands={"--version": "numpy"})
    r = res["commands"]["--version"]
    assert r["floor"] == "numpy" and r["target"] == startup.TARGET_RATIO
    for k in ("cpu_s", "wall_s", "floor_cpu_s", "floor_wall_s", "ratio_cpu"):
        assert r[k] > 0, k  # analytic: every process takes some time
    assert r["met"] == (r["ratio_cpu"] <= startup.TARGET_RATIO)  # analytic: the verdict is the ratio's
    assert res["repeat"] == 2 and "load_average" in res["machine"]
    text = startup.startup_markdown(res)
    assert text.startswith("| command | floor |") and "| auvcli --version | numpy |" in text


def test_every_command_has_a_floor():
    assert set(startup.COMMANDS.values()) <= set(startup.FLOORS)  # analytic: run_startup looks each up


def test_a_failing_command_ends_the_benchmark_with_its_message():
    with pytest.raises(RuntimeError, match="no-such-command"):
        startup.run_startup(repeat=1, commands={"no-such-command": "numpy"})


def test_the_typer_floor_parses_its_option_without_pydantic(tmp_path):
    """analytic: the typer floors parse ``trim --speed 0.75`` (they print 0.75) the way the program
    does, through auvcli.cli.fastparams, so pydantic is not loaded (it would add ~50 ms no command
    pays); the same probe shows pydantic loaded when the floor skips fastparams."""
    import subprocess
    import sys

    probe = "\nimport sys\nprint('pydantic' in sys.modules)\n"
    for name in startup.FLOORS:
        if "typer" not in name:
            continue
        src = startup.floor_program(name)
        path = tmp_path / "floor.py"
        path.write_text(src + probe)
        out = subprocess.run([sys.executable, str(path)], capture_output=True, text=True, check=True).stdout
        assert out.split() == ["0.75", "False"], (name, out)
    path.write_text(src.replace("assert _fp.install()", "pass") + probe)
    out = subprocess.run([sys.executable, str(path)], capture_output=True, text=True, check=True).stdout
    assert out.split() == ["0.75", "True"], out
