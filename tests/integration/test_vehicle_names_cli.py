"""Every command's output names the vehicle (issue 25; trial 4 findings 7, 12, 18-20, 24, 25, 27, 29, 31, 32).

The report commands with ``--vehicle remus100`` on short configs: the first stdout line, the page's
``<title>`` and ``<h1>``, the written JSON, every saved figure's title and the MCAP logs' ``vehicle``
record name the REMUS 100; then the messages. In-process. Expected values are *analytic* (what the
item asks) unless labelled otherwise.
"""

from __future__ import annotations

import json
import re
from pathlib import Path

import pytest
from matplotlib.figure import Figure

from auvcli.resources import configs_dir

NPS = (configs_dir() / "vehicles" / "nps_auv_ii.toml").as_posix()
SHORT = f"""[vehicle]
file = "{NPS}"
[simulation]
duration_s = 15.0
dt_s = 0.05
[[simulation.course]]
time_s = 1.0
heading_deg = 10.0
"""
AUTOPILOT = SHORT + """[autopilot]
speeds_mps = [1.5]
duration_s = 200.0
switching = "tanh"
study_currents_ned_mps = [[0.0, 0.0, 0.02]]
feasibility_speeds_mps = [1.5]
"""
STUDY = SHORT + """[design]
model = "numeric"
[study]
mode = "grid"
mc_samples = 2
[study.grid]
poles = [[0.0, -0.41, -0.42]]
eta = [0.002]
phi = [0.02]
speeds_mps = [1.5]
"""
MISSION = """[mission]
waypoints = [[0, 0, 5], [60, 0, 5], [60, 60, 8]]
acceptance_radius_m = 8.0
speed_mps = 1.5
duration_limit_s = 80.0
transient_s = 10.0
[mission.autopilot]
dt_s = 0.2
record_every_s = 2.0
"""
#: command -> (its arguments before --vehicle/--out (files: the texts above), the JSON it writes, an MCAP log)
CASES = {
    "simulate": (["simulate", "--speed", "1.5", "--config", SHORT], None, "run.mcap"),
    "follow": (["follow", "--mission", MISSION, "--laws", "smc", "--ideal-sensors"], "metrics.json", "smc.mcap"),
    "autopilot": (["autopilot", "--config", AUTOPILOT, "--ideal-sensors"], "summary.json", None),
    "sweep": (["sweep", "--config", SHORT, "--speeds", "1.0,1.5"], "sweep.json", None),
    "montecarlo": (["montecarlo", "--config", SHORT, "--samples", "3"], "summary.json", None),
    "study": (["study", "--config", STUDY], "study.json", None),
}


@pytest.fixture
def figure_titles(monkeypatch) -> list[str]:
    """The title of every figure saved while the test runs (its suptitle, else its axes' titles; read from the
    figure objects)."""
    titles: list[str] = []
    save = Figure.savefig

    def spy(self, *args, **kwargs):
        titles.append(self.get_suptitle() or " ".join(a.get_title() for a in self.axes))
        return save(self, *args, **kwargs)

    monkeypatch.setattr(Figure, "savefig", spy)
    return titles


def _files(args: list[str], tmp_path: Path) -> list[str]:
    out = []
    for a in args:
        if "\n" in a:  # a config or mission text: written to a file
            p = tmp_path / f"in{len(out)}.toml"
            p.write_text(a, encoding="utf-8")
            a = str(p)
        out.append(a)
    return out


@pytest.mark.slow
@pytest.mark.parametrize("command", [*CASES, "plot"])
def test_report_names_the_vehicle(cli, tmp_path: Path, figure_titles: list[str], command: str):
    from auvcli.logs.read import read_log

    args, json_name, mcap = CASES["simulate" if command == "plot" else command]
    out = tmp_path / "out"
    r = cli(*_files(args, tmp_path), "--vehicle", "remus100", "--out", str(out))
    assert r.code == 0, r.stderr
    assert r.stdout.splitlines()[0].startswith("REMUS 100: "), r.stdout
    if command == "plot":
        figure_titles.clear()
        p = cli("plot", str(out / mcap), "--out", str(tmp_path / "plot"))
        assert p.code == 0, p.stderr
    assert figure_titles and all("REMUS 100" in t for t in figure_titles), figure_titles
    if mcap is not None:
        assert read_log(out / mcap).metadata["vehicle"] == {"title": "REMUS 100"}
    if json_name is not None:
        rec = json.loads((out / json_name).read_text(encoding="utf-8"))
        assert (rec["vehicle"], rec["vehicle_title"]) == ("remus100", "REMUS 100")
    if command not in ("simulate", "plot"):
        html = (out / "index.html").read_text(encoding="utf-8")
        title, h1 = re.search(r"<title>(.*?)</title>", html).group(1), re.search(r"<h1>(.*?)</h1>", html, re.S)
        assert "REMUS 100" in title and "REMUS 100" in h1.group(1), (title, h1.group(1))


def test_nps_outputs_name_the_nps(cli):
    r = cli("trim", "--speed", "1.5")
    assert r.code == 0 and r.stdout.startswith("NPS AUV II: trim at u0 = 1.5 m/s"), r.stdout
    assert r.stderr.splitlines()[-1] == ("auvcli: vehicle: configs/vehicles/nps_auv_ii.toml (NPS AUV II, [vehicle] "
                                         "file of configs/paper.toml; water 1000 kg/m^3)")


def test_check_says_the_checks_are_the_nps_auv_iis(cli):
    r = cli("check", "--quick")
    assert r.code == 0, r.stderr
    assert r.stdout.splitlines()[0].startswith("The paper's checks on the NPS AUV II (they apply to that vehicle only")


def test_model_key_is_reported_as_the_model_with_its_water(cli, tmp_path: Path):
    p = tmp_path / "c.toml"
    p.write_text('[vehicle]\nmodel = "remus100"\n', encoding="utf-8")
    r = cli("trim", "--speed", "1.5", "--config", str(p))
    assert r.code == 0, r.stderr
    line = r.stderr.splitlines()[-1]
    assert "(REMUS 100, [vehicle] model of " in line and line.endswith("water 1026 kg/m^3)"), line


def test_vehicle_messages(cli, one_line_error, tmp_path: Path):
    one_line_error(cli("simulate", "--speed", "1.5", "--vehicle", "nps_auv_ii,remus100"), 2,
                   "only follow and sweep take a comma list of vehicles")
    one_line_error(cli("trim", "--speed", "1.5", "--vehicle", str(configs_dir() / "paper.toml")), 2,
                   "paper.toml is a scenario config", "not a vehicle file")
    # analytic: 2.6 m/s needs more than the REMUS 100's 1525 rpm (exit 3), the line names the vehicle
    one_line_error(cli("trim", "--speed", "2.6", "--vehicle", "remus100"), 3, "REMUS 100: no trim at 2.6 m/s")


def test_vehicles_lists_the_files_of_this_folder(cli, monkeypatch, tmp_path: Path):
    monkeypatch.chdir(tmp_path)
    assert cli("init").code == 0
    rows = json.loads(cli("vehicles", "--json").stdout)["vehicles"]
    assert [v["file"] for v in rows] == ["vehicles/nps_auv_ii.toml", "vehicles/remus100.toml"]


def test_two_files_of_one_model_are_two_vehicles(cli, tmp_path: Path):
    stock = configs_dir() / "vehicles" / "remus100.toml"
    mine = tmp_path / "my_remus.toml"
    mine.write_text(stock.read_text(encoding="utf-8").replace('name = "REMUS 100"', 'name = "My REMUS"'),
                    encoding="utf-8")
    mission = tmp_path / "m.toml"
    mission.write_text(MISSION, encoding="utf-8")
    out = tmp_path / "f"
    r = cli("follow", "--vehicle", f"remus100,{mine}", "--mission", str(mission), "--laws", "smc",
            "--ideal-sensors", "--out", str(out), "--json")
    assert r.code == 0, r.stderr
    rec = json.loads(r.stdout)
    assert [row["vehicle"] for row in rec["side_by_side"]] == ["REMUS 100", "My REMUS"]
    assert list(rec["vehicles"]) == ["remus100", "my_remus"]
    alias = tmp_path / "alias.toml"  # the same file by another name: one vehicle, refused before any work
    alias.symlink_to(stock)
    r2 = cli("follow", "--vehicle", f"remus100,{alias}", "--mission", str(mission), "--out", str(tmp_path / "g"))
    assert r2.code == 2 and "both the vehicle file" in r2.stderr and not (tmp_path / "g").exists(), r2.stderr


def test_api_takes_a_vehicle():
    import auvcli

    # regression (issue 25 trial 4, MSS equations): 901.0 rpm at 1.5 m/s for the REMUS 100
    assert abs(float(auvcli.trim(1.5, vehicle="remus100").propeller_rpm[0]) - 901.0) < 0.5
    f = configs_dir() / "vehicles" / "remus100.toml"
    assert auvcli.load_config(vehicle=str(f)).vehicle.title == "REMUS 100"
    assert auvcli.load_vehicle().name == "NPS AUV II"
