"""Choosing the vehicle model on the command line and in a config (issue 25 items 1-2), in-process.

``auvcli vehicles`` lists the registered models; ``--vehicle NAME|FILE`` and ``[vehicle] model``
choose one; every command's JSON ends with the vehicle's name and its stderr line names the file;
``check`` keeps the paper's vehicle. Exit statuses are the project's contract (*analytic*).
"""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from auvcli.resources import configs_dir


def test_vehicles_lists_the_two_models(cli):
    r = cli("vehicles", "--json")
    assert r.code == 0, r.stderr
    rows = json.loads(r.stdout)["vehicles"]
    assert [v["name"] for v in rows] == ["nps_auv_ii", "remus100"]
    assert "Healey" in rows[0]["citation"] and "Fossen" in rows[1]["citation"]
    assert [v["default"] for v in rows] == [True, False]
    text = cli("vehicles")
    assert text.code == 0 and "remus100" in text.stdout and "vehicles/remus100.toml" in text.stdout


def test_remus_trim_design_simulate_finish(cli):
    t = cli("trim", "--speed", "1.5", "--vehicle", "remus100", "--json")
    assert t.code == 0, t.stderr
    rec = json.loads(t.stdout)
    assert rec["vehicle"] == "remus100" and rec["feasible"]
    # regression (this model, 1026 kg/m^3): 901.0 rpm at 1.5 m/s, below the 1525 rpm limit
    assert abs(rec["propeller_rpm"] - 901.0) < 0.5
    assert any("REMUS 100, --vehicle remus100" in ln for ln in t.stderr.splitlines())
    d = cli("design", "--speed", "1.5", "--vehicle", "remus100", "--json")
    assert d.code == 0 and json.loads(d.stdout)["vehicle"] == "remus100", d.stderr
    s = cli("simulate", "--speed", "1.5", "--vehicle", "remus100", "--json")
    assert s.code == 0, s.stderr
    sim = json.loads(s.stdout)
    assert sim["vehicle"] == "remus100" and sim["diverged_time_s"] is None


def test_nps_json_names_its_vehicle_last(cli):
    r = cli("trim", "--speed", "1.5", "--json")
    assert r.code == 0, r.stderr
    rec = json.loads(r.stdout)
    assert list(rec)[-2:] == ["vehicle", "vehicle_title"] and rec["vehicle"] == "nps_auv_ii"
    assert rec["vehicle_title"] == "NPS AUV II"


def test_vehicle_by_file(cli):
    f = str(configs_dir() / "vehicles" / "remus100.toml")
    r = cli("trim", "--speed", "1.0", "--vehicle", f, "--json")
    assert r.code == 0 and json.loads(r.stdout)["vehicle"] == "remus100", r.stderr


def test_bad_vehicle_is_one_line(cli, one_line_error):
    one_line_error(cli("trim", "--speed", "1.5", "--vehicle", "orca"), 2, "--vehicle", "orca", "remus100")
    one_line_error(cli("simulate", "--speed", "1.5", "--vehicle", ""), 2, "--vehicle")


def test_analytic_refused_for_remus(cli, one_line_error):
    one_line_error(cli("linearize", "--speed", "1.5", "--vehicle", "remus100", "--method", "analytic"), 2,
                   "--method analytic", "REMUS 100", "numeric")


def test_check_keeps_the_paper_vehicle(cli, one_line_error):
    one_line_error(cli("check", "--quick", "--vehicle", "remus100"), 2, "NPS AUV II only", "REMUS 100")


def test_config_model_key(cli, one_line_error, tmp_path: Path):
    cfg = tmp_path / "remus.toml"
    cfg.write_text('[vehicle]\nmodel = "remus100"\n')
    r = cli("trim", "--speed", "1.5", "--config", str(cfg), "--json")
    assert r.code == 0, r.stderr
    assert json.loads(r.stdout)["vehicle"] == "remus100"
    assert "(REMUS 100, [vehicle] model of" in r.stderr
    bad = tmp_path / "bad.toml"
    bad.write_text('[vehicle]\nmodel = "remus100"\nfile = "vehicles/nps_auv_ii.toml"\n')
    one_line_error(cli("trim", "--speed", "1.5", "--config", str(bad)), 2, "vehicle.file", "not a remus100")
    unknown = tmp_path / "unknown.toml"
    unknown.write_text('[vehicle]\nmodel = "orca"\n')
    one_line_error(cli("trim", "--speed", "1.5", "--config", str(unknown)), 2, "vehicle.model", "remus100")


def test_init_writes_both_vehicle_files(cli, tmp_path: Path):
    r = cli("init", str(tmp_path / "w"))
    assert r.code == 0, r.stderr
    for name in ("nps_auv_ii", "remus100"):
        written = tmp_path / "w" / "vehicles" / f"{name}.toml"
        assert written.read_bytes() == (configs_dir() / "vehicles" / f"{name}.toml").read_bytes()
    # the REMUS scenario copy names the copied vehicle file (next to it), not the shipped one
    s = cli("trim", "--speed", "1.5", "--config", str(tmp_path / "w" / "remus100_scenario.toml"), "--json")
    assert s.code == 0 and json.loads(s.stdout)["vehicle"] == "remus100", s.stderr
    assert "the shipped copy" not in s.stderr


def test_remus_scenario_manoeuvre_settles(cli):
    r = cli("simulate", "--speed", "1.5", "--config", str(configs_dir() / "remus100_scenario.toml"), "--json")
    assert r.code == 0, r.stderr
    rec = json.loads(r.stdout)
    # regression (this model, the scaled paper manoeuvre): eq. 22 holds and the 30 deg step settles
    assert rec["vehicle"] == "remus100" and rec["eq22_holds"]
    assert abs(rec["heading_error_final_deg"]) < 0.5 and rec["settling_time_s"] is not None
    # new-user finding (HIGH): the 6-DOF REMUS 100 reaches the band later than the disturbed bound of its
    # linear design model (regression: 84.1 s vs 58.7 s, unsaturated), which the JSON and the text said applies.
    # The bound is the design model's (on --plant linear it reaches at 47.1 s <= 49.5 s): the run now says
    # the bound is no guarantee for this plant instead of presenting it as one
    assert rec["reaching_time_bound_applies"] and rec["reaching_time_s"] > rec["reaching_time_bound_disturbed_s"]
    assert rec["reaching_time_within_bound"] is False
    text = cli("simulate", "--speed", "1.5", "--config", str(configs_dir() / "remus100_scenario.toml")).stdout
    assert "is later than the disturbed bound" in text and "no guarantee for it" in text, text
    lin = json.loads(cli("simulate", "--speed", "1.5", "--config", str(configs_dir() / "remus100_scenario.toml"),
                         "--plant", "linear", "--json").stdout)
    assert lin["reaching_time_within_bound"] is True  # analytic: eq. 22 holds on the design model itself


def test_remus_montecarlo_finishes(cli, tmp_path: Path):
    r = cli("montecarlo", "--vehicle", "remus100", "--samples", "4", "--out", str(tmp_path / "mc"), "--json")
    assert r.code == 0, r.stderr
    rec = json.loads(r.stdout)
    assert rec["vehicle"] == "remus100"
    # analytic: the REMUS 100's spread has no inertia quantity (its inertia follows the mass density), so the
    # configured inertia spread is reported as not applied, in the JSON and on the page; the NPS AUV II's is
    assert rec["uncertainty"]["spread_not_applied"] == ["inertia"]
    assert "inertia &plusmn;10 % (not applied" in (tmp_path / "mc" / "index.html").read_text()
    nps = json.loads(cli("montecarlo", "--samples", "2", "--out", str(tmp_path / "mc2"), "--json").stdout)
    assert "spread_not_applied" not in nps["uncertainty"]


@pytest.mark.slow
def test_remus_sweep_has_no_analytic_columns(cli, tmp_path: Path):
    import pandas as pd

    out = tmp_path / "sw"
    r = cli("sweep", "--config", str(configs_dir() / "sweep.toml"), "--vehicle", "remus100", "--out", str(out),
            "--json")
    assert r.code == 0, r.stderr
    assert json.loads(r.stdout)["vehicle"] == "remus100"
    df = pd.read_csv(out / "sweep.csv")
    # analytic: the REMUS 100 has no closed-form yaw model; its columns are empty, the numeric ones are not
    assert df["A_rr_analytic"].isna().all() and df["A_rr_numeric"].notna().all()
    assert df["feasible"].any()


@pytest.mark.slow
def test_remus_follows_the_example_mission_with_smc(cli, tmp_path: Path):
    r = cli("follow", "--vehicle", "remus100", "--seeds", "0:1", "--laws", "smc", "--ideal-sensors",
            "--out", str(tmp_path / "f"), "--json")
    assert r.code == 0, r.stderr
    rec = json.loads(r.stdout)
    assert rec["vehicle"] == "remus100"
    # regression (this model and mission, true state): the SMC finishes all six legs
    assert [run["finished"] for run in rec["runs"]] == [True], rec["runs"]


@pytest.mark.slow
def test_remus_autopilot_runs_its_checks(cli, tmp_path: Path):
    r = cli("autopilot", "--config", str(configs_dir() / "autopilot.toml"), "--vehicle", "remus100",
            "--out", str(tmp_path / "ap"), "--json")
    # the paper-derived autopilot.toml checks may fail on this vehicle (exit 1), but the study runs and is written
    assert r.code in (0, 1), r.stderr
    assert json.loads(r.stdout)["vehicle"] == "remus100"
    assert (tmp_path / "ap" / "index.html").is_file()


def test_remus_study_runs(cli, tmp_path: Path):
    text = (configs_dir() / "study.toml").read_text()
    text = text.replace('file = "vehicles/nps_auv_ii.toml"', 'model = "remus100"')
    text = text.replace("mc_samples = 20", "mc_samples = 2")
    text = text.replace("poles = [[0.0, -0.41, -0.42], [0.0, -0.25, -0.3], [0.0, -0.7, -0.8]]",
                        "poles = [[0.0, -0.41, -0.42]]")
    text = text.replace("phi = [0.005, 0.02] ", "phi = [0.02] ")
    cfg = tmp_path / "study.toml"
    cfg.write_text(text)
    r = cli("study", "--config", str(cfg), "--out", str(tmp_path / "st"), "--json")
    assert r.code == 0, r.stderr
    rec = json.loads(r.stdout)
    assert rec["vehicle"] == "remus100"
    assert "(REMUS 100, [vehicle] model of" in r.stderr


def test_another_vehicle_on_a_config_written_for_one_is_noted(cli):
    # trial #22: --vehicle remus100 on the paper config flew a disturbance sized for the NPS AUV II with no hint;
    # the note names the config's vehicle and the REMUS 100's own scenario; the config's own vehicle gets none
    res = cli("trim", "--speed", "1.5", "--vehicle", "remus100")
    assert res.code == 0, res.stderr
    note = [ln for ln in res.stderr.splitlines() if ln.startswith("auvcli: note:")]
    assert len(note) == 1 and "written for the NPS AUV II" in note[0] and "remus100_scenario.toml" in note[0]
    same = cli("trim", "--speed", "1.5", "--vehicle", "nps_auv_ii")
    assert same.code == 0 and "auvcli: note:" not in same.stderr
    assert "(auvcli init writes a copy)" in note[0]  # the shipped scenario: a copy is one command away


def test_another_vehicle_note_names_the_scenario_next_to_the_config(cli, tmp_path: Path, monkeypatch):
    """regression (new-user finding): in a folder `auvcli init` wrote, the note pointed at the shipped REMUS
    scenario, not at the copy beside the user's config."""
    monkeypatch.chdir(tmp_path)
    assert cli("init").code == 0
    res = cli("trim", "--speed", "1.5", "--vehicle", "remus100")
    assert res.code == 0, res.stderr
    note = [ln for ln in res.stderr.splitlines() if ln.startswith("auvcli: note:")]
    assert len(note) == 1 and note[0].endswith("own scenario is remus100_scenario.toml"), note

