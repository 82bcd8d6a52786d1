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
