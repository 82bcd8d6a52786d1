"""``auvcli follow``: report files, JSON metrics, MCAP with Foxglove topics at the epoch, batches, bad missions."""

from __future__ import annotations

import json

import pytest
from mcap.reader import make_reader

from auvcli.mission.spec import epoch_ns

TINY = """
[mission]
waypoints = [[0, 0, 5], [60, 0, 5], [60, 60, 8]]
acceptance_radius_m = 8.0
speed_mps = 1.5
duration_limit_s = 80.0
guidance = "alos"
transient_s = 10.0
log_epoch_utc = "2026-06-01T08:00:00Z"
[mission.current]
kind = "gauss-markov"
speed_mps = 0.1
direction_deg = 45.0
seed = 2
speed_noise = 0.002
speed_limits_mps = [0.05, 0.2]
[mission.autopilot]
dt_s = 0.2
record_every_s = 2.0
"""


@pytest.fixture(scope="module")
def tiny(tmp_path_factory):
    p = tmp_path_factory.mktemp("mission") / "tiny.toml"
    p.write_text(TINY)
    return p


@pytest.fixture(scope="module")
def report(tiny, tmp_path_factory, cli_runner):
    out = tmp_path_factory.mktemp("rep") / "mission"
    res = cli_runner("follow", "--mission", str(tiny), "--out", str(out), "--seeds", "0:2", "--json")
    return res, out


@pytest.fixture(scope="module")
def batch(tiny, tmp_path_factory, cli_runner):
    """Both guidance laws x seeds 0, 1 (4 missions), figures as PNG + SVG at 60 dpi, the page self-contained."""
    out = tmp_path_factory.mktemp("rep") / "batch"
    res = cli_runner("follow", "--mission", str(tiny), "--out", str(out), "--seeds", "0:2", "--guidance", "both",
                     "--format", "png,svg", "--dpi", "60", "--self-contained")
    assert res.code == 0, res.stderr
    return res, out


def test_follow_figure_options(batch, figure_options_checked):
    # issue 22 row 7: the same --format / --dpi / --self-contained as the other reports
    _, out = batch
    figure_options_checked(out, ["track", "errors", "actuators", "current", "batch"],
                           {"track": 11.5, "errors": 11.5, "actuators": 11.5})


def test_follow_writes_report_json_and_mcap(report):
    res, out = report
    assert res.code == 0, res.stderr
    rec = json.loads(res.stdout)
    # analytic: 2 seeds x 1 guidance x 2 laws = 4 runs, in law-major order
    assert [r["law"] for r in rec["runs"]] == ["smc", "smc", "pid", "pid"]
    assert [r["current_seed"] for r in rec["runs"]] == [0, 1, 0, 1]
    for r in rec["runs"]:
        assert {"cross_track_rms_m", "vertical_track_max_m", "rudder_total_variation_rad", "stern_plane_energy_rad2s",
                "leg0_time_s", "finish_time_s"} <= set(r)
    for name in ("index.html", "metrics.csv", "metrics.json", "track.png", "errors.png", "actuators.png",
                 "current.png", "batch.png", "smc.mcap", "pid.mcap", "provenance.json"):
        assert (out / name).is_file(), name
    assert json.loads((out / "metrics.json").read_text())["runs"] == rec["runs"]
    html = (out / "index.html").read_text()
    assert "SMC vs PID" in html and "smc.mcap" in html


def test_mcap_has_foxglove_and_auvcli_topics_stamped_from_the_epoch(report):
    _, out = report
    with open(out / "smc.mcap", "rb") as fh:
        reader = make_reader(fh)
        summary = reader.get_summary()
        topics = {c.topic: summary.schemas[c.schema_id].name for c in summary.channels.values()}
        first = {}
        for _, ch, msg in reader.iter_messages(log_time_order=True):
            first.setdefault(ch.topic, msg.log_time)
    assert topics == {"/state": "auvcli.State", "/control": "auvcli.MissionControl",
                      "/reference": "auvcli.MissionReference", "/tf": "foxglove.FrameTransform",
                      "/vehicle/pose": "foxglove.PoseInFrame", "/mission/path": "foxglove.PosesInFrame"}
    ep = epoch_ns("2026-06-01T08:00:00Z")
    assert set(first.values()) == {ep}  # analytic: t = 0 of every topic is the configured epoch


def test_follow_is_deterministic(report, tiny, tmp_path, cli_runner):
    _, out = report
    out2 = tmp_path / "again"
    res = cli_runner("follow", "--mission", str(tiny), "--out", str(out2), "--seeds", "0:2")
    assert res.code == 0, res.stderr
    for name in ("metrics.csv", "smc.mcap", "pid.mcap", "track.png"):
        assert (out / name).read_bytes() == (out2 / name).read_bytes(), name


@pytest.mark.parametrize("edit, needle", [
    ("waypoints = [[0, 0, 5]]", "at least two waypoints"),
    ("waypoints = [[0, 0, 5], [0, 0, 5]]", "consecutive waypoints must differ"),
    ("waypoints = [[0, 0, 5], [60, 0, -3]]", "above the surface"),
    ("waypoints = [[0, 0, 5], [60, nan, 5]]", "waypoints[1][1]"),
])
def test_bad_mission_exit_2_one_line(edit, needle, tmp_path, cli, one_line_error):
    text = TINY.replace("waypoints = [[0, 0, 5], [60, 0, 5], [60, 60, 8]]", edit)
    p = tmp_path / "bad.toml"
    p.write_text(text)
    res = cli("follow", "--mission", str(p), "--out", str(tmp_path / "out"))
    one_line_error(res, 2, needle, "bad.toml")
    assert not (tmp_path / "out").exists()


def test_bad_options_exit_2(tiny, tmp_path, cli, one_line_error):
    one_line_error(cli("follow", "--mission", str(tiny), "--seeds", "x:y", "--out", str(tmp_path / "o")), 2, "--seeds")
    one_line_error(cli("follow", "--mission", str(tiny), "--guidance", "pure", "--out", str(tmp_path / "o")), 2,
                   "--guidance")
    one_line_error(cli("follow", "--mission", str(tmp_path / "missing.toml"), "--out", str(tmp_path / "o")), 2,
                   "missing.toml")
