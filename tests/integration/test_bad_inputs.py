"""Bad input through the real CLI (in-process): exit status, one line on stderr, no traceback,
nothing written. Exit statuses are the project's contract (*analytic*): 2 usage/config,
3 physically infeasible, 1 failed check, 130 interrupted.
"""

from __future__ import annotations

from pathlib import Path

import pytest

BAD_SPEEDS = [("-1", "-1"), ("0", "0"), ("nan", "nan"), ("inf", "inf"), ("-inf", "-inf"), ("fast", "fast"),
              ("", "")]


def command_exists(cli, name: str) -> bool:
    return cli(name, "--help").code == 0


def require(cli, name: str) -> None:
    if not command_exists(cli, name):
        pytest.skip(f"`auvcli {name}` is not implemented yet (being written in parallel); test waits for it")


# ------------------------------------------------------------------------------ speeds


@pytest.mark.parametrize("command", ["trim", "linearize"])
@pytest.mark.parametrize("speed, needle", BAD_SPEEDS)
def test_bad_speed(cli, one_line_error, command, speed, needle):
    res = cli(command, "--speed", speed)
    one_line_error(res, 2, "--speed", needle)


@pytest.mark.parametrize("command", ["trim", "linearize"])
def test_speed_beyond_propeller_limit_is_infeasible(cli, one_line_error, command):
    # 2.5 m/s needs ~2000 rpm, beyond the vehicle data's 1500 rpm limit (reference: trim above ~1.88 m/s)
    res = cli(command, "--speed", "2.5")
    one_line_error(res, 3, "rpm", "1500")


def test_speed_at_paper_point_works(cli):
    res = cli("trim", "--speed", "1.5", "--json")
    # success: only the lines naming the config and its vehicle file (issue 16, 22), stdout stays pure JSON
    lines = res.stderr.splitlines()
    assert res.code == 0 and len(lines) == 2 and lines[0].startswith("auvcli: config: "), res.stderr
    assert lines[1].startswith("auvcli: vehicle: "), res.stderr


# ------------------------------------------------------------------------------ options


def test_unknown_method(cli, one_line_error):
    res = cli("linearize", "--speed", "1.5", "--method", "magic")
    one_line_error(res, 2, "--method", "magic", "numeric", "analytic")


@pytest.mark.parametrize("args, needle", [
    (("trim",), "missing option '--speed'"),
    (("trim", "--speed", "1", "--bogus"), "no such option: --bogus"),
    (("fly",), "no such command 'fly'"),
    (("trim", "--speed"), "--speed"),
])
def test_typer_usage_errors_one_line(cli, one_line_error, args, needle):
    one_line_error(cli(*args), 2, needle)


def test_help_exits_zero(cli):
    for args in ((), ("--help",), ("trim", "--help")):
        res = cli(*args)
        assert res.code == 0 and "Usage" in res.stdout, (args, res)


def test_internal_error_is_not_hidden(cli, monkeypatch):
    """An unexpected exception is a bug: it must surface with its traceback, not as a user error."""
    import auvcli.cli.cmd_trim as cmd

    def broken(*a, **k):
        raise RuntimeError("internal bug")

    monkeypatch.setattr(cmd, "trim", broken)
    with pytest.raises(RuntimeError, match="internal bug"):
        cli("trim", "--speed", "1")


def test_ctrl_c_one_line_130(cli, one_line_error, monkeypatch):
    import auvcli.cli.cmd_trim as cmd

    def interrupted(*a, **k):
        raise KeyboardInterrupt

    monkeypatch.setattr(cmd, "trim", interrupted)
    one_line_error(cli("trim", "--speed", "1"), 130, "interrupted")


def test_traceback_for_internal_error_in_subprocess(tmp_path):
    """Out of process, the same bug prints a Python traceback (exit 1)."""
    import subprocess
    import sys

    code = ("import auvcli.cli.cmd_trim as c\n"
            "def f(*a, **k): raise RuntimeError('internal bug')\n"
            "c.trim = f\n"
            "from auvcli.cli import main\n"
            "main(['trim', '--speed', '1'])\n")
    res = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=60)
    assert res.returncode == 1 and "Traceback" in res.stderr and "internal bug" in res.stderr, res.stderr


# ------------------------------------------------------------------------------ config files


def cfg(tmp_path: Path, text: str) -> str:
    p = tmp_path / "scenario.toml"
    p.write_text(text)
    return str(p)


@pytest.mark.parametrize("text, needles", [
    ("[vehicle\n", ("scenario.toml", "TOML syntax error", "line 1")),
    ("[vehicle]\nwater_densty_kg_m3 = 1000.0\n", ("vehicle.water_densty_kg_m3", "unknown key",
                                                  "did you mean 'water_density_kg_m3'")),
    ("[vehicel]\n", ("unknown section [vehicel]", "allowed sections")),
    ('[vehicle]\nwater_density_kg_m3 = "salty"\n', ("vehicle.water_density_kg_m3", "string 'salty'", "> 0")),
    ("[vehicle]\nwater_density_kg_m3 = true\n", ("vehicle.water_density_kg_m3", "boolean True")),
    ("[vehicle]\nwater_density_kg_m3 = nan\n", ("vehicle.water_density_kg_m3", "nan")),
    ("[vehicle]\nwater_density_kg_m3 = -1000\n", ("vehicle.water_density_kg_m3", "-1000", "> 0")),
    ('[vehicle]\nfile = "no/such.toml"\n', ("vehicle.file", "'no/such.toml'", "not found")),
    ("[vehicle]\nfile = 42\n", ("vehicle.file", "integer 42", "a string")),
    ("vehicle = 3\n", ("vehicle", "expected a table")),
])
def test_bad_config(cli, one_line_error, tmp_path, text, needles):
    res = cli("trim", "--speed", "1", "--config", cfg(tmp_path, text))
    one_line_error(res, 2, *needles)


def test_missing_config_file(cli, one_line_error, tmp_path):
    res = cli("trim", "--speed", "1", "--config", str(tmp_path / "nope.toml"))
    one_line_error(res, 2, "nope.toml", "file not found")


def test_config_is_a_folder(cli, one_line_error, tmp_path):
    one_line_error(cli("trim", "--speed", "1", "--config", str(tmp_path)), 2, "not a regular file")


# ------------------------------------------------------------------------------ design


@pytest.mark.parametrize("args, needles", [
    (("--poles", "-1,-2"), ("--poles",)),
    (("--poles", "-1,-2,-3,-4"), ("--poles",)),
    (("--poles", "a,b,c"), ("--poles",)),
    (("--eta", "-0.1"), ("--eta",)),
    (("--eta", "nan"), ("--eta",)),
])
def test_bad_design_options(cli, one_line_error, args, needles):
    require(cli, "design")
    one_line_error(cli("design", "--speed", "0.75", *args), 2, *needles)


# ------------------------------------------------------------------------------ sweep grids


@pytest.mark.parametrize("grid, needle", [
    ("0.5:2.0:0", "STEP 0"), ("0.5:2.0:-0.1", "STEP -0.1"), ("2.0:0.5", "must be < STOP"), ("1:1", "must be < STOP"),
    ("-0.5:2", "START -0.5"), ("0:2", "START 0"), ("0.5:nan", "finite"), ("abc", "not a number"),
    ("0.5,-1", "speed -1"),
])
def test_bad_sweep_grid(cli, one_line_error, tmp_path, grid, needle):
    require(cli, "sweep")
    out = tmp_path / "sweep"
    res = cli("sweep", "--speeds", grid, "--out", str(out))
    one_line_error(res, 2, "--speeds", needle)
    assert list(tmp_path.iterdir()) == [], "a rejected command must not write anything"


def test_sweep_refuses_foreign_folder(cli, one_line_error, tmp_path):
    require(cli, "sweep")
    out = tmp_path / "mine"
    out.mkdir()
    (out / "notes.txt").write_text("mine")
    res = cli("sweep", "--speeds", "0.75,1.5", "--out", str(out))
    one_line_error(res, 2, "--force", "not empty")
    assert sorted(p.name for p in out.iterdir()) == ["notes.txt"]


# ------------------------------------------------------------------------------ issue 22: config sections


def _paper(tmp_path: Path, extra: str = "", name: str = "scenario.toml") -> str:
    """The shipped paper config (vehicle path absolute) plus ``extra``."""
    from auvcli.resources import configs_dir

    veh = (configs_dir() / "vehicles/nps_auv_ii.toml").as_posix()
    p = tmp_path / name
    p.write_text((configs_dir() / "paper.toml").read_text().replace('file = "vehicles/nps_auv_ii.toml"',
                                                                     f'file = "{veh}"') + "\n" + extra)
    return str(p)


@pytest.mark.parametrize("extra, needles", [
    ("[autopilot]\nspeeds_mps = [0.75, 0.75]\n", ("autopilot.speeds_mps", "distinct")),
    ('[autopilot]\nswitching = ["sign", "sign"]\n', ("autopilot.switching", "at most once")),
])
def test_autopilot_duplicates_one_line(cli, one_line_error, tmp_path, extra, needles):
    """Issue 22 T13: duplicate speeds or switching functions: one line naming the key (was a KeyError)."""
    one_line_error(cli("autopilot", "--config", _paper(tmp_path, extra), "--out", str(tmp_path / "o")), 2,
                   "scenario.toml", *needles)
    assert not (tmp_path / "o").exists()


def test_study_without_a_study_section_is_refused(cli, one_line_error, tmp_path, monkeypatch):
    """Issue 22 row 4: the paper config has no [study]; `study` refuses it (not a silent one-point study)."""
    monkeypatch.chdir(tmp_path)
    one_line_error(cli("study", "--out", "o"), 2, "configs/paper.toml", "no [study] section",
                   "--config study.toml", "auvcli init")
    _paper(tmp_path, name="auvcli.toml")
    (tmp_path / "study.toml").write_text("")  # as `auvcli init` leaves it: the hint names it
    one_line_error(cli("study", "--out", "o"), 2, "auvcli.toml: study: no [study] section", "--config study.toml")
    assert not (tmp_path / "o").exists()


def test_study_grid_size_names_the_grid_product(cli, one_line_error, tmp_path):
    """Issue 22 T23: the grid-size limit names [study.grid] and the product, not `poles`."""
    eta = ", ".join(f"{0.001 * (i + 1):g}" for i in range(1000))
    text = f"[study.grid]\neta = [{eta}]\nphi = [{eta}]\n"
    res = cli("study", "--config", _paper(tmp_path, text), "--out", str(tmp_path / "o"))
    # analytic: 1 pole set x 1000 eta x 1000 phi x 1 speed = 1e6 points > 100000
    one_line_error(res, 2, "study.grid:", "1000000 points", "1 x 1000 x 1000 x 1", "at most 100000")
    assert "poles:" not in res.stderr


@pytest.mark.parametrize("value, shown", [(None, "None"), ("abc", "'abc'"), ([1.0, None], "[1.0, None]")])
def test_api_trim_names_the_value_given(value, shown):
    """Issue 22 T23: `auvcli.trim(None)` names the value as given (was "got [nan]")."""
    import auvcli
    from auvcli.errors import UsageError

    with pytest.raises(UsageError, match=r"speeds: value " + shown.replace("[", r"\[") + " not allowed"):
        auvcli.trim(value)


@pytest.mark.parametrize("key, value, named", [("Xudot", "7.6", "derivatives.surge.Xudot"),
                                               ("Nrdot", "1.0", "derivatives.yaw.Nrdot")])
def test_vehicle_with_a_mass_matrix_that_is_not_positive_definite_is_refused(tmp_path, cli, one_line_error,
                                                                             key, value, named):
    """analytic: with X_udot = +7.6 the surge mass m - r3 X_udot is negative (r3 = rho L^3 / 2 = 2.8e6 kg
    for L = 5.3 m), so M = M_RB + M_A is not positive definite and the kinetic energy of a surge is
    negative; trim, linearize and simulate used to run on it with exit 0."""
    from auvcli.resources import configs_dir

    text = (configs_dir() / "vehicles/nps_auv_ii.toml").read_text()
    lines = [f"{key} = {value}" if ln.split("=")[0].strip() == key else ln for ln in text.splitlines()]
    assert lines != text.splitlines()
    (tmp_path / "v.toml").write_text("\n".join(lines) + "\n")
    cfg = _paper(tmp_path).replace("\\", "/")
    body = Path(cfg).read_text()
    veh = (configs_dir() / "vehicles/nps_auv_ii.toml").as_posix()
    Path(cfg).write_text(body.replace(f'file = "{veh}"', f'file = "{(tmp_path / "v.toml").as_posix()}"'))
    res = cli("trim", "--speed", "0.75", "--config", cfg)
    one_line_error(res, 2, "v.toml", named, "not positive definite")


@pytest.mark.parametrize("poi", ["[-13.58, -13.58, -8000.0]", "[0.0, 0.0, 0.0]"])
def test_vehicle_with_an_impossible_rigid_body_inertia_is_refused(tmp_path, cli, one_line_error, poi):
    """analytic: I_xz = -8000 kg m^2 beside I_x = 2038, I_z = 13587 makes I_g indefinite (I_x I_z = 2.8e7 <
    I_xz^2 = 6.4e7),
    which the added mass hid from the mass-matrix check (trial: exit 0); with products 0 the principal
    moments are the diagonal, and I_z = I_x + I_y + 1 breaks the triangle inequality."""
    from auvcli.resources import configs_dir

    text = (configs_dir() / "vehicles/nps_auv_ii.toml").read_text()
    out = []
    for ln in text.splitlines():
        key = ln.split("=")[0].strip()
        if key == "products_of_inertia_kg_m2":
            ln = f"products_of_inertia_kg_m2 = {poi}"
        elif key == "inertia_kg_m2" and poi.startswith("[0.0"):
            ln = "inertia_kg_m2 = [1000.0, 2000.0, 3001.0]"
        out.append(ln)
    (tmp_path / "v.toml").write_text("\n".join(out) + "\n")
    res = cli("trim", "--speed", "0.75", "--vehicle", str(tmp_path / "v.toml"))
    one_line_error(res, 2, "v.toml", "products_of_inertia_kg_m2", "principal moments")


def test_shipped_vehicle_mass_matrix_is_positive_definite():
    """analytic: the NPS AUV II's M = M_RB + M_A has a positive definite symmetric part (the check
    above refuses nothing the paper uses)."""
    import numpy as np

    import auvcli
    from auvcli.vehicle.dynamics import compile_model

    M = compile_model(auvcli.load_vehicle()).M
    assert np.linalg.eigvalsh(0.5 * (M + M.T)).min() > 0


@pytest.mark.slow
def test_sweep_speeds_as_a_toml_array(tmp_path, cli):
    """A TOML array of speeds is the comma list (`expected a string, got array` before); analytic: the
    sweep then has exactly those two rows."""
    import json

    res = cli("sweep", "--config", _paper(tmp_path, "[sweep]\nspeeds = [0.5, 0.7]\n"), "--out", str(tmp_path / "s"),
              "--json")
    assert res.code == 0, res.stderr
    rows = json.loads(res.stdout)
    speeds = [r["speed_mps"] for r in (rows["rows"] if isinstance(rows, dict) and "rows" in rows else rows)]
    assert speeds == [0.5, 0.7], speeds


@pytest.mark.parametrize("extra, needles", [
    ('[design]\nmodel = "printed-eq10"\n', ('[design] model = "printed-eq10"', "0.75 m/s only", "1.5 m/s",
                                            "numeric")),
    ("[simulation]\nlog_epoch_utc = 1969-12-31T23:59:59Z\n", ("simulation.log_epoch_utc", "1969-12-31T23:59:59",
                                                               "before 1970")),
    ('[simulation]\nlog_epoch_utc = "2026-06-01T08:00:00+25:00"\n', ("simulation.log_epoch_utc",
                                                                    "offset outside -24:00 .. +24:00")),
])
def test_messages_name_the_key_without_python_reprs(tmp_path, cli, one_line_error, extra, needles):
    """New-user trial: these lines named no key ("model printed-eq10: ... got [1.5]") or leaked Python
    reprs (`datetime.datetime(1969, ...`, `timedelta(hours=24)`)."""
    cfg = _paper(tmp_path)
    section, line = extra.strip().split("\n")
    key = line.split("=")[0].strip()
    lines = Path(cfg).read_text().splitlines()
    start = lines.index(section)  # the config's own table: replace the key there, or add it
    end = next((i for i in range(start + 1, len(lines)) if lines[i].startswith("[")), len(lines))
    hit = [i for i in range(start + 1, end) if lines[i].split("=")[0].strip() == key]
    if hit:
        lines[hit[0]] = line
    else:
        lines.insert(start + 1, line)
    Path(cfg).write_text("\n".join(lines) + "\n")
    res = cli("simulate", "--speed", "1.5", "--config", cfg)
    one_line_error(res, 2, *needles)
    assert "datetime.datetime" not in res.stderr and "timedelta" not in res.stderr


def test_api_names_out_without_dashes_and_refuses_it_before_the_study():
    """analytic: the API's argument is `out`, not `--out`; refused before the paper study runs."""
    import auvcli
    from auvcli.errors import UsageError

    with pytest.raises(UsageError, match=r"^out: '/dev/null' is a character device"):
        auvcli.reproduce_paper(out="/dev/null")


@pytest.mark.parametrize("args", [("simulate", "--speed", "0.75"), ("sweep", "--speeds", "0.75"),
                                  ("montecarlo", "--samples", "2"), ("autopilot",), ("check",), ("reproduce-paper",)])
def test_a_design_law_the_command_does_not_fly_is_refused(cli, tmp_path, args):
    # analytic: [design] law = "sta" is flown by design, study and follow; a command that flies the paper's
    # law only refuses it (exit 2, one line naming the file and key) instead of silently flying smc
    from auvcli.resources import configs_dir

    text = (configs_dir() / "paper.toml").read_text()
    assert "\n[design]\n" in text
    cfg = tmp_path / "sta.toml"  # its vehicle file is taken from the shipped configs folder
    cfg.write_text(text.replace("\n[design]\n", '\n[design]\nlaw = "sta"\n', 1))
    out = () if args[0] in ("simulate", "check") else ("--out", str(tmp_path / "out"))
    res = cli(*args, "--config", str(cfg), *out)
    assert res.code == 2, res.stderr
    assert len(res.stderr.strip().splitlines()) == 1, res.stderr
    assert "design.law" in res.stderr and "sta.toml" in res.stderr and "follow" in res.stderr, res.stderr
    assert not (tmp_path / "out").exists()
