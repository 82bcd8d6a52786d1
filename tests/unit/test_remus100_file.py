"""The REMUS 100 vehicle file and its parser (auvcli.config.remus_file): values, and one-line errors."""

from __future__ import annotations

import math
import tomllib

import _remus100_reference as ref  # tests/unit is on sys.path (pytest rootdir-relative import)
import pytest

from auvcli.config.remus_file import load_remus100
from auvcli.errors import ConfigError

TEXT = ref.FILE.read_text(encoding="utf-8")


def _keys() -> list[tuple[str, str]]:
    return [(sec, k) for sec, tab in tomllib.loads(TEXT).items() for k in tab]


def _without(sec: str, key: str) -> str:
    lines = TEXT.splitlines(keepends=True)
    start = lines.index(f"[{sec}]\n")
    for i in range(start + 1, len(lines)):
        if lines[i].split("=")[0].strip() == key:
            return "".join(lines[:i] + lines[i + 1:])
    raise AssertionError(f"{sec}.{key} not found")


def _error(tmp_path, text: str, **kw) -> str:
    p = tmp_path / "remus.toml"
    p.write_text(text, encoding="utf-8")
    with pytest.raises(ConfigError) as exc:
        load_remus100(p, **kw)
    msg = str(exc.value)
    assert "\n" not in msg and msg.startswith(str(p))
    return msg


def test_shipped_file_values():
    # analytic: the boundary units converted to SI (deg -> rad, rpm -> rad/s) and the file's numbers kept
    p = load_remus100(ref.FILE)
    assert p.name == "REMUS 100" and "Fossen (2021)" in p.source and "Prestero (2001)" in p.source
    assert p.fin_limit == pytest.approx(math.radians(20.0))
    assert p.propeller_limit == pytest.approx(1525.0 * 2 * math.pi / 60)
    assert p.fin_rate_limit == pytest.approx(math.radians(30.0))
    assert (p.fin_time_constant, p.propeller_time_constant) == (0.1, 1.0)
    assert p.length == 1.6 and p.cg == (0.0, 0.0, 0.02) and p.water_density == 1026.0
    assert p.batch_shape == ()


@pytest.mark.parametrize("sec,key", _keys())
def test_every_key_required(tmp_path, sec, key):
    # analytic: every key of the shipped file is read, so dropping any one is a one-line error naming it
    msg = _error(tmp_path, _without(sec, key))
    assert f"{sec}.{key}: missing required key" in msg


def test_unknown_key_named(tmp_path):
    # analytic: a misspelt key is refused, named, with the nearest allowed key
    msg = _error(tmp_path, TEXT.replace("[fins]\n", "[fins]\nrudder_aera_m2 = 1.0\n"))
    assert "fins.rudder_aera_m2: unknown key" in msg and "rudder_area_m2" in msg


@pytest.mark.parametrize("old,new,key,what", [
    ("length_m = 1.6", "length_m = -1.6", "hull.length_m", "> 0"),
    ("diameter_m = 0.19", 'diameter_m = "0.19"', "hull.diameter_m", "number"),
    ("diameter_m = 0.19", "diameter_m = 2.0", "hull.diameter_m", "less than length_m"),
    ("cg_m = [0.0, 0.0, 0.02]", "cg_m = [0.0, 0.0, -0.02]", "hull.cg_m", "z_G"),
    ("cg_m = [0.0, 0.0, 0.02]", "cg_m = [0.0, 0.02]", "hull.cg_m", "3"),
    ("wake_fraction = 0.056", "wake_fraction = 1.5", "propeller.wake_fraction", "< 1"),
    ("rudder_x_m = -0.80768", "rudder_x_m = 0.8", "fins.rudder_x_m", "< 0"),
    ("rudder_limit_deg = 20.0", "rudder_limit_deg = 120.0", "actuators.rudder_limit_deg", "90"),
    ("stern_plane_limit_deg = 20.0", "stern_plane_limit_deg = 15.0", "actuators.stern_plane_limit_deg",
     "rudder_limit_deg"),
])
def test_bad_value_named(tmp_path, old, new, key, what):
    # analytic: an out-of-range or mistyped value names its key and what is allowed
    assert old in TEXT
    msg = _error(tmp_path, TEXT.replace(old, new, 1))
    assert f"{key}:" in msg and what in msg


def test_bad_water_density(tmp_path):
    # analytic: the environment's density is checked too (named by its scenario key)
    p = tmp_path / "remus.toml"
    p.write_text(TEXT, encoding="utf-8")
    with pytest.raises(ConfigError, match="water_density_kg_m3"):
        load_remus100(p, water_density=-1.0)
