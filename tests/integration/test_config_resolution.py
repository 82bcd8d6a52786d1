"""Config resolution (issue 16): --config FILE, else ./auvcli.toml, else the shipped paper config;
``auvcli init`` writes editable copies; every successful command names its config on stderr."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

from auvcli.config.scenario import load_config, resolve_config_path
from auvcli.resources import default_config_path

ROOT = Path(__file__).resolve().parents[2]


def _run(args, cwd):
    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    return subprocess.run([sys.executable, "-m", "auvcli", *args], cwd=cwd, capture_output=True, text=True,
                          env=env, timeout=120)


def test_resolution_order(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    p, origin = resolve_config_path(None)
    assert origin == "shipped" and p == default_config_path()
    (tmp_path / "auvcli.toml").write_text('[vehicle]\nfile = "vehicles/nps_auv_ii.toml"\n')
    p, origin = resolve_config_path(None)
    assert origin == "auvcli.toml" and p.resolve() == (tmp_path / "auvcli.toml").resolve()
    other = tmp_path / "other.toml"
    p, origin = resolve_config_path(other)
    assert origin == "--config" and p == other
    cfg = load_config()
    assert cfg.origin == "auvcli.toml" and cfg.display_path == "auvcli.toml"


def test_init_then_edit_takes_effect(tmp_path):
    r = _run(["init"], tmp_path)
    assert r.returncode == 0, r.stderr
    for f in ("auvcli.toml", "sweep.toml", "study.toml", "autopilot.toml", "vehicles/nps_auv_ii.toml",
              "missions/example.toml"):
        assert (tmp_path / f).is_file(), f
    # the vehicle path inside the copied paper config resolves to the copied vehicle file
    cfg_text = (tmp_path / "auvcli.toml").read_text()
    (tmp_path / "auvcli.toml").write_text(cfg_text.replace("water_density_kg_m3 = 1000.0",
                                                           "water_density_kg_m3 = 1025.0"))
    r = _run(["trim", "--speed", "1.5"], tmp_path)
    assert r.returncode == 0, r.stderr
    assert r.stderr.splitlines() == ["auvcli: config: auvcli.toml (found in the working folder)",
                                     "auvcli: vehicle: vehicles/nps_auv_ii.toml (NPS AUV II, [vehicle] file of "
                                     "auvcli.toml; water 1025 kg/m^3)"], (
        r.stderr)
    # the edit is used (the trim header echoes the density read from the edited file)
    assert "rho = 1025 kg/m^3" in r.stdout, r.stdout
    # refuses to overwrite: exit 2, one line naming the file, nothing changed
    before = (tmp_path / "auvcli.toml").read_bytes()
    r = _run(["init"], tmp_path)
    assert r.returncode == 2 and len(r.stderr.splitlines()) == 1 and "auvcli.toml" in r.stderr, r.stderr
    assert "--force" in r.stderr
    assert (tmp_path / "auvcli.toml").read_bytes() == before
    r = _run(["init", "--force"], tmp_path)
    assert r.returncode == 0 and (tmp_path / "auvcli.toml").read_bytes() != before


def test_init_refuses_an_empty_dir(tmp_path, monkeypatch, cli, one_line_error):
    # issue 22 (new-user trial): `init ""` wrote into the current folder (Path("") is "."), `--out ""` is refused
    monkeypatch.chdir(tmp_path)
    one_line_error(cli("init", ""), 2, "init", "DIR", "empty")
    assert list(tmp_path.iterdir()) == []  # analytic: nothing written


def test_vehicle_resolves_to_copy(tmp_path, monkeypatch):
    from auvcli.cli.cmd_init import init_files

    init_files(tmp_path)
    monkeypatch.chdir(tmp_path)
    cfg = load_config()
    assert cfg.vehicle.file.resolve() == (tmp_path / "vehicles" / "nps_auv_ii.toml").resolve()


def test_shipped_config_named_and_errors_stay_one_line(tmp_path):
    r = _run(["trim", "--speed", "1.5"], tmp_path)
    assert r.returncode == 0
    assert r.stderr.strip().startswith("auvcli: config: ") and "shipped paper config" in r.stderr
    r = _run(["trim", "--speed", "-1"], tmp_path)
    assert r.returncode == 2 and len(r.stderr.splitlines()) == 1 and "config:" not in r.stderr


@pytest.mark.parametrize("name", ["x.toml"])
def test_explicit_config_in_provenance(tmp_path, name):
    from auvcli.provenance import deterministic_provenance

    src = default_config_path().read_text()
    (tmp_path / name).write_text(src.replace('file = "vehicles/nps_auv_ii.toml"',
                                             f'file = "{default_config_path().parent / "vehicles/nps_auv_ii.toml"}"'))
    cwd = os.getcwd()
    os.chdir(tmp_path)
    try:
        rec = deterministic_provenance(load_config(name))
    finally:
        os.chdir(cwd)
    assert rec["config"]["file"] == name and rec["config"]["origin"] == "--config"
    json.dumps(rec)


def test_in_process_failed_run_leaves_no_config_line(cli, tmp_path):
    """A failed run's config is not announced by the next successful run in the same process."""
    other = tmp_path / "other.toml"
    veh = (default_config_path().parent / "vehicles/nps_auv_ii.toml").as_posix()
    other.write_text(default_config_path().read_text().replace('file = "vehicles/nps_auv_ii.toml"', f'file = "{veh}"'))
    bad = cli("trim", "--speed", "9", "--config", str(other))  # infeasible after the config was loaded
    assert bad.code == 3 and bad.stderr.count("\n") == 1 and "config:" not in bad.stderr
    ok = cli("trim", "--speed", "1.5")
    assert ok.code == 0 and ok.stderr.count("auvcli: config: ") == 1 and "other.toml" not in ok.stderr, ok.stderr


# ------------------------------------------------------------------ issue 22: the mission and every input file

#: A 2-leg mission (~3 s to fly both laws); the shipped example has 6 legs.
TINY_MISSION = """[mission]
waypoints = [[0, 0, 5], [60, 0, 5], [60, 60, 8]]
acceptance_radius_m = 8.0
speed_mps = 1.5
duration_limit_s = 60.0
transient_s = 10.0
[mission.autopilot]
dt_s = 0.2
record_every_s = 2.0
"""


def _mcap_mission_file(path: Path) -> str:
    from mcap.reader import make_reader

    with open(path, "rb") as fh:
        for md in make_reader(fh).iter_metadata():
            if md.name == "mission_file":
                return json.loads(md.metadata["json"])
    raise AssertionError("no mission_file metadata")


@pytest.mark.slow
def test_init_folder_mission_edit_is_flown_and_named_relative(tmp_path, monkeypatch, cli):
    """Issue 22 row 1: after `init`, an edited missions/example.toml is the mission `follow` flies, named
    (relative) on stderr, stdout, the page, the provenance and the MCAP metadata."""
    from auvcli.cli.cmd_init import init_files

    init_files(tmp_path)
    (tmp_path / "missions" / "example.toml").write_text(TINY_MISSION)
    monkeypatch.chdir(tmp_path)
    res = cli("follow", "--out", "o")
    assert res.code == 0, res.stderr
    # analytic: the edited mission has 2 legs (the shipped one 6)
    assert res.stdout.startswith("NPS AUV II: mission missions/example.toml: 2 legs"), res.stdout
    # (the tiny mission is cut by its 60 s limit: a warning line comes first)
    assert res.stderr.splitlines()[-3:] == ["auvcli: config: auvcli.toml (found in the working folder)",
                                       "auvcli: vehicle: vehicles/nps_auv_ii.toml (NPS AUV II, [vehicle] file of "
                                       "auvcli.toml; water 1000 kg/m^3)",
                                       "auvcli: mission: missions/example.toml (next to auvcli.toml)"], res.stderr
    prov = json.loads((tmp_path / "o" / "provenance.json").read_text())
    assert prov["extra"]["mission_file"] == "missions/example.toml" and prov["config"]["file"] == "auvcli.toml"
    assert prov["config"]["vehicle"]["file"] == "vehicles/nps_auv_ii.toml"
    assert _mcap_mission_file(tmp_path / "o" / "smc.mcap") == "missions/example.toml"
    html = (tmp_path / "o" / "index.html").read_text()
    assert "missions/example.toml: 3 waypoints" in html and str(tmp_path) not in html


def _paper_with(tmp_path: Path, extra: str) -> Path:
    """The shipped paper config (vehicle path made absolute) plus ``extra``, as x.toml in ``tmp_path``."""
    veh = (default_config_path().parent / "vehicles/nps_auv_ii.toml").as_posix()
    p = tmp_path / "x.toml"
    p.write_text(default_config_path().read_text().replace('file = "vehicles/nps_auv_ii.toml"', f'file = "{veh}"')
                 + "\n" + extra)
    return p


def test_config_mission_section_is_flown(tmp_path, monkeypatch, cli):
    """Issue 22 T19: `follow --config X` where X has a [mission]: that mission is flown and named."""
    _paper_with(tmp_path, TINY_MISSION)
    monkeypatch.chdir(tmp_path)
    res = cli("follow", "--config", "x.toml", "--out", "o")
    assert res.code == 0, res.stderr
    assert res.stdout.startswith("NPS AUV II: mission x.toml: 2 legs"), res.stdout  # analytic: the [mission] of x.toml
    assert res.stderr.splitlines()[-1] == "auvcli: mission: x.toml (the [mission] section of x.toml)", res.stderr


def test_config_mission_file_key_is_relative_to_the_config(tmp_path, monkeypatch, cli, one_line_error):
    """Issue 22 row 1: `[mission] file` names the mission, relative to the config file's folder."""
    (tmp_path / "cfgs" / "m").mkdir(parents=True)
    (tmp_path / "cfgs" / "m" / "t.toml").write_text(TINY_MISSION)
    _paper_with(tmp_path / "cfgs", '[mission]\nfile = "m/t.toml"\n')
    monkeypatch.chdir(tmp_path)
    res = cli("follow", "--config", "cfgs/x.toml", "--out", "o")
    assert res.code == 0, res.stderr
    assert res.stdout.startswith("NPS AUV II: mission cfgs/m/t.toml: 2 legs"), res.stdout  # analytic: the file named
    assert res.stderr.splitlines()[-1] == "auvcli: mission: cfgs/m/t.toml ([mission] file of cfgs/x.toml)"
    # --mission overrides the config's mission
    (tmp_path / "other.toml").write_text(TINY_MISSION.replace("[60, 60, 8]]", "[60, 60, 8], [0, 60, 8]]"))
    res = cli("follow", "--config", "cfgs/x.toml", "--mission", "other.toml", "--out", "o2")
    assert res.code == 0 and res.stdout.startswith("NPS AUV II: mission other.toml: 3 legs"), res.stdout
    assert res.stderr.splitlines()[-1] == "auvcli: mission: other.toml (named with --mission)"
    # refused at load: a missing file, and file next to mission keys (one line naming the key)
    bad = _paper_with(tmp_path, '[mission]\nfile = "m/none.toml"\n')
    one_line_error(cli("follow", "--config", str(bad), "--out", "o3"), 2, "x.toml", "mission.file", "not found")
    bad = _paper_with(tmp_path, '[mission]\nfile = "cfgs/m/t.toml"\nspeed_mps = 1.0\n')
    one_line_error(cli("follow", "--config", str(bad), "--out", "o3"), 2, "mission.speed_mps", "'file'")
    assert not (tmp_path / "o3").exists()


def test_shipped_files_are_shown_relative(tmp_path):
    """Issue 22 row 11: the shipped config and vehicle are named configs/..., not by an absolute path."""
    r = _run(["trim", "--speed", "1.5"], tmp_path)
    assert r.returncode == 0, r.stderr
    assert r.stderr.splitlines() == [
        "auvcli: config: configs/paper.toml (the shipped paper config)",
        "auvcli: vehicle: configs/vehicles/nps_auv_ii.toml (NPS AUV II, [vehicle] file of configs/paper.toml; "
        "water 1000 kg/m^3)"], r.stderr
    # a vehicle file not next to the config comes from the shipped folder, and the line says so
    (tmp_path / "c.toml").write_text('[vehicle]\nfile = "vehicles/nps_auv_ii.toml"\n')
    r = _run(["trim", "--speed", "1.5", "--config", "c.toml"], tmp_path)
    assert r.returncode == 0, r.stderr
    assert r.stderr.splitlines()[-1] == ("auvcli: vehicle: configs/vehicles/nps_auv_ii.toml (NPS AUV II, [vehicle] "
                                         "file of c.toml, the shipped copy; water 1000 kg/m^3)"), r.stderr


def test_limit_refusal_names_the_config_relative(tmp_path, monkeypatch, cli, one_line_error):
    """Issue 22 row 11: a config named by an absolute path inside the working folder is shown relative."""
    p = _paper_with(tmp_path, "[limits]\nmax_steps = 10\n")
    monkeypatch.chdir(tmp_path)
    res = cli("simulate", "--speed", "0.75", "--config", str(p))
    one_line_error(res, 2, "x.toml: request too large", "max_steps = 10")
    assert str(tmp_path) not in res.stderr, res.stderr


# ------------------------------------------------------------------ shipped files, unusable inputs, the config line


@pytest.mark.parametrize("up", [0, 2], ids=["in-configs", "above-the-installation"])
def test_shipped_files_are_configs_when_the_working_folder_holds_the_installation(up, monkeypatch, cli):
    """README: shipped files are shown as configs/..., also when the working folder contains the installation
    (a clone with its .venv inside: .venv/lib/.../site-packages/auvcli/configs/paper.toml)."""
    from auvcli.config.sections.mission import resolve_mission
    from auvcli.provenance import deterministic_provenance
    from auvcli.resources import configs_dir, display_path

    cwd = configs_dir() if up == 0 else configs_dir().parents[up - 1]
    if (cwd / "auvcli.toml").exists():
        pytest.skip(f"{cwd} has its own auvcli.toml")
    monkeypatch.chdir(cwd)
    res = cli("trim", "--speed", "1.5")
    assert res.code == 0, res.stderr
    assert res.stderr.splitlines() == [
        "auvcli: config: configs/paper.toml (the shipped paper config)",
        "auvcli: vehicle: configs/vehicles/nps_auv_ii.toml (NPS AUV II, [vehicle] file of configs/paper.toml; "
        "water 1000 kg/m^3)"], res.stderr
    cfg = load_config()
    rec = deterministic_provenance(cfg)
    assert rec["config"]["file"] == "configs/paper.toml"
    assert rec["config"]["vehicle"]["file"] == "configs/vehicles/nps_auv_ii.toml"
    assert display_path(resolve_mission(cfg)[1]) == "configs/missions/example.toml"


def _fifo(p: Path) -> None:
    os.mkfifo(p)


def _folder(p: Path) -> None:
    p.mkdir()


def _broken_link(p: Path) -> None:
    p.symlink_to(p.parent / "gone.toml")


@pytest.mark.parametrize("make, needle", [(_fifo, "not a regular file"), (_folder, "not a regular file"),
                                          (_broken_link, "symbolic link to")])
def test_unusable_auvcli_toml_is_refused_not_skipped(tmp_path, monkeypatch, cli, one_line_error, make, needle):
    """An auvcli.toml that is not a readable regular file is refused as --config is (exit 2, one line naming it);
    the shipped paper config is never used behind the user's back."""
    make(tmp_path / "auvcli.toml")
    monkeypatch.chdir(tmp_path)
    one_line_error(cli("trim", "--speed", "1.5"), 2, "auvcli.toml", needle)
    with pytest.raises(Exception, match="auvcli.toml"):
        load_config()  # the Python API follows the same rule


def test_unusable_mission_next_to_the_config_is_refused(tmp_path, monkeypatch, cli, one_line_error):
    """The init folder's missions/example.toml that is a FIFO is refused, not replaced by the shipped mission."""
    from auvcli.cli.cmd_init import init_files

    init_files(tmp_path)
    (tmp_path / "missions" / "example.toml").unlink()
    os.mkfifo(tmp_path / "missions" / "example.toml")
    monkeypatch.chdir(tmp_path)
    one_line_error(cli("follow", "--out", "o"), 2, "missions/example.toml", "not a regular file")
    assert not (tmp_path / "o").exists()


def test_config_named_with_option_says_so(tmp_path, monkeypatch, cli):
    """`auvcli: config: FILE` names how the file was chosen for every origin, --config included."""
    from auvcli.cli.cmd_init import init_files

    init_files(tmp_path)
    monkeypatch.chdir(tmp_path)
    res = cli("trim", "--speed", "1.5", "--config", "sweep.toml")
    assert res.code == 0, res.stderr
    assert res.stderr.splitlines()[0] == "auvcli: config: sweep.toml (named with --config)", res.stderr


def test_shipped_file_texts_are_right(tmp_path, cli):
    """The files `init` copies: the example mission's stated length is its waypoints' (analytic: sum of the six
    leg lengths = 3816.6 m), its header says it is flown by default after init, and no user-facing file
    mentions an issue number."""
    import math
    import re

    from auvcli.config.sections.mission import load_mission

    assert cli("init", str(tmp_path)).code == 0
    text = (tmp_path / "missions" / "example.toml").read_text()
    wps = load_mission(tmp_path / "missions" / "example.toml").waypoints
    km = sum(math.dist(a, b) for a, b in zip(wps[:-1], wps[1:], strict=True)) / 1000.0
    stated = re.search(r"(\w+) legs, ~?([\d.]+) km", text)
    words = ["two", "three", "four", "five", "six", "seven", "eight"]
    assert stated and words.index(stated.group(1).lower()) + 2 == len(wps) - 1, text
    assert float(stated.group(2)) == pytest.approx(km, abs=0.005), (stated.group(2), km)
    assert "--mission configs/missions/example.toml" not in text and "auvcli init" in text
    for p in sorted(tmp_path.rglob("*.toml")):
        assert not re.search(r"\bissues?\b", p.read_text(), re.IGNORECASE), p


def test_missing_or_unusable_vehicle_file_is_named_relative(tmp_path, monkeypatch, cli, one_line_error):
    """The files looked for are named as paths are shown (relative, shipped as configs/...); a FIFO next to the
    config is refused, not skipped for the shipped copy."""
    (tmp_path / "c.toml").write_text('[vehicle]\nfile = "vehicles/none.toml"\n')
    monkeypatch.chdir(tmp_path)
    res = cli("trim", "--speed", "1.5", "--config", "c.toml")
    one_line_error(res, 2, "c.toml: vehicle.file", "not found",
                   "(looked for 'vehicles/none.toml' or 'configs/vehicles/none.toml')")
    (tmp_path / "vehicles").mkdir()
    os.mkfifo(tmp_path / "vehicles" / "nps_auv_ii.toml")
    (tmp_path / "c.toml").write_text('[vehicle]\nfile = "vehicles/nps_auv_ii.toml"\n')
    one_line_error(cli("trim", "--speed", "1.5", "--config", "c.toml"), 2, "vehicle.file",
                   "is not a file (looked for 'vehicles/nps_auv_ii.toml')")
