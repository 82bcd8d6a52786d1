"""``auvcli simulate`` through the real CLI (in-process), on a short version of the paper scenario."""

from __future__ import annotations

import json

import pytest

from auvcli.logs import read_run
from auvcli.resources import default_config_path

KEYS = ("heading_error_final_deg", "settling_time_s", "overshoot_deg", "reaching_time_s", "reaching_time_bound_s",
        "reaching_time_bound_disturbed_s", "rudder_total_variation_rad", "rudder_reversals", "control_energy",
        "saturation_fraction")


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
    # regression (new-user finding): the course as named values in the config's unit (was [t, 9.999999999999998] pairs)
    assert d["scenario"]["course"] == [{"time_s": 5.0, "heading_deg": 10.0}], d["scenario"]["course"]
    run = read_run(out)
    assert len(run["/state"]) == round(d["duration_s"] / d["dt_s"]) + 1
    assert run.metadata["run"]["rudder_reversals"] == d["rudder_reversals"]
    assert "simulation" in run.metadata["config"]
    # provenance of the log (issue 3/7): versions, config + vehicle hashes, git revision, backend actually used
    from auvcli.provenance import file_sha256
    from auvcli.vehicle.plant import resolve_backend

    prov = run.metadata["provenance"]
    assert prov["simulation_backend"] == resolve_backend("auto", 1) and prov["plant"] == "nonlinear", prov
    assert prov["config"]["sha256"] == file_sha256(short_config), prov["config"]
    assert prov["config"]["vehicle"]["sha256"] and len(prov["config"]["vehicle"]["sha256"]) == 64
    assert {"numpy", "mcap", "auvcli"} <= set(prov["versions"]) and "revision" in prov["git"], prov


def _with_epoch(short_config, tmp_path, epoch):
    p = tmp_path / "epoch.toml"
    text = short_config.read_text()
    assert "\n[simulation]\n" in text
    p.write_text(text.replace("\n[simulation]\n", f'\n[simulation]\nlog_epoch_utc = "{epoch}"\n', 1))
    return p


def test_mcap_has_foxglove_topics_and_a_real_epoch(cli, short_config, tmp_path, mcap_first_times):
    """The log is stamped from [simulation] log_epoch_utc (default 2026-01-01T00:00:00Z, not 1970) and has the
    Foxglove pose and transform topics; the same config gives the same bytes."""
    from auvcli.logs.epoch import epoch_ns

    first_times = mcap_first_times
    a = tmp_path / "a.mcap"
    assert cli("simulate", "--speed", "1.5", "--config", str(short_config), "--out", str(a)).code == 0
    topics, first = first_times(a)
    assert topics == {"/state": "auvcli.State", "/control": "auvcli.Control", "/reference": "auvcli.Reference",
                      "/tf": "foxglove.FrameTransform", "/vehicle/pose": "foxglove.PoseInFrame"}
    # analytic: t = 0 of every topic is the documented default epoch, 2026-01-01T00:00:00Z = 1767225600 s
    assert set(first.values()) == {1_767_225_600 * 10**9}
    cfg = _with_epoch(short_config, tmp_path, "2031-02-03T04:05:06Z")
    b, c = tmp_path / "b.mcap", tmp_path / "c.mcap"
    for p in (b, c):
        res = cli("simulate", "--speed", "1.5", "--config", str(cfg), "--out", str(p))
        assert res.code == 0, res.stderr
    assert set(first_times(b)[1].values()) == {epoch_ns("2031-02-03T04:05:06Z")}  # analytic: the configured epoch
    assert b.read_bytes() == c.read_bytes()  # analytic: same config, same bytes


@pytest.mark.parametrize("epoch", ["9999-12-31T23:59:59Z", "2262-04-12T00:00:00Z", "1969-12-31T23:59:59Z",
                                   "yesterday"])
def test_log_epoch_out_of_range_is_a_config_error(cli, one_line_error, short_config, tmp_path, epoch):
    """An epoch outside 1970 .. 2262 (int64 ns since 1970) is refused by the config reader: exit 2, one line."""
    cfg = _with_epoch(short_config, tmp_path, epoch)
    out = tmp_path / "x.mcap"
    one_line_error(cli("simulate", "--speed", "1.5", "--config", str(cfg), "--out", str(out)), 2,
                   "epoch.toml", "simulation.log_epoch_utc", "1970 to before 2262")
    assert not out.exists()


def test_text_output(cli, short_config):
    res = cli("simulate", "--speed", "0.75", "--config", str(short_config), "--plant", "linear")
    assert res.code == 0, res.stderr
    assert "tanh" in res.stdout and "rudder total variation" in res.stdout and "eq. 22" in res.stdout
    assert "settings:" not in res.stdout, "the paper scenario has no non-default plant settings"
    assert "max||Delta f||" in res.stdout


def test_text_header_names_non_default_settings(cli, short_config, tmp_path):
    """The header states a current, actuator lag, saturation off and ground-referenced sway when set."""
    import re

    text = short_config.read_text()
    settings = {"current_ned_mps": "[0.0, 0.1, 0.0]", "actuator_lag": "true", "rudder_saturation": "false",
                "sway_reference": '"ground"'}
    for key, value in settings.items():  # replace the shipped line, or add it to [simulation]
        text, n = re.subn(rf"(?m)^{key}\s*=.*$", f"{key} = {value}", text)
        if n == 0:
            text = text.replace("[simulation]\n", f"[simulation]\n{key} = {value}\n", 1)
        assert len(re.findall(rf"(?m)^{key}\s*=", text)) == 1, f"{key} not set exactly once"
    cfg = tmp_path / "settings.toml"
    cfg.write_text(text)
    res = cli("simulate", "--speed", "1.5", "--config", str(cfg))  # nonlinear: the linear model has no current
    assert res.code == 0, res.stderr
    header = next(line for line in res.stdout.splitlines() if line.startswith("settings:"))
    for needle in ("ocean current [0, 0.1, 0] m/s NED", "actuator lag on", "rudder saturation OFF",
                   "relative to the ground"):
        assert needle in header, f"{needle!r} not in {header!r}"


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


def test_half_turn_short_of_the_command_has_no_overshoot(cli, tmp_path):
    # issue 22 T22: 10 deg -> -170 deg, still water; at 1.5 m/s with sign the vehicle ends ~94 deg short
    text = default_config_path().read_text()
    text = text.replace("initial_heading_deg = 0.0", "initial_heading_deg = 10.0")
    text = text.replace("heading_deg = 30.0", "heading_deg = -170.0").replace('kind = "sinusoid"', 'kind = "none"')
    text = text.replace('file = "vehicles/nps_auv_ii.toml"',
                        f'file = "{(default_config_path().parent / "vehicles" / "nps_auv_ii.toml").as_posix()}"')
    cfg = tmp_path / "half_turn.toml"
    cfg.write_text(text)
    res = cli("simulate", "--speed", "1.5", "--switching", "sign", "--config", str(cfg), "--json")
    assert res.code == 0, res.stderr
    d = json.loads(res.stdout)
    # regression: still far short of the command at the end of the 200 s
    assert abs(d["heading_error_final_deg"]) > 45.0, d["heading_error_final_deg"]
    # analytic (definition): a response that has not reached the command has not passed it (main printed 266 deg)
    assert d["overshoot_deg"] == 0.0, d["overshoot_deg"]


@pytest.fixture(scope="module")
def saturating_config(tmp_path_factory):
    # issue 22 row 6: poles 0, -0.6, -0.7 and eta 0.01 drive the rudder into its +-20 deg limit
    text = default_config_path().read_text()
    text = text.replace("poles = [0.0, -0.41, -0.42]", "poles = [0.0, -0.6, -0.7]")
    text = text.replace('eta_rule = "proportional"', 'eta_rule = "constant"')
    text = text.replace("eta_ref = 0.002", "eta_ref = 0.01")
    text = text.replace("duration_s = 200.0", "duration_s = 60.0")
    text = text.replace('file = "vehicles/nps_auv_ii.toml"',
                        f'file = "{(default_config_path().parent / "vehicles" / "nps_auv_ii.toml").as_posix()}"')
    p = tmp_path_factory.mktemp("cfg") / "saturating.toml"
    p.write_text(text)
    return p


def test_reaching_bound_not_applicable_when_the_rudder_saturated(cli, saturating_config):
    res = cli("simulate", "--speed", "0.75", "--config", str(saturating_config), "--json")
    assert res.code == 0, res.stderr
    d = json.loads(res.stdout)
    # regression: this design saturates the rudder and reaches later than the (unsaturated) bound says
    assert d["saturation_fraction"] > 0 and d["reaching_time_s"] > d["reaching_time_bound_disturbed_s"], d
    assert d["reaching_time_bound_applies"] is False  # analytic: saturated -> the bound's assumption fails
    assert d["reaching_time_within_bound"] is None  # analytic: a bound that does not apply says nothing
    res = cli("simulate", "--speed", "0.75", "--config", str(saturating_config))
    assert res.code == 0, res.stderr
    rows = [ln for ln in res.stdout.splitlines() if "|sigma0|" in ln]
    assert len(rows) == 2 and all("n/a (saturated)" in ln for ln in rows), res.stdout
    # issue 22 (new-user trial): "n/a (saturated) s" had a stray unit and pushed its column out of line
    assert all(ln.endswith("n/a (saturated)") for ln in rows), rows
    table = [ln for ln in res.stdout.splitlines() if ln.startswith("  ")]
    end = len(rows[0])  # "  " + label column + " " + value: every value ends in this column
    assert len(table) == 11 and all(ln[end - 1] != " " and ln[end:end + 1] in ("", " ") for ln in table), table
    assert "bounds not applicable: the rudder saturated" in res.stdout and "unsaturated" in res.stdout, res.stdout


def test_reaching_bound_applies_without_saturation(cli, short_config):
    res = cli("simulate", "--speed", "1.5", "--config", str(short_config), "--json")
    d = json.loads(res.stdout)
    # regression: the paper's design does not saturate the rudder; the bound is shown as a number
    assert d["saturation_fraction"] == 0.0 and d["reaching_time_bound_applies"] is True, d
    assert d["reaching_time_within_bound"] is True, d  # regression: the NPS AUV II reaches within it
    res = cli("simulate", "--speed", "1.5", "--config", str(short_config))
    assert "n/a (saturated)" not in res.stdout and "not applicable" not in res.stdout, res.stdout


def _with_epoch_literal(short_config, tmp_path, literal):
    """The short config with ``log_epoch_utc = LITERAL`` written as given (a TOML date-time without quotes)."""
    p = tmp_path / "epoch.toml"
    text = short_config.read_text()
    p.write_text(text.replace("\n[simulation]\n", f"\n[simulation]\nlog_epoch_utc = {literal}\n", 1))
    return p


def test_toml_offset_date_time_and_offsets_are_exact_instants(cli, short_config, tmp_path):
    """A TOML offset date-time (no quotes) is accepted; an offset (+02:00), quoted or not, is that instant in UTC."""
    from mcap.reader import make_reader

    from auvcli.logs.epoch import epoch_ns

    for i, literal in enumerate(["2031-02-03T04:05:06Z", "2031-02-03T06:05:06+02:00", '"2031-02-03T06:05:06+02:00"']):
        cfg = _with_epoch_literal(short_config, tmp_path, literal)
        out = tmp_path / f"{i}.mcap"
        res = cli("simulate", "--speed", "1.5", "--config", str(cfg), "--out", str(out))
        assert res.code == 0, (literal, res.stderr)
        with open(out, "rb") as fh:
            first = next(iter(make_reader(fh).iter_messages(log_time_order=True)))[2].log_time
        assert first == epoch_ns("2031-02-03T04:05:06Z"), literal  # analytic: 04:05:06 UTC = 06:05:06 at +02:00
        # the config is recorded as written (a TOML date-time as ISO-8601 text): the same instant
        assert epoch_ns(read_run(out).metadata["config"]["simulation"]["log_epoch_utc"]) == first


@pytest.mark.parametrize("literal, needle", [("2031-02-03T04:05:06", "local date-time"),
                                             ("2031-02-03", "local date"),
                                             ("04:05:06", "local time"),
                                             ('"2031-02-03T04:05:06"', "no UTC offset")])
def test_log_epoch_without_offset_is_refused(cli, one_line_error, short_config, tmp_path, literal, needle):
    """A time without an offset is not one instant: exit 2, one line naming the key and asking for an offset or Z."""
    cfg = _with_epoch_literal(short_config, tmp_path, literal)
    out = tmp_path / "x.mcap"
    one_line_error(cli("simulate", "--speed", "1.5", "--config", str(cfg), "--out", str(out)), 2,
                   "epoch.toml", "simulation.log_epoch_utc", needle, "offset or Z")
    assert not out.exists()
