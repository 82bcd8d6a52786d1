"""``auvcli simulate`` through the real CLI (in-process), on a short version of the paper scenario."""

from __future__ import annotations

import json

import pytest

from auvcli.logs import read_run
from auvcli.resources import default_config_path

KEYS = ("heading_error_final_deg", "settling_time_s", "overshoot_deg", "reaching_time_s", "reaching_time_bound_s",
        "rudder_total_variation_rad", "rudder_reversals", "control_energy", "saturation_fraction")


@pytest.fixture(scope="module")
def short_config(tmp_path_factory):
    # The shipped config with a 10 deg step and 60 s (the 30 deg step takes ~200 s; see the unit tests).
    text = default_config_path().read_text()
    text = text.replace("duration_s = 200.0", "duration_s = 60.0").replace("heading_deg = 30.0", "heading_deg = 10.0")
    text = text.replace('file = "vehicles/nps_auv_ii.toml"',
                        f'file = "{(default_config_path().parent / "vehicles" / "nps_auv_ii.toml").as_posix()}"')
    p = tmp_path_factory.mktemp("cfg") / "short.toml"
    p.write_text(text)
    return p


def test_json_metrics_and_mcap(cli, short_config, tmp_path):
    out = tmp_path / "run.mcap"
    res = cli("simulate", "--speed", "1.5", "--switching", "sign", "--config", str(short_config), "--out", str(out),
              "--json")
    assert res.code == 0, res.stderr
    d = json.loads(res.stdout)
    for k in KEYS:
        assert k in d, f"JSON lacks {k}"
    assert d["speed_mps"] == 1.5 and d["switching"] == "sign"
    # regression/claim: the 10 deg step is reached at 1.5 m/s within 60 s
    assert abs(d["heading_error_final_deg"]) < 0.5, d["heading_error_final_deg"]
    assert "assum" in d["scenario"]["assumption"]
    run = read_run(out)
    assert len(run["/state"]) == round(d["duration_s"] / d["dt_s"]) + 1
    assert run.metadata["run"]["rudder_reversals"] == d["rudder_reversals"]
    assert "simulation" in run.metadata["config"]


def test_text_output(cli, short_config):
    res = cli("simulate", "--speed", "0.75", "--config", str(short_config), "--plant", "linear")
    assert res.code == 0, res.stderr
    assert "tanh" in res.stdout and "rudder total variation" in res.stdout and "eq. 22" in res.stdout


@pytest.mark.parametrize("args, code, needle", [
    (("--speed", "-1"), 2, "--speed"),
    (("--speed", "0.75", "--switching", "relay"), 2, "--switching"),
    (("--speed", "0.75", "--plant", "cubic"), 2, "--plant"),
    (("--speed", "2.5"), 3, "rpm"),
])
def test_bad_input_one_line(cli, one_line_error, args, code, needle):
    one_line_error(cli("simulate", *args), code, needle)


def test_out_into_missing_folder_writes_nothing(cli, one_line_error, short_config, tmp_path):
    target = tmp_path / "nope" / "run.mcap"
    one_line_error(cli("simulate", "--speed", "1.5", "--config", str(short_config), "--out", str(target)), 2,
                   "nope")
    assert not target.exists()
