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
        # analytic (new-user finding): the reversals are counts, integers in the JSON as in metrics.csv (were 12534.0)
        assert type(r["rudder_reversals"]) is int and type(r["stern_plane_reversals"]) is int, r
    for name in ("index.html", "metrics.csv", "metrics.json", "track.png", "errors.png", "actuators.png",
                 "current.png", "batch.png", "smc.mcap", "pid.mcap", "provenance.json"):
        assert (out / name).is_file(), name
    assert json.loads((out / "metrics.json").read_text())["runs"] == rec["runs"]
    html = (out / "index.html").read_text()
    assert "SMC vs PID" in html and "smc.mcap" in html


def test_plot_of_a_follow_log_draws_the_fin_limit(report, cli, tmp_path):
    """trial #11: a follow log records its fin limit, so `plot` draws the limit lines on both fins."""
    import math

    from auvcli.logs.read import read_log
    from auvcli.report.run_figures import actuators

    _, out = report
    run = read_log(out / "smc.mcap")
    assert run.metadata["actuator_limits"] == {"fin_limit_rad": math.radians(20.0)}  # published: +-20 deg fins
    fig = actuators(run)
    limits = [[ln for ln in ax.get_lines() if ln.get_linestyle() == "--"] for ax in fig.axes]
    assert [len(x) for x in limits] == [2, 2, 0]  # rudder, stern plane: +-limit; propeller: none
    res = cli("plot", str(out / "smc.mcap"), "--out", str(tmp_path / "p"))
    assert res.code == 0, res.stderr


def test_every_link_of_the_page_resolves(report, broken_links_of):
    # analytic: every href/src is a file of the folder, an anchor of the page or a header link (issue 22 row 2)
    res, out = report
    assert res.code == 0, res.stderr
    assert broken_links_of(out) == []


def test_mcap_has_foxglove_and_auvcli_topics_stamped_from_the_epoch(report, mcap_first_times):
    _, out = report
    topics, first = mcap_first_times(out / "smc.mcap")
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


def test_api_follow_gives_the_cli_result(report, tiny):
    """regression: auvcli.follow flies the same library call as the CLI: its record() is the CLI's --json."""
    import auvcli
    from auvcli.cli.app import dumps
    from auvcli.output.serialize import json_safe

    res, _ = report
    result = auvcli.follow(tiny, seeds=range(0, 2))
    cli_rec = json.loads(res.stdout)
    assert cli_rec.pop("vehicle") == "nps_auv_ii"  # the CLI's JSON ends with the vehicle's name and title
    assert cli_rec.pop("vehicle_title") == "NPS AUV II"
    assert json.loads(dumps(json_safe(result.summary()))) == cli_rec
    assert list(result.to_pandas()["law"]) == ["smc", "smc", "pid", "pid"]


@pytest.mark.slow
def test_outputs_record_the_sensors_fins_and_filter_flown(report, tiny, tmp_path, cli_runner):
    """metrics.json, the page and provenance.json say what was flown: the default run its [sensors] (the
    config's values, e.g. attitude_noise_deg = 0.05), navigation filter, fin lag (vehicle file: 0.1 s) and rate
    limit (30 deg/s) and reference filter; ``--ideal-sensors`` sensors and filter null, the same fins
    (regression: provenance.json was byte-identical for both and said sensors enabled for the ideal run)."""
    res, out = report
    loop = json.loads((out / "metrics.json").read_text())["loop"]
    assert json.loads(res.stdout)["loop"] == loop
    assert loop["sensors"]["attitude_noise_deg"] == 0.05 and loop["sensors"]["dvl_rate_hz"] == 5.0
    assert loop["navigation_filter"]["filter_current_time_constant_s"] == 30.0
    assert loop["fins"] == {"time_constant_s": 0.1, "rate_limit_deg_s": 30.0}
    assert loop["reference_filter"]["heading_rate_limit_deg_s"] == 10.0
    ideal = tmp_path / "ideal"
    r2 = cli_runner("follow", "--mission", str(tiny), "--out", str(ideal), "--seeds", "0:2", "--ideal-sensors")
    assert r2.code == 0, r2.stderr
    loop2 = json.loads((ideal / "metrics.json").read_text())["loop"]
    assert loop2["sensors"] is None and loop2["navigation_filter"] is None
    assert loop2["fins"] == loop["fins"] and loop2["reference_filter"] == loop["reference_filter"]
    p1, p2 = (json.loads((d / "provenance.json").read_text()) for d in (out, ideal))
    assert p1["extra"]["loop"] == loop and p2["extra"]["loop"] == loop2
    for folder, says in ((out, "measured signals"), (ideal, "ideal signals")):
        html = (folder / "index.html").read_text()
        row = html.split("sensors, fins, reference filter</th>")[1].split("</tr>")[0]
        assert says in row and "lag 0.1 s, rate limit 30°/s" in row, row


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


def test_mission_epoch_past_2262_is_a_config_error(tmp_path, cli, one_line_error):
    """T15: no OverflowError in the MCAP writer: the reader refuses the epoch, naming the file and the key."""
    p = tmp_path / "late.toml"
    p.write_text(TINY.replace('"2026-06-01T08:00:00Z"', '"9999-12-31T23:59:59Z"'))
    out = tmp_path / "o"
    one_line_error(cli("follow", "--mission", str(p), "--out", str(out)), 2, "late.toml", "mission.log_epoch_utc",
                   "before 2262")
    assert not out.exists()


def test_bad_options_exit_2(tiny, tmp_path, cli, one_line_error):
    one_line_error(cli("follow", "--mission", str(tiny), "--seeds", "x:y", "--out", str(tmp_path / "o")), 2, "--seeds")
    one_line_error(cli("follow", "--mission", str(tiny), "--guidance", "pure", "--out", str(tmp_path / "o")), 2,
                   "--guidance")
    one_line_error(cli("follow", "--mission", str(tmp_path / "missing.toml"), "--out", str(tmp_path / "o")), 2,
                   "missing.toml")


# ------------------------------------------------------------------ issue 22: option and mission checks


@pytest.mark.parametrize("args, needles", [
    (("--seeds", "100000000000000000000000"), ("--seeds", "2**63-1")),
    (("--seeds", "1,1"), ("--seeds", "distinct")),
    (("--seeds", "3:3"), ("--seeds", "0 seeds")),
    (("--laws", "smc,smc"), ("--laws", "at most once")),
    (("--laws", "smc,"), ("--laws", "an empty item")),  # was accepted as "smc"
    (("--mission", ""), ("--mission", "not a regular file")),
])
def test_bad_follow_options_name_the_option(tiny, tmp_path, cli, one_line_error, args, needles):
    """Issue 22 T23: seeds beyond the config's bound, duplicate seeds or laws, an empty --mission: one line."""
    base = () if "--mission" in args else ("--mission", str(tiny))
    one_line_error(cli("follow", *base, *args, "--out", str(tmp_path / "o")), 2, *needles)
    assert not (tmp_path / "o").exists()


def test_huge_seed_range_refused_before_it_is_built(tiny, tmp_path, cli, one_line_error):
    """Issue 22 T9: A:B is counted, not listed: 2 million seeds are refused with < 1 MB allocated
    (the list would take ~70 MB; regression bound)."""
    import tracemalloc

    tracemalloc.start()
    try:
        res = cli("follow", "--mission", str(tiny), "--seeds", "0:2000000", "--out", str(tmp_path / "o"))
        peak = tracemalloc.get_traced_memory()[1]
    finally:
        tracemalloc.stop()
    one_line_error(res, 2, "--seeds", "2000000 seeds", "1 to 64")
    assert peak < 1_000_000, peak


@pytest.mark.parametrize("edit, code, needles", [
    # analytic: the trimmable propeller range of the NPS AUV II is ~160..1470 rpm (0.2..1.85 m/s)
    ("propeller_rpm = 5000", 3, ("bad.toml", "mission.propeller_rpm", "5000 rpm", "trimmable range")),
    ("speed_mps = 1.5\nwaypoints = [[0, 0, 5], [1e300, 0, 5]]", 2, ("bad.toml", "mission.waypoints[1][0]", "1e+300")),
    ("speed_mps = 1.5\nwaypoints = [[0, 0, 5], [0, -1.5e308, 5]]", 2, ("bad.toml", "mission.waypoints[1][1]",
                                                                      "1000000")),
])
def test_mission_values_named_with_file_and_key(tmp_path, cli, one_line_error, edit, code, needles):
    """Issue 22 T20, T14: an untrimmable propeller_rpm is infeasible (3), coordinates are bounded (2)."""
    text = TINY.replace("speed_mps = 1.5\n", "").replace("waypoints = [[0, 0, 5], [60, 0, 5], [60, 60, 8]]\n", "")
    p = tmp_path / "bad.toml"
    p.write_text(text.replace("[mission]\n", f"[mission]\n{edit}\n" if "waypoints" in edit else
                              f"[mission]\nwaypoints = [[0, 0, 5], [60, 0, 5]]\n{edit}\n", 1))
    one_line_error(cli("follow", "--mission", str(p), "--out", str(tmp_path / "o")), code, *needles)
    assert not (tmp_path / "o").exists()


def test_range_ends_are_stated_in_the_help(cli):
    """Issue 22 row 11: --seeds A:B excludes B, --speeds START:STOP includes STOP; each help says so."""
    follow = " ".join(cli("follow", "--help").stdout.split())
    sweep = " ".join(cli("sweep", "--help").stdout.split())
    assert "B-1; B excluded" in follow, follow
    assert "STOP included" in sweep and "0.5:2.0 ends at 2.0" in sweep, sweep


def test_unfinished_mission_says_why_on_stderr_in_json_and_on_the_page(report):
    # issue 22 row 5: TINY (120 m of path, 80 s at 1.5 m/s) ends on its last leg when the limit comes
    res, out = report
    assert res.code == 0, res.stderr  # a mission cut by its duration limit is a result, not a fault
    warn = [x for x in res.stderr.splitlines() if "did not finish" in x]
    assert len(warn) == 1, res.stderr  # one line for the whole batch
    assert "4 of 4 runs" in warn[0] and "leg 1 (p1->p2)" in warn[0] and "duration_limit_s" in warn[0], warn[0]
    assert "tiny.toml" in warn[0] and "80 s" in warn[0], warn[0]
    rec = json.loads(res.stdout)
    assert rec["duration_limit_s"] == 80.0
    for r in rec["runs"]:
        assert r["finished"] is False and r["finish_reason"] == "duration limit" and r["end_leg"] == 1
        # regression (issue 22: 19.9 m; issue 24: 21.5-21.7 m, the fins' lag and rate limit, the reference filter
        # and the default sensors turn onto the first leg a little later)
        assert r["distance_left_m"] == pytest.approx(21.6, abs=0.5)
    assert "finish_reason" in (out / "metrics.csv").read_text().splitlines()[0]
    page = (out / "index.html").read_text()
    assert "no: duration limit on leg 1, 21 m left" in page or "no: duration limit on leg 1, 22 m left" in page


STEEP = TINY.replace("waypoints = [[0, 0, 5], [60, 0, 5], [60, 60, 8]]", "waypoints = [[0, 0, 5], [1, 0, 95]]") \
    .replace("acceptance_radius_m = 8.0", "acceptance_radius_m = 5.0").replace("duration_limit_s = 80.0",
                                                                            "duration_limit_s = 150.0")


def test_steep_leg_is_not_finished_far_from_its_waypoint(tmp_path, cli):
    # issue 22 T8: the vehicle cannot dive at 89 deg; it reaches 95 m depth ~110 m north of p1 (main:
    # "finished" at 114 s, 113 m away, by the along-track plane). Arrival = inside the 5 m sphere only.
    p = tmp_path / "steep.toml"
    p.write_text(STEEP)
    res = cli("follow", "--mission", str(p), "--out", str(tmp_path / "o"), "--json", "--laws", "smc")
    assert res.code == 0, res.stderr
    (r,) = json.loads(res.stdout)["runs"]
    assert r["finished"] is False and r["finish_time_s"] is None and r["finish_reason"] == "missed waypoint"
    assert r["distance_left_m"] > 100.0  # analytic: > 100 m north of p1 (a 30 deg dive covers 155 m north)
    warn = [x for x in res.stderr.splitlines() if "did not finish" in x]
    assert len(warn) == 1 and "p1 passed outside its sphere of acceptance" in warn[0], res.stderr
    assert "acceptance_radius_m" in warn[0]
    html = (tmp_path / "o" / "index.html").read_text(encoding="utf-8")
    assert "SMC ([mission.autopilot])</th>" in html and "PID baseline" not in html  # only the law flown


def test_diverging_run_exits_3_naming_the_run_and_time(tmp_path, cli, one_line_error):
    # issue 22 T7: a current that may reach 1000 m/s makes the state non-finite (main: cross-track RMS
    # 4e36 m, exit 0, report written). As simulate: exit 3, the run and the time named, nothing written.
    p = tmp_path / "wild.toml"
    p.write_text(TINY.replace("speed_limits_mps = [0.05, 0.2]", "speed_limits_mps = [0.05, 1000]")
                 .replace("speed_noise = 0.002", "speed_noise = 1000"))
    res = cli("follow", "--mission", str(p), "--out", str(tmp_path / "o"))
    one_line_error(res, 3, "diverged", "smc mission 0: alos, current seed 2", "t = ", "wild.toml")
    assert not (tmp_path / "o").exists()


SURFACE = TINY.replace("waypoints = [[0, 0, 5], [60, 0, 5], [60, 60, 8]]",
                       "waypoints = [[0, 0, 0], [100, 0, 0], [100, 100, 0]]").replace("duration_limit_s = 80.0",
                                                                                     "duration_limit_s = 200.0")


@pytest.fixture(scope="module")
def surface(tmp_path_factory, cli_runner):
    d = tmp_path_factory.mktemp("surface")
    (d / "surface.toml").write_text(SURFACE)
    res = cli_runner("follow", "--mission", str(d / "surface.toml"), "--out", str(d / "o"), "--json")
    return res, d / "o"


def test_rising_above_the_surface_is_noticed(surface):
    # issue 22 T23: depth-0 waypoints; the vehicle overshoots to z < 0 (regression: -0.03 m SMC,
    # -0.17 m PID), which the model (no free surface) cannot represent: warned and in the JSON
    res, _ = surface
    assert res.code == 0, res.stderr
    warn = [x for x in res.stderr.splitlines() if "above the surface" in x]
    assert len(warn) == 1 and "2 of 2 runs" in warn[0] and "surface.toml" in warn[0], res.stderr
    for r in json.loads(res.stdout)["runs"]:
        assert r["finished"] is True and r["finish_reason"] == "finished"
        assert r["above_surface"] is True and r["min_depth_m"] < 0.0


def test_mission_log_ends_at_the_finish(surface):
    # issue 22 row 11: the log ended at the duration limit (200 s), 80 m of flight past the finish
    res, out = surface
    runs = json.loads(res.stdout)["runs"]
    ep = epoch_ns("2026-06-01T08:00:00Z")
    for law, r in zip(("smc", "pid"), runs, strict=True):
        with open(out / f"{law}.mcap", "rb") as fh:
            last = max(m.log_time for _, ch, m in make_reader(fh).iter_messages() if ch.topic == "/state")
        # analytic: the first recorded sample (every 2 s) at or after the finish
        assert r["finish_time_s"] <= (last - ep) / 1e9 < r["finish_time_s"] + 2.0, (law, last, r["finish_time_s"])


def test_pid_alone_titles_the_page_and_an_empty_finish_panel_says_why(tiny, tmp_path, cli, monkeypatch):
    # issue 22 (new-user trial): `--laws pid` was titled "SMC vs PID"; batch.png's finish-time panel was
    # empty over a meaningless +-0.04 axis when no run finished (TINY: none does in 80 s)
    import auvcli.report.mission_figures as F

    drawn, draw = [], F.batch_metrics
    monkeypatch.setattr(F, "batch_metrics", lambda result: drawn.append(draw(result)) or drawn[-1])
    out = tmp_path / "pid"
    res = cli("follow", "--mission", str(tiny), "--out", str(out), "--seeds", "0:2", "--laws", "pid")
    assert res.code == 0, res.stderr
    html = (out / "index.html").read_text(encoding="utf-8")
    assert "<h1>Path following of the NPS AUV II: 2-leg mission, PID</h1>" in html and "SMC vs PID" not in html
    # issue 22 (new-user trial): the settings listed the SMC law that was not flown
    assert "PID baseline</th>" in html and "SMC ([mission.autopilot])" not in html
    finish = drawn[0].axes[1]
    assert [t.get_text() for t in finish.texts] == ["no run finished"]
    assert list(finish.get_yticks()) == []  # analytic: no axis values for no data


WRONG_DEPTH = '''class WrongDepth:
    """A depth law that has lost the plot: the stern plane held 0.3 rad up from trim whatever the depth."""

    plane = "depth"
    parameters = {"up": 0.3}
    memory = 0

    @staticmethod
    def law(t, dt, x, e, ref, u_trim, p, m):
        return u_trim - p[0] + 0.0 * x[8]
'''


@pytest.mark.slow
def test_a_law_that_loses_its_track_is_blamed_not_the_mission(tmp_path, cli):
    """trial #14: a wrong depth law climbs far above the track and the surface. The warnings name the
    track error and the law, not "raise acceptance_radius_m" / "keep waypoints deeper" (which do not fit)."""
    (tmp_path / "wrong_depth.py").write_text(WRONG_DEPTH)
    p = tmp_path / "tiny.toml"
    p.write_text(TINY.replace("duration_limit_s = 80.0", "duration_limit_s = 300.0"))
    res = cli("follow", "--mission", str(p), "--out", str(tmp_path / "o"), "--json",
              "--laws", f"{tmp_path / 'wrong_depth.py'}:WrongDepth")
    assert res.code == 0, res.stderr
    (r,) = json.loads(res.stdout)["runs"]
    # regression: ~271 m off the track (> 10 acceptance radii, 80 m; > 2 legs, 120 m), ~266 m above the surface
    assert r["vertical_track_max_m"] > 200.0 and r["min_depth_m"] < -200.0
    warns = [x for x in res.stderr.splitlines() if "warning:" in x]
    assert len(warns) == 2, res.stderr
    for w in warns:
        assert "check that law's signs and gains" in w, w
        assert "acceptance_radius_m" not in w and "keep waypoints deeper" not in w, w
    assert "vertical-track error up to" in warns[0] and "(depth law)" in warns[0]
