"""Start-up: ``auvcli --help`` and ``auvcli trim --help`` load none of the heavy libraries (issue 13).

Each command imports the library code it needs when it runs; printing help must not import scipy,
pandas, matplotlib, python-control or numba. The check runs in a fresh interpreter (a subprocess),
so modules already loaded by the test session do not count.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

HEAVY = ("scipy", "pandas", "matplotlib", "control", "numba")
ROOT = Path(__file__).resolve().parents[2]

_WRAPPER = """
import contextlib, io, json, sys
from auvcli.cli import main
out = io.StringIO()
with contextlib.redirect_stdout(out):
    try:
        main(sys.argv[1:])
    except SystemExit as exc:
        code = exc.code
print(json.dumps({"code": code, "help": out.getvalue(), "modules": sorted(sys.modules)}))
"""


def _loaded(args: list[str]) -> dict:
    env = dict(os.environ, PYTHONPATH=str(ROOT) + os.pathsep + os.environ.get("PYTHONPATH", ""))
    proc = subprocess.run([sys.executable, "-c", _WRAPPER, *args], capture_output=True, text=True, env=env,
                          timeout=300, check=False)
    assert proc.returncode == 0, proc.stderr
    return json.loads(proc.stdout.strip().splitlines()[-1])


@pytest.mark.parametrize("args", [["--help"], ["trim", "--help"]])
def test_help_loads_no_heavy_library(args: list[str]) -> None:
    res = _loaded(args)
    assert res["code"] == 0  # analytic: --help exits 0
    assert "Usage: auvcli" in res["help"]  # the help was printed, so the commands were registered
    heavy = sorted({m.split(".")[0] for m in res["modules"]} & set(HEAVY))
    assert heavy == [], f"`auvcli {' '.join(args)}` imported {heavy}"


def test_python_m_auvcli_help_lists_every_command() -> None:
    env = dict(os.environ, PYTHONPATH=str(ROOT) + os.pathsep + os.environ.get("PYTHONPATH", ""))
    proc = subprocess.run([sys.executable, "-m", "auvcli", "--help"], capture_output=True, text=True, env=env,
                          timeout=300, check=False)
    assert proc.returncode == 0, proc.stderr
    for cmd in ("trim", "linearize", "design", "simulate", "sweep", "reproduce-paper", "bench"):
        assert cmd in proc.stdout  # regression: the commands registered on the app


_CONFIG_WRAPPER = """
import json, sys
from pathlib import Path
from auvcli.cli.app import figure_options, get_config
figure_options("png,svg", None)
cfg = get_config(Path(sys.argv[1]) if len(sys.argv) > 1 else None)
cfg.vehicle.load()
print(json.dumps(sorted(sys.modules)))
"""


@pytest.mark.parametrize("config", [None, "configs/paper.toml", "configs/autopilot.toml", "configs/study.toml",
                                    "configs/sweep.toml", "configs/missions/example.toml"])
def test_reading_a_config_loads_no_heavy_library(config) -> None:
    """analytic: a command reads its config and --format before its work, so neither may load
    pandas, matplotlib or SciPy: a bad config or option is refused before the heavy imports."""
    env = dict(os.environ, PYTHONPATH=str(ROOT) + os.pathsep + os.environ.get("PYTHONPATH", ""))
    args = [] if config is None else [str(ROOT / config)]
    proc = subprocess.run([sys.executable, "-c", _CONFIG_WRAPPER, *args], capture_output=True, text=True, env=env,
                          timeout=300, check=False, cwd=ROOT)
    assert proc.returncode == 0, proc.stderr
    heavy = sorted({m.split(".")[0] for m in json.loads(proc.stdout.strip().splitlines()[-1])} & set(HEAVY))
    assert heavy == [], f"reading {config or 'the default config'} imported {heavy}"


#: Spec modules of the sections the shipped paper config does not have ([mission], [sensors], [study],
#: [sweep], [autopilot], [limits]), the sliding-mode design and the linearisation (trim reads [design] but
#: designs nothing), the scenario batches (reading [simulation] needs only the profiles of simulate.profiles)
#: and tempfile (only probing a folder loads it).
_NOT_FOR_THE_PAPER_CONFIG = ("auvcli.config.sections.mission", "auvcli.mission.spec", "auvcli.config.sections.sensors",
                             "auvcli.simulate.sensor_spec", "auvcli.config.sections.study", "auvcli.study.spec",
                             "auvcli.config.sections.sweep", "auvcli.sweep.spec", "auvcli.config.sections.autopilot",
                             "auvcli.autopilot.spec", "auvcli.config.sections.limits", "auvcli.control.smc",
                             "auvcli.linearize", "auvcli.simulate.scenario", "tempfile")


def test_trim_loads_the_readers_of_its_config_sections_only() -> None:
    """analytic: ``trim`` with the shipped paper config (sections vehicle, operating_points, design, simulation,
    montecarlo) imports the readers of those sections and none of the others' spec modules (their defaults are
    read when first asked for); the same probe sees a config with [mission] load the mission reader."""
    res = _loaded(["trim", "--speed", "0.75"])
    assert res["code"] == 0, res
    mods = set(res["modules"])
    assert {"auvcli.config.sections.design", "auvcli.config.sections.simulation",
            "auvcli.config.sections.montecarlo"} <= mods
    assert sorted(mods & set(_NOT_FOR_THE_PAPER_CONFIG)) == []
    with_mission = _loaded(["trim", "--speed", "0.75", "--config", str(ROOT / "configs/missions/example.toml")])
    assert with_mission["code"] == 0, with_mission
    assert {"auvcli.config.sections.mission", "auvcli.mission.spec"} <= set(with_mission["modules"])


def test_paper_checks_load_no_scipy() -> None:
    """analytic: the paper checks' independent computations use NumPy/LAPACK only: no ``scipy.signal``
    (~1.5 s to import: loading it for a third opinion on eq. 23 would cost every `auvcli check` and
    `reproduce-paper` that much; the tests keep ``place_poles`` as that third opinion,
    tests/unit/test_consistency.py), and no SciPy at all in ``check --quick``: the eq. 5 evidence's
    exact attitude is Rodrigues' formula, not ``scipy.linalg.expm``, so neither SciPy's import nor
    its own BLAS threads (one LAPACK call wakes them to spin ~0.1 s of CPU) are paid."""
    res = _loaded(["check", "--quick"])
    assert res["code"] == 0, res
    assert [m for m in res["modules"] if m == "scipy" or m.startswith("scipy.")] == []
    assert "control" not in res["modules"]


def test_simulate_without_a_log_loads_neither_mcap_nor_pandas() -> None:
    """analytic: ``simulate --json`` without ``--out`` writes no log, so the MCAP writer and pandas
    behind it (~0.17 s of imports here) are not loaded; with ``--out`` they are (the same check
    would pass if nothing were ever loaded, so the second run proves the probe sees them)."""
    res = _loaded(["simulate", "--speed", "0.75", "--json"])
    assert res["code"] == 0, res
    assert not {"mcap", "pandas", "auvcli.logs.mcap_log"} & set(res["modules"])
    import tempfile

    with tempfile.TemporaryDirectory() as tmp:
        res = _loaded(["simulate", "--speed", "0.75", "--out", str(Path(tmp) / "run.mcap")])
    assert res["code"] == 0, res
    assert {"mcap", "auvcli.logs.mcap_log"} <= set(res["modules"])


def test_version_prints_the_package_metadata_version_cheaply() -> None:
    """analytic: ``auvcli --version`` prints the installed distribution's version, exits 0, loads nothing heavy."""
    from importlib.metadata import version

    res = _loaded(["--version"])
    assert res["code"] == 0
    assert res["help"] == f"auvcli {version('auvcli')}\n"
    heavy = sorted({m.split(".")[0] for m in res["modules"]} & set(HEAVY))
    assert heavy == [], f"`auvcli --version` imported {heavy}"


def test_no_help_text_refers_to_the_issue_tracker() -> None:
    """analytic: the help of the program and of every command (what users read) names no issue number."""
    import re

    import click
    import typer.main

    from auvcli.cli import load_commands

    root = typer.main.get_command(load_commands())
    ctx = click.Context(root, info_name="auvcli")
    pages = {"auvcli": root.get_help(ctx)}
    for name, sub in root.commands.items():
        pages[name] = sub.get_help(click.Context(sub, info_name=name, parent=ctx))
    assert len(pages) > 10
    bad = {name: [ln for ln in text.splitlines() if re.search(r"\bissues?\b", ln, re.I)]
           for name, text in pages.items()}
    assert {k: v for k, v in bad.items() if v} == {}


# ------------------------------------------------------------------ issue 26: only the named command's module

_HELP_ALL = """
import json, sys
import click, typer.main
from auvcli.cli import COMMANDS, load_commands
root = typer.main.get_command(load_commands())
ctx = click.Context(root, info_name="auvcli")
pages = {"": root.get_help(ctx) + "\\n"}
for name in COMMANDS:
    sub = root.commands[name]
    pages[name] = sub.get_help(click.Context(sub, info_name=name, parent=ctx)) + "\\n"
print(json.dumps(pages))
"""


def _help_of_every_command_loaded() -> dict:
    env = dict(os.environ, PYTHONPATH=str(ROOT) + os.pathsep + os.environ.get("PYTHONPATH", ""))
    proc = subprocess.run([sys.executable, "-c", _HELP_ALL], capture_output=True, text=True, env=env, timeout=300,
                          check=False)
    assert proc.returncode == 0, proc.stderr
    return json.loads(proc.stdout)


def test_every_help_page_is_the_one_of_the_whole_program() -> None:
    """analytic: a run imports the module of the command it names only; the program's help (which
    lists every command) and each command's help, each printed by a fresh process, are byte-identical
    to the pages of the app with every command registered (the program as it was before the lazy
    loading), and the fresh ``trim --help`` loaded no other command's module."""
    from auvcli.cli import COMMANDS

    want = _help_of_every_command_loaded()
    for name in ["", *COMMANDS]:
        res = _loaded([name, "--help"] if name else ["--help"])
        assert res["code"] == 0
        assert res["help"] == want[name], name
        if name == "trim":
            assert [m for m in res["modules"] if m.startswith("auvcli.cli.cmd_")] == ["auvcli.cli.cmd_trim"]


_TWO_RUNS = """
import contextlib, io, json
from auvcli.cli import main
pages = []
for args in (["trim", "--speed", "0.75"], ["--help"]):
    out = io.StringIO()
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(io.StringIO()):
        try:
            main(args)
        except SystemExit:
            pass
    pages.append(out.getvalue())
print(json.dumps(pages[1]))
"""


def test_help_after_a_command_in_the_same_process_lists_the_commands_in_order() -> None:
    """analytic: a command run first in a fresh process (its module registered first) does not move
    in the program's help printed next by the same process."""
    from auvcli.cli import COMMANDS

    env = dict(os.environ, PYTHONPATH=str(ROOT) + os.pathsep + os.environ.get("PYTHONPATH", ""))
    proc = subprocess.run([sys.executable, "-c", _TWO_RUNS], capture_output=True, text=True, env=env, timeout=300,
                          check=False)
    assert proc.returncode == 0, proc.stderr
    text = json.loads(proc.stdout)
    assert text == _help_of_every_command_loaded()[""]
    listed = [ln.split()[0] for ln in text.split("Commands:")[1].splitlines() if ln.startswith("  ")]
    assert listed == list(COMMANDS)  # regression: the order of COMMANDS (the modules' order before)


@pytest.mark.parametrize("word, message", [
    ("nosuch", "auvcli: error: No such command 'nosuch'.\n"),
    ("trm", "auvcli: error: No such command 'trm'. Did you mean 'trim'?\n"),
])
def test_unknown_command_message_names_the_close_command(cli, word, message) -> None:
    """regression (the messages before the lazy loading): an unknown command is looked up among all."""
    res = cli(word)
    assert (res.code, res.stdout, res.stderr) == (2, "", message)


#: What ``trim`` and ``design`` must not load: other commands' modules, the heavy libraries, pydantic
#: (typer's coercion, replaced by auvcli.cli.fastparams), the report, log and study code.
_NOT_FOR_TRIM_DESIGN = ("scipy", "pandas", "matplotlib", "control", "numba", "pydantic", "mcap", "auvcli.report",
                        "auvcli.logs.mcap_log", "auvcli.simulate.fused", "auvcli.montecarlo.run")


@pytest.mark.parametrize("args, own", [(["trim", "--speed", "0.75"], "cmd_trim"),
                                       (["design", "--speed", "0.75"], "cmd_design")])
def test_trim_and_design_load_only_what_they_use(args, own) -> None:
    """analytic: ``trim`` and ``design`` (NumPy computations) import neither the other commands nor
    SciPy, pandas, Matplotlib, python-control, numba or pydantic; the same probe sees
    ``check --quick`` load pandas, so it would see these modules were they loaded."""
    res = _loaded(args)
    assert res["code"] == 0, res
    mods = res["modules"]
    assert [m for m in mods if m.startswith("auvcli.cli.cmd_")] == [f"auvcli.cli.{own}"]
    bad = sorted(m for m in mods if any(m == h or m.startswith(h + ".") for h in _NOT_FOR_TRIM_DESIGN))
    assert bad == [], f"`auvcli {' '.join(args)}` imported {bad}"
    assert "pandas" in _loaded(["check", "--quick"])["modules"]

