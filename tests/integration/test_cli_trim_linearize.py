"""`auvcli trim` and `auvcli linearize`: JSON output and the bad-input contract.

Most runs are in-process (``auvcli.cli.main``; an uncaught exception fails the test, the
in-process form of a traceback); two go through ``python -m auvcli`` in a subprocess to
check the real process exit status and stderr.
"""

from __future__ import annotations

import json
import subprocess
import sys

import numpy as np
import pytest

from auvcli.paper import published
from auvcli.resources import configs_dir


def _json(res):
    assert res.code == 0, res.stderr
    return json.loads(res.stdout)


def test_trim_json_keys_and_values(cli, trim_paper):
    d = _json(cli("trim", "--speed", "0.75", "--json"))
    for k in ("speed_mps", "rudder_rad", "stern_plane_rad", "propeller_rpm", "residual_norm"):
        assert k in d, f"trim JSON lacks {k!r}: {sorted(d)}"
    assert d["speed_mps"] == 0.75
    # same numbers as the library (regression against the shared fixture)
    assert abs(d["propeller_rpm"] - trim_paper.propeller_rpm[0]) < 1e-9
    assert d["residual_norm"] < 1e-9
    assert published.get("eq6.rpm.0.75").within(d["propeller_rpm"])


def test_trim_text_output(cli):
    res = cli("trim", "--speed", "1.5")
    assert res.code == 0, res.stderr
    assert "rpm" in res.stdout and "1193" in res.stdout


def test_trim_prints_numerically_zero_angles_as_zero(cli):
    # analytic: straight level flight of the symmetric vehicle needs no rudder; the solver leaves ~1e-23 rad,
    # which is 0 at the shown precision (issue 22 row 11: main printed "-3.714e-23 rad")
    res = cli("trim", "--speed", "0.75")
    assert res.code == 0, res.stderr
    rudder = next(ln for ln in res.stdout.splitlines() if ln.strip().startswith("rudder"))
    assert rudder.split()[1] == "0.000000", rudder
    for ln in res.stdout.splitlines():
        if ln.strip().startswith(("rudder", "stern plane", "roll phi", "pitch theta")):
            assert "e-" not in ln and "-0.000000" not in ln, ln


def test_trim_prints_the_remus_roll_that_holds_the_propeller_torque(cli):
    # analytic: the REMUS 100's propeller torque K_prop / 10 is held by a small roll (r_G below the CO), so
    # its trim roll is not zero; the text prints it beside the pitch as the JSON does (phi_rad)
    res = cli("trim", "--speed", "1.5", "--vehicle", "remus100")
    assert res.code == 0, res.stderr
    roll = next(ln for ln in res.stdout.splitlines() if ln.strip().startswith("roll phi"))
    js = _json(cli("trim", "--speed", "1.5", "--vehicle", "remus100", "--json"))
    assert abs(js["phi_rad"]) > 1e-4 and float(roll.split()[2]) == pytest.approx(js["phi_rad"], abs=1e-6)


@pytest.mark.parametrize(("method", "plane", "n"), [("numeric", "yaw", 3), ("analytic", "yaw", 3),
                                                    ("numeric", "full", 12), ("numeric", "dive", 4),
                                                    ("analytic", "dive", 4), ("numeric", "dive-reduced", 3),
                                                    ("analytic", "dive-reduced", 3)])
def test_linearize_json_keys(cli, yaw_numeric, method, plane, n):
    d = _json(cli("linearize", "--speed", "0.75", "--method", method, "--plane", plane, "--json"))
    for k in ("speed_mps", "method", "states", "inputs", "A", "B"):
        assert k in d, f"linearize JSON lacks {k!r}: {sorted(d)}"
    assert d["method"] == method and d["speed_mps"] == 0.75
    A, B = np.array(d["A"]), np.array(d["B"])
    assert A.shape == (n, n) and B.shape == (n, len(d["inputs"]))
    if plane == "yaw":
        assert d["states"] == ["v", "r", "psi"] and d["inputs"] == ["rudder"]
    if plane.startswith("dive"):
        assert d["states"][-2:] == ["theta", "z"] and d["inputs"] == ["stern_plane"]
        assert d["state_units"][-2:] == ["rad", "m"] and d["input_units"] == ["rad"]
    if method == "numeric" and plane == "yaw":
        np.testing.assert_allclose(A, yaw_numeric.A[0], rtol=1e-12, atol=1e-15)


def test_linearize_text_output(cli):
    res = cli("linearize", "--speed", "0.75")
    assert res.code == 0, res.stderr
    assert "A =" in res.stdout and "psi" in res.stdout


# --- bad input: exit 2, one line, nothing on stdout ---------------------------------------

@pytest.mark.parametrize(
    ("args", "needle"),
    [
        (["trim", "--speed", "0"], "--speed"),
        (["trim", "--speed", "-0.5"], "--speed"),
        (["trim", "--speed", "nan"], "--speed"),
        (["trim", "--speed", "inf"], "--speed"),
        (["trim", "--speed", "fast"], "--speed"),
        (["trim"], "--speed"),
        (["linearize", "--speed", "0"], "--speed"),
        (["linearize", "--speed", "NaN"], "--speed"),
        (["linearize", "--speed", "abc"], "--speed"),
        (["linearize", "--speed", "0.75", "--method", "magic"], "--method"),
        (["linearize", "--speed", "0.75", "--plane", "roll"], "--plane"),
        (["linearize", "--speed", "0.75", "--plane", "Dive"], "dive-reduced"),
        (["linearize", "--speed", "0.75", "--method", "analytic", "--plane", "full"], "--plane"),
        (["trim", "--speed", "0.75", "--bogus"], "--bogus"),
    ],
)
def test_bad_arguments_exit_2(cli, one_line_error, args, needle):
    one_line_error(cli(*args), 2, needle)


def _write(tmp_path, text: str, name: str = "bad.toml"):
    p = tmp_path / name
    p.write_text(text)
    return p


VEHICLE = (configs_dir() / "vehicles" / "nps_auv_ii.toml").as_posix()


@pytest.mark.parametrize(
    ("text", "needle"),
    [
        (f'[vehicle]\nfile = "{VEHICLE}"\nwater_density = 1000.0\n', "vehicle.water_density"),   # unknown key
        (f'[vehicle]\nfile = "{VEHICLE}"\nwater_density_kg_m3 = "salty"\n', "water_density_kg_m3"),  # type
        (f'[vehicle]\nfile = "{VEHICLE}"\nwater_density_kg_m3 = -5.0\n', "water_density_kg_m3"),   # range
        ('[vehicle]\nfile = 42\n', "vehicle.file"),                                                  # type
        ('[vehicle]\nfile = "no/such/vehicle.toml"\n', "vehicle.file"),                             # missing
        ('[vehicle\nfile = "x"\n', "TOML syntax error"),                                            # syntax
        ('[vehicle]\nwater_density_kg_m3 = 1000.0\n[vehicel]\n', "vehicel"),                        # section
    ],
)
@pytest.mark.parametrize("command", ["trim", "linearize"])
def test_bad_config_exit_2(cli, one_line_error, tmp_path, text, needle, command):
    p = _write(tmp_path, text)
    res = cli(command, "--speed", "0.75", "--config", str(p))
    one_line_error(res, 2, needle, str(p))


def test_bad_vehicle_data_through_config_exit_2(cli, one_line_error, tmp_path):
    """A wrongly-typed derivative in the vehicle data file names that file and key."""
    src = (configs_dir() / "vehicles" / "nps_auv_ii.toml").read_text()
    veh = _write(tmp_path, src.replace("Nr = -1.6e-2", 'Nr = "-1.6e-2"'), "veh.toml")
    cfg = _write(tmp_path, f'[vehicle]\nfile = "{veh.as_posix()}"\n', "cfg.toml")
    one_line_error(cli("trim", "--speed", "0.75", "--config", str(cfg)), 2, "derivatives.yaw.Nr", str(veh))


def test_missing_config_file_exit_2(cli, one_line_error, tmp_path):
    missing = tmp_path / "nowhere.toml"
    one_line_error(cli("linearize", "--speed", "0.75", "--config", str(missing)), 2, "not found", str(missing))


def test_speed_beyond_propeller_limit_exit_3(cli, one_line_error):
    one_line_error(cli("trim", "--speed", "2.5"), 3, "rpm")
    one_line_error(cli("linearize", "--speed", "2.5", "--json"), 3, "rpm")


def _subprocess(*args: str) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "auvcli", *args], capture_output=True, text=True,
                          timeout=120)


def test_process_level_bad_speed_and_infeasible():
    """The real process: exit status, one stderr line, no traceback."""
    p = _subprocess("trim", "--speed", "nan")
    assert p.returncode == 2 and p.stdout == "", (p.returncode, p.stdout, p.stderr)
    assert len(p.stderr.strip().splitlines()) == 1 and "Traceback" not in p.stderr, p.stderr
    p = _subprocess("linearize", "--speed", "3", "--method", "numeric")
    assert p.returncode == 3 and p.stdout == "", (p.returncode, p.stdout, p.stderr)
    assert len(p.stderr.strip().splitlines()) == 1 and "Traceback" not in p.stderr, p.stderr
