"""A user's law file as the user sees it (new-user trial, items 2, 4, 5, 6, 9, 15, 17, 18): the file (and a folder
holding it) is an input in use, refused as --out even with --force and named on stderr, relative; a compiled law
indexing out of range is one line; a run names its law in the log; the linear plant's loop is named; names
differ from the shipped ones in more than case; a print in the law leaves --json valid; the Python API takes
``laws="smc"`` and a class.
"""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from auvcli.vehicle.plant import numba_available

pytestmark = pytest.mark.skipif(not numba_available(), reason="numba not installed")

EXAMPLE = Path(__file__).resolve().parents[2] / "examples" / "heading_pd.py"


@pytest.fixture
def lawdir(tmp_path, monkeypatch):
    """The working folder ``tmp_path`` with ``lawdir/heading_pd.py`` (the example) and the user's ``readme.txt``."""
    monkeypatch.chdir(tmp_path)
    d = tmp_path / "lawdir"
    d.mkdir()
    (d / "heading_pd.py").write_bytes(EXAMPLE.read_bytes())
    (d / "readme.txt").write_text("mine\n")
    return d


SPEC = "lawdir/heading_pd.py:HeadingPD"
COMMANDS = {
    "simulate": ("simulate", "--speed", "1.5", "--laws", SPEC),
    "follow": ("follow", "--laws", f"smc,{SPEC}"),
    "autopilot": ("autopilot", "--laws", f"tanh,{SPEC}"),
    "montecarlo": ("montecarlo", "--autopilot", "coupled", "--samples", "2", "--laws", SPEC),
}


@pytest.mark.parametrize("command", sorted(COMMANDS))
def test_the_law_folder_is_refused_as_out_even_with_force(cli, one_line_error, lawdir, command):
    """--out the folder holding the law file, with --force: one line naming the input, nothing touched."""
    before = {p.name: p.read_bytes() for p in lawdir.iterdir()}
    one_line_error(cli(*COMMANDS[command], "--out", "lawdir", "--force"), 2, "'lawdir'", "input file",
                   "'lawdir/heading_pd.py'", "even with --force")
    assert {p.name: p.read_bytes() for p in lawdir.iterdir()} == before


def test_the_law_file_is_refused_as_the_out_file_even_with_force(cli, one_line_error, lawdir):
    before = (lawdir / "heading_pd.py").read_bytes()
    one_line_error(cli(*COMMANDS["simulate"], "--out", "lawdir/heading_pd.py", "--force"), 2,
                   "'lawdir/heading_pd.py'", "input file", "itself")
    assert (lawdir / "heading_pd.py").read_bytes() == before


@pytest.mark.slow
def test_the_law_file_is_named_on_stderr_and_in_the_json_relative(cli, lawdir):
    res = cli(*COMMANDS["simulate"], "--json")
    assert res.code == 0, res.stderr
    assert "auvcli: law: lawdir/heading_pd.py (HeadingPD, your yaw law)\n" in res.stderr
    assert "auvcli: config: configs/paper.toml" in res.stderr  # with the other files read
    assert json.loads(res.stdout)["user_law"]["file"] == "lawdir/heading_pd.py"


def test_the_log_and_its_figures_name_the_law(cli, lawdir):
    """The log's run record carries the law's name and a label naming it (the figures' title: auvcli plot)."""
    from auvcli.logs.read import read_log
    from auvcli.report.run_figures import title

    res = cli(*COMMANDS["simulate"], "--out", "run.mcap")
    assert res.code == 0, res.stderr
    log = read_log("run.mcap")
    run = log.metadata["run"]
    assert run["law"] == "HeadingPD" and run["label"] == "u0=1.5 HeadingPD"
    assert "HeadingPD" in title(log) and "tanh" not in title(log)


def test_the_linear_plant_is_refused_for_a_users_law(cli, one_line_error, lawdir):
    """The law reads the 12-state x; the linear yaw model has 3 states (v r psi): x[5] would index past them (the
    compiled law read beyond the array, bounds-checked it raised a traceback). One line, exit 2."""
    one_line_error(cli(*COMMANDS["simulate"], "--plant", "linear", "--json"), 2, "lawdir/heading_pd.py:HeadingPD",
                   "12-state", "--plant linear", "--plant nonlinear")


def test_a_loop_with_a_block_on_the_numpy_loop_names_the_numpy_loop():
    """A compiled law in a loop of which a block has no compiled form (the linear plant) flies the NumPy loop."""
    import auvcli
    from auvcli.config.sections.design import design_spec
    from auvcli.control.design_stage import design_at_speeds
    from auvcli.simulate.blocks.user_law import COMPILED, NUMPY, loop_backend
    from auvcli.simulate.pipeline import manoeuvre_loop

    cfg = auvcli.load_config()
    params, sim = cfg.vehicle.load(), cfg.section("simulation")
    des = design_at_speeds(params, [1.5], design_spec(cfg, command="simulate"))
    loops = {p: manoeuvre_loop(params, des.trim, des.law, sim, switching=["tanh"], plant=p)[0]
             for p in ("linear", "nonlinear")}
    assert loop_backend(loops["linear"], COMPILED) == NUMPY
    assert loop_backend(loops["nonlinear"], COMPILED) == COMPILED and loop_backend(loops["nonlinear"], NUMPY) == NUMPY


def test_an_index_out_of_range_in_flight_is_one_line(cli, one_line_error, lawdir):
    """memory = 1 and m[100000] written once t > 100 s (past the check at trim): the compiled law is bounds-checked,
    so the run stops with one line naming the law and the lengths allowed, exit 2 (not exit 0, not a traceback)."""
    (lawdir / "oob.py").write_text("def law(t, dt, x, e, ref, u_trim, p, m):\n    if t > 100.0:\n"
                                   "        m[100000] = 1.0\n    return u_trim + 0.6 * e[2] + 6.0 * x[5]\n\n\n"
                                   "law.memory = 1\n")
    one_line_error(cli("simulate", "--speed", "1.5", "--laws", "lawdir/oob.py:law"), 2, "lawdir/oob.py:law",
                   "out of range", "len(m) = memory = 1")


@pytest.mark.parametrize("name", ["Smc", "PID", "ALL"])
def test_a_name_equal_to_a_shipped_one_but_for_case_is_refused(cli, one_line_error, lawdir, name):
    """Smc beside smc would be two "SMC" rows (and smc.mcap / Smc.mcap collide on a case-insensitive disk)."""
    src = (lawdir / "heading_pd.py").read_text().replace("class HeadingPD:", f"class {name}:")
    (lawdir / "clash.py").write_text(src)
    one_line_error(cli("follow", "--laws", f"smc,lawdir/clash.py:{name}", "--out", "f"), 2, name, "taken")


def test_two_user_laws_equal_but_for_case_are_refused(cli, one_line_error, lawdir):
    src = (lawdir / "heading_pd.py").read_text()
    (lawdir / "other.py").write_text(src.replace("class HeadingPD:", "class HEADINGpd:"))
    one_line_error(cli("follow", "--laws", f"{SPEC},lawdir/other.py:HEADINGpd", "--out", "f"), 2, "HEADINGpd",
                   "taken")


def test_tables_capitalise_the_shipped_laws_only():
    from auvcli.report.names import law_title

    # regression: the shipped names as the follow tables always showed them; a user's Name as written
    assert [law_title(x) for x in ("smc", "pid", "HeadingPD", "my_law")] == ["SMC", "PID", "HeadingPD", "my_law"]


@pytest.mark.slow
def test_a_print_in_the_law_leaves_the_json_valid(cli, lawdir):
    """print at import, at the check at trim and in flight (compiled: numba prints to sys.stdout; follow's compiled
    loop too) go to stderr."""
    (lawdir / "noisy.py").write_text("print('loading')\n\n\ndef law(t, dt, x, e, ref, u_trim, p, m):\n"
                                     "    print('called')\n    return u_trim + 0.6 * e[2] + 6.0 * x[5]\n")
    res = cli("simulate", "--speed", "1.5", "--laws", "lawdir/noisy.py:law", "--json")
    assert res.code == 0, res.stderr
    assert json.loads(res.stdout)["law"] == "law"
    assert "loading\n" in res.stderr and "called\n" in res.stderr
    src = (lawdir / "heading_pd.py").read_text().replace("class HeadingPD:", "class NoisyPD:")
    src = src.replace("        m[1] = 1.0\n", "        m[1] = 1.0\n        print('flying')\n")
    (lawdir / "noisy_pd.py").write_text(src)
    fol = cli("follow", "--laws", "smc,lawdir/noisy_pd.py:NoisyPD", "--json", "--out", "f", "--format", "svg")
    assert fol.code == 0, fol.stderr
    assert [r["law"] for r in json.loads(fol.stdout)["runs"]] == ["smc", "NoisyPD"] and "flying\n" in fol.stderr


@pytest.mark.slow
def test_the_api_takes_smc_and_a_class(lawdir):
    """auvcli.simulate(laws="smc") is the designed law (as --laws smc); a class object flies as its file would."""
    import importlib.util

    import numpy as np

    import auvcli

    base = auvcli.simulate(1.5, trace=False)
    smc = auvcli.simulate(1.5, trace=False, laws="smc")
    # analytic: the same designed law on the same scenario is the same run
    assert smc.law is None and np.array_equal(smc.metrics["heading_error_final_deg"],
                                              base.metrics["heading_error_final_deg"])
    ms = importlib.util.spec_from_file_location("fixlaws_heading_pd", lawdir / "heading_pd.py")
    mod = importlib.util.module_from_spec(ms)
    import sys

    sys.modules[ms.name] = mod
    ms.loader.exec_module(mod)
    by_class = auvcli.simulate(1.5, trace=False, laws=mod.HeadingPD)
    by_file = auvcli.simulate(1.5, trace=False, laws=SPEC)
    assert by_class.law == by_file.law == "HeadingPD"
    # analytic: the same law's equations fly the same run, whichever way it was named
    assert np.array_equal(by_class.metrics["heading_error_final_deg"], by_file.metrics["heading_error_final_deg"])


def test_a_pickled_law_keeps_the_spec_as_written(lawdir):
    """A Dask worker loads the law by its absolute file, but its messages name it as the user wrote it."""
    import pickle

    from auvcli.control.user_laws import load

    law = load(SPEC)
    again = pickle.loads(pickle.dumps(law))
    assert again.spec == SPEC and again.file == law.file and again.record() == law.record()


def test_a_config_named_law_is_shown_relative(cli, one_line_error, lawdir):
    """[autopilot] switching names laws relative to the config: its error lines show that path as every path is
    shown (relative to the working folder), not the absolute one."""
    (lawdir / "cfg.toml").write_text('[autopilot]\nswitching = ["tanh", "nolaws.py:HeadingPD"]\n')
    res = cli("autopilot", "--config", "lawdir/cfg.toml", "--out", "ap")
    one_line_error(res, 2, "lawdir/cfg.toml", "autopilot.switching", "'lawdir/nolaws.py:HeadingPD'", "not found")
    assert str(lawdir) not in res.stderr
