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
                                     "auvcli: vehicle: vehicles/nps_auv_ii.toml ([vehicle] file of auvcli.toml)"], r.stderr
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
