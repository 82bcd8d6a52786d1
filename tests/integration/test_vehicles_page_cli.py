"""One report page with several vehicles (issue 25 item 3): ``follow``/``sweep --vehicle A,B`` and
``sweep --config A --config B`` write OUT/index.html beside each vehicle's own report, in one output folder
(complete or not at all, the single-vehicle command's rules for a folder that exists). In-process.
"""

from __future__ import annotations

import json
import re
from pathlib import Path

import pytest

from auvcli.resources import configs_dir

#: A two-leg mission both vehicles fly in seconds (the REMUS 100 finishes it, the NPS AUV II does not in 80 s).
TINY = """
[mission]
waypoints = [[0, 0, 5], [60, 0, 5], [60, 60, 8]]
acceptance_radius_m = 8.0
speed_mps = 1.5
duration_limit_s = 80.0
guidance = "alos"
transient_s = 10.0
log_epoch_utc = "2026-06-01T08:00:00Z"
[mission.autopilot]
dt_s = 0.2
record_every_s = 2.0
"""


@pytest.fixture(scope="module")
def tiny(tmp_path_factory) -> Path:
    p = tmp_path_factory.mktemp("mission") / "tiny.toml"
    p.write_text(TINY)
    return p


def _links(html: str) -> set[str]:
    return set(re.findall(r"href=['\"]([^'\"]+)['\"]", html))


@pytest.mark.slow
def test_follow_two_vehicles_one_page(cli, tiny, tmp_path: Path):
    out = tmp_path / "f"
    r = cli("follow", "--vehicle", "nps_auv_ii,remus100", "--mission", str(tiny), "--laws", "smc,pid",
            "--format", "png,svg", "--out", str(out), "--json")
    assert r.code == 0, r.stderr
    rec = json.loads(r.stdout)
    assert rec["index_html"] == str(out / "index.html")  # analytic: the page of --out
    # analytic: the side-by-side rows as before the page (one per vehicle and law, in order)
    assert [(x["vehicle"], x["law"]) for x in rec["side_by_side"]] == [
        ("NPS AUV II", "smc"), ("NPS AUV II", "pid"), ("REMUS 100", "smc"), ("REMUS 100", "pid")]
    html = (out / "index.html").read_text(encoding="utf-8")
    assert "NPS AUV II" in html and "REMUS 100" in html
    links = _links(html)
    for v in ("nps_auv_ii", "remus100"):  # each vehicle's own complete report, linked
        assert f"{v}/index.html" in links and (out / v / "index.html").is_file()
        assert (out / v / ".auvcli-output.json").is_file() and (out / v / "track.png").is_file()
    for stem in ("tracks", "errors"):  # analytic: every --format, the PNG shown and the SVG linked
        assert (out / f"{stem}.png").is_file() and (out / f"{stem}.svg").is_file()
        assert f"{stem}.png" in html and f"{stem}.svg" in links
    marker = json.loads((out / ".auvcli-output.json").read_text())
    assert marker["command"] == "follow" and "remus100/index.html" in marker["files"]
    csv = (out / "side_by_side.csv").read_text().splitlines()
    assert len(csv) == 1 + 4 and csv[0].startswith("vehicle,law,finished")  # analytic: header + 4 rows
    # a rerun replaces its own output, keeping a file the user added
    (out / "notes.txt").write_text("mine")
    r2 = cli("follow", "--vehicle", "nps_auv_ii,remus100", "--mission", str(tiny), "--laws", "smc",
             "--out", str(out), "--json")
    assert r2.code == 0, r2.stderr
    assert (out / "notes.txt").read_text() == "mine" and not (out / "tracks.svg").exists()


def test_follow_into_a_foreign_folder_is_refused_before_any_work(cli, one_line_error, tiny, tmp_path: Path):
    out = tmp_path / "mine"
    out.mkdir()
    (out / "thesis.tex").write_text("x")
    r = cli("follow", "--vehicle", "nps_auv_ii,remus100", "--mission", str(tiny), "--out", str(out))
    one_line_error(r, 2, "--out", "not empty")  # analytic: the single-vehicle command's rule
    assert sorted(p.name for p in out.iterdir()) == ["thesis.tex"]


def test_a_vehicle_twice_leaves_nothing_half_written(cli, one_line_error, tiny, tmp_path: Path):
    alias = tmp_path / "my_remus.toml"  # the same vehicle file by another name: refused before any work
    alias.symlink_to(configs_dir() / "vehicles" / "remus100.toml")
    out = tmp_path / "f"
    r = cli("follow", "--vehicle", f"remus100,{alias}", "--mission", str(tiny), "--laws", "smc", "--out", str(out),
            "--json")
    one_line_error(r, 2, "--vehicle", "remus100", "both the vehicle file")
    assert not out.exists() and not list(tmp_path.glob(".f.*"))  # analytic: no folder, no temporary left


def test_sweep_each_vehicle_on_its_own_config(cli, tmp_path: Path):
    out = tmp_path / "s"
    c = configs_dir()
    r = cli("sweep", "--config", str(c / "paper.toml"), "--config", str(c / "remus100_scenario.toml"),
            "--speeds", "1.0,2.0", "--out", str(out), "--json")
    assert r.code == 0, r.stderr
    rec = json.loads(r.stdout)
    assert rec["vehicle"] == ["nps_auv_ii", "remus100"]
    nps, remus = rec["side_by_side"]
    # regression (this branch): the paper's manoeuvre is feasible for the NPS AUV II at 1.0 m/s, not at 2.0;
    # the REMUS 100 on its scenario at both (README: feasible 0.5-2.0 m/s)
    assert (nps["vehicle"], nps["feasible_min_mps"], nps["feasible_max_mps"]) == ("NPS AUV II", 1.0, 1.0)
    assert (remus["vehicle"], remus["feasible_min_mps"], remus["feasible_max_mps"]) == ("REMUS 100", 1.0, 2.0)
    html = (out / "index.html").read_text(encoding="utf-8")
    assert {"nps_auv_ii/index.html", "remus100/index.html", "feasible.png"} <= _links(html) | {"feasible.png"}
    assert "configs/remus100_scenario.toml" in html and (out / "feasible.png").is_file()
    assert (out / "remus100" / "sweep.csv").is_file()


def test_sweep_text_table_names_each_feasible_range(cli, tmp_path: Path):
    c = configs_dir()
    r = cli("sweep", "--config", str(c / "paper.toml"), "--config", str(c / "remus100_scenario.toml"),
            "--speeds", "1.0,2.0", "--out", str(tmp_path / "s"))
    assert r.code == 0, r.stderr
    lines = r.stdout.splitlines()
    at = lines.index("vehicles side by side: feasible speed range on the grid")
    assert lines[at + 2].split() == ["NPS", "AUV", "II", "1.00", "1.00", "1", "2"]  # regression, as above
    assert lines[at + 3].split() == ["REMUS", "100", "1.00", "2.00", "2", "2"]


@pytest.mark.parametrize("case", ["no vehicle", "vehicle twice", "with --vehicle"])
def test_sweep_per_vehicle_configs_refused(cli, one_line_error, tmp_path: Path, case: str):
    c = configs_dir()
    bare = tmp_path / "bare.toml"
    bare.write_text("[sweep]\nspeeds = [1.0]\n")
    first, extra = {"no vehicle": (bare, []), "vehicle twice": (c / "sweep.toml", []),
                    "with --vehicle": (c / "sweep.toml", ["--vehicle", "remus100"])}[case]
    out = tmp_path / "s"
    r = cli("sweep", "--config", str(first), "--config", str(c / "paper.toml"), *extra, "--speeds", "1.0",
            "--out", str(out))
    needle = {"no vehicle": "names no vehicle", "vehicle twice": "name each vehicle once",
              "with --vehicle": "--vehicle"}[case]
    one_line_error(r, 2, needle)  # analytic: a usage error, one line, before any work
    assert not out.exists()
