"""The strict config reader (auvcli.config.reader / scenario) and the speed-grid parser.

Every error must be one line naming the file, the key, the value and what is allowed.
Expected values are *analytic* (the schema's contract) unless labelled otherwise.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

from auvcli.config.reader import Table, check_number, load_toml
from auvcli.config.scenario import load_config
from auvcli.errors import ConfigError, UsageError
from auvcli.speedgrid import parse_speed_grid


def one_line(exc: BaseException, *needles: str) -> str:
    msg = str(exc)
    assert "\n" not in msg, f"error message must be one line: {msg!r}"
    for n in needles:
        assert n in msg, f"error should mention {n!r}: {msg!r}"
    return msg


def T(**data) -> Table:
    return Table(data, "cfg.toml", "design")


# ------------------------------------------------------------------------------ Table.number


@pytest.mark.parametrize("value, needle", [
    (True, "boolean True"), ("1.0", "string '1.0'"), ([1.0], "array"), ({"a": 1}, "table"),
    (math.nan, "nan"), (math.inf, "inf"), (-math.inf, "-inf"), (10**400, "finite"),
])
def test_number_rejects(value, needle):
    with pytest.raises(ConfigError) as ei:
        T(eta=value).number("eta", 0.1, gt=0.0)
    one_line(ei.value, "cfg.toml", "design.eta", needle, "> 0")


def test_number_accepts_integer_for_float():
    v = T(eta=2).number("eta", 0.1, gt=0.0)
    assert v == 2.0 and isinstance(v, float)


@pytest.mark.parametrize("kw, value", [(dict(gt=0.0), 0.0), (dict(ge=0.0), -1e-9), (dict(lt=1.0), 1.0),
                                       (dict(le=1.0), 1.5)])
def test_number_range(kw, value):
    with pytest.raises(ConfigError) as ei:
        T(x=value).number("x", 0.5, **kw)
    one_line(ei.value, "design.x", f"{value:g}", "allowed range")


def test_missing_required_says_what_is_expected():
    with pytest.raises(ConfigError) as ei:
        T().number("eta", required=True, gt=0.0)
    one_line(ei.value, "design.eta", "missing required key", "finite number > 0")


def test_missing_required_names_the_key_spelt_like_it_that_is_there_instead():
    """New-user trial: a unit key renamed (rudder_limit_deg -> rudder_limit_rad) was only "missing"; the line
    now names the key the table has instead. A key far from the name (or one read already) is not offered."""
    with pytest.raises(ConfigError) as ei:
        T(rudder_limit_rad=0.35).number("rudder_limit_deg", required=True, gt=0.0)
    one_line(ei.value, "design.rudder_limit_deg", "missing required key", "'rudder_limit_rad' instead")
    with pytest.raises(ConfigError) as ei:
        T(stern_plane_limit_deg=20.0).number("rudder_limit_deg", required=True, gt=0.0)
    assert "instead" not in str(ei.value)
    t = T(rudder_limit_rad=0.35)
    t.number("rudder_limit_rad", gt=0.0)
    with pytest.raises(ConfigError) as ei:
        t.number("rudder_limit_deg", required=True, gt=0.0)
    assert "instead" not in str(ei.value)


def test_default_used_when_absent():
    t = T()
    assert t.number("eta", 0.25, gt=0) == 0.25
    t.finish()


# ------------------------------------------------------------------------------ other kinds


def test_integer_rejects_bool_float_and_range():
    for v, needle in ((True, "boolean"), (3.0, "float 3.0"), ("3", "string")):
        with pytest.raises(ConfigError) as ei:
            T(n=v).integer("n", 1, ge=1)
        one_line(ei.value, "design.n", needle, "an integer >= 1")
    with pytest.raises(ConfigError) as ei:
        T(n=0).integer("n", 1, ge=1, le=10)
    one_line(ei.value, "design.n", "0", ">= 1 and <= 10")


def test_string_choices_with_suggestion():
    with pytest.raises(ConfigError) as ei:
        T(switching="tahn").string("switching", "tanh", choices=("tanh", "sign"))
    one_line(ei.value, "design.switching", "'tahn'", "tanh, sign", "did you mean 'tanh'")
    with pytest.raises(ConfigError) as ei:
        T(switching=1).string("switching", "tanh", choices=("tanh", "sign"))
    one_line(ei.value, "integer 1", "one of tanh, sign")


def test_boolean_rejects_numbers():
    with pytest.raises(ConfigError) as ei:
        T(flag=1).boolean("flag", False)
    one_line(ei.value, "design.flag", "true or false", "integer 1")


def test_numbers_length_type_and_elements():
    t = T(poles=[-1, -2.0, -3])
    assert t.numbers("poles", length=3, lt=0.0) == (-1.0, -2.0, -3.0)
    with pytest.raises(ConfigError) as ei:
        T(poles=[-1.0, -2.0]).numbers("poles", length=3)
    one_line(ei.value, "design.poles", "an array of 3 numbers", "got 2 values", "[-1.0, -2.0]")
    with pytest.raises(ConfigError) as ei:
        T(poles=[-1.0, "x", -3.0]).numbers("poles", length=3)
    one_line(ei.value, "design.poles[1]", "string 'x'")
    with pytest.raises(ConfigError) as ei:
        T(poles=[-1.0, 0.5, -3.0]).numbers("poles", length=3, lt=0.0)
    one_line(ei.value, "design.poles[1]", "0.5", "< 0")
    with pytest.raises(ConfigError) as ei:
        T(poles=-1.0).numbers("poles", length=3)
    one_line(ei.value, "design.poles", "float -1.0")
    with pytest.raises(ConfigError) as ei:
        T(poles=[math.nan, -1, -2]).numbers("poles", length=3)
    one_line(ei.value, "design.poles[0]", "nan")


def test_finish_unknown_key_lists_allowed_and_suggests():
    t = T(eta=0.1, etta=0.2)
    t.number("eta", 0.1)
    t.number("phi", 0.1)
    with pytest.raises(ConfigError) as ei:
        t.finish()
    one_line(ei.value, "cfg.toml", "design.etta", "unknown key", "0.2", "did you mean 'eta'", "allowed here: eta, phi")


def test_table_and_tables_type_errors():
    with pytest.raises(ConfigError) as ei:
        T(schedule=3).table("schedule")
    one_line(ei.value, "design.schedule", "expected a table", "integer 3")
    with pytest.raises(ConfigError) as ei:
        T(runs=[1, 2]).tables("runs")
    one_line(ei.value, "design.runs", "array of tables")


def test_long_values_are_cut():
    with pytest.raises(ConfigError) as ei:
        T(eta="x" * 500).number("eta", 0.1)
    assert len(str(ei.value)) < 200, str(ei.value)


def test_check_number_without_file():
    with pytest.raises(ConfigError) as ei:
        check_number("a", None, "--speed", gt=0)
    assert str(ei.value).startswith("--speed: "), str(ei.value)


# ------------------------------------------------------------------------------ path


def test_path_relative_to_base_then_fallback(tmp_path):
    (tmp_path / "here.toml").write_text("")
    (tmp_path / "shipped").mkdir()
    (tmp_path / "shipped" / "there.toml").write_text("")
    assert T(f="here.toml").path("f", tmp_path) == (tmp_path / "here.toml").resolve()
    assert T(f="there.toml").path("f", tmp_path, fallback=tmp_path / "shipped") == (
        tmp_path / "shipped" / "there.toml").resolve()
    with pytest.raises(ConfigError) as ei:
        T(f="nope.toml").path("f", tmp_path)
    one_line(ei.value, "design.f", "'nope.toml'", "not found", str(tmp_path))
    with pytest.raises(ConfigError) as ei:
        T(f="shipped").path("f", tmp_path)
    one_line(ei.value, "design.f", "is not a file")
    with pytest.raises(ConfigError) as ei:
        T(f=" ").path("f", tmp_path)
    one_line(ei.value, "design.f", "empty path")


# ------------------------------------------------------------------------------ files


def write(tmp_path: Path, text: str, name: str = "s.toml") -> Path:
    p = tmp_path / name
    p.write_text(text)
    return p


def test_load_toml_errors(tmp_path):
    with pytest.raises(ConfigError) as ei:
        load_toml(tmp_path / "missing.toml")
    one_line(ei.value, "missing.toml", "file not found")
    with pytest.raises(ConfigError) as ei:
        load_toml(tmp_path)
    one_line(ei.value, "not a regular file")
    with pytest.raises(ConfigError) as ei:
        load_toml(write(tmp_path, "[vehicle\nx = 1\n"))
    one_line(ei.value, "s.toml", "TOML syntax error", "line 1")
    p = tmp_path / "bin.toml"
    p.write_bytes(b"\xff\xfe\x00")
    with pytest.raises(ConfigError) as ei:
        load_toml(p)
    one_line(ei.value, "bin.toml")


def test_unknown_section_lists_allowed(tmp_path):
    with pytest.raises(ConfigError) as ei:
        load_config(write(tmp_path, "[vehicel]\n"))
    msg = one_line(ei.value, "s.toml", "unknown section [vehicel]", "did you mean [vehicle]", "allowed sections:")
    assert "vehicle" in msg.split("allowed sections:")[1]


def test_unknown_top_level_key(tmp_path):
    with pytest.raises(ConfigError) as ei:
        load_config(write(tmp_path, "speed = 3\n"))
    one_line(ei.value, "s.toml", "unknown top-level key 'speed'", "allowed sections:")


def test_vehicle_relative_path_resolution(tmp_path):
    shipped = load_config(write(tmp_path, '[vehicle]\nfile = "vehicles/nps_auv_ii.toml"\n'))
    assert shipped.vehicle.file.is_file(), "falls back to the shipped configs folder"
    local = tmp_path / "my" / "v.toml"
    local.parent.mkdir()
    local.write_bytes(shipped.vehicle.file.read_bytes())
    cfg = load_config(write(tmp_path, '[vehicle]\nfile = "v.toml"\n', name="my/s.toml"))
    assert cfg.vehicle.file == local.resolve(), "relative to the config file's folder"
    with pytest.raises(ConfigError) as ei:
        load_config(write(tmp_path, '[vehicle]\nfile = "nowhere.toml"\n'))
    one_line(ei.value, "vehicle.file", "'nowhere.toml'", "not found")


def test_vehicle_file_validated_at_load(tmp_path):
    bad = write(tmp_path, '[source]\nname = "x"\n', name="v.toml")
    with pytest.raises(ConfigError) as ei:
        load_config(write(tmp_path, f'[vehicle]\nfile = "{bad.name}"\n'))
    one_line(ei.value, "v.toml", "citation", "missing required key")


def test_water_density_checks(tmp_path):
    for val, needle in (("nan", "nan"), ("inf", "inf"), ("true", "boolean"), ('"1000"', "string"), ("0", "0"),
                        ("-5", "-5")):
        with pytest.raises(ConfigError) as ei:
            load_config(write(tmp_path, f"[vehicle]\nwater_density_kg_m3 = {val}\n"))
        one_line(ei.value, "s.toml", "vehicle.water_density_kg_m3", needle, "> 0 and <= 2000")
    assert load_config(write(tmp_path, "[vehicle]\nwater_density_kg_m3 = 1025\n")).vehicle.water_density == 1025.0


# ------------------------------------------------------------------------------ speed grids


@pytest.mark.parametrize("text, n, first, last", [
    ("0.5:2.0", 16, 0.5, 2.0),          # issue 5: 16 speeds with the default step 0.1
    ("0.5:2.0:0.25", 7, 0.5, 2.0),
    ("0.5:2.05", 16, 0.5, 2.0),         # STOP off the grid: not included
    ("1:2:0.3", 4, 1.0, 1.9),
    ("0.1:0.3", 3, 0.1, 0.3),           # 0.3/0.1 is 2.9999999999999996 in floats: STOP still included
    ("0.5:2.0:0.01", 151, 0.5, 2.0),
    ("0.75,1.5", 2, 0.75, 1.5),
    (" 1.5 , 0.75 ", 2, 1.5, 0.75),     # order kept
    ("1.0", 1, 1.0, 1.0),
])
def test_speed_grid_valid(text, n, first, last):
    g = parse_speed_grid(text)
    assert g.shape == (n,) and g.dtype == np.float64, f"{text}: {g}"
    assert g[0] == first and g[-1] == last, f"{text}: first {g[0]!r}, last {g[-1]!r}"
    assert np.all(g > 0)


def test_speed_grid_values_exact():
    g = parse_speed_grid("0.5:2.0")
    # analytic: the doubles nearest 0.5, 0.6, ..., 2.0 as typed (no 1.2000000000000002)
    assert g.tolist() == [float(f"{0.5 + 0.1 * i:.1f}") for i in range(16)], g.tolist()


@pytest.mark.parametrize("text, needle", [
    ("2.0:0.5", "START 2 must be < STOP 0.5"), ("1:1", "must be < STOP"), ("0.5:2:0", "STEP 0 not allowed"),
    ("0.5:2:-0.1", "STEP -0.1 not allowed"), ("0:2", "START 0 not allowed"), ("-1:2", "START -1"),
    ("a:2", "'a' is not a number"), ("nan:2", "finite"), ("0.5:inf", "finite"), ("1:2:3:4", "4 fields"),
    ("", "empty"), ("0.5,-1", "speed -1 not allowed"), ("0,1", "speed 0"), ("1,,2", "empty"),
    ("1,1", "listed twice"), ("0.5:2,3", "not both"), ("1e-9:1e9:1e-9", "more than"), ("fast", "not a number"),
])
def test_speed_grid_invalid(text, needle):
    with pytest.raises(UsageError) as ei:
        parse_speed_grid(text)
    one_line(ei.value, "--speeds", needle)


def test_speed_grid_config_error_names_file():
    with pytest.raises(ConfigError) as ei:
        parse_speed_grid("2:1", name="sweep.speeds", file="s.toml")
    assert str(ei.value).startswith("s.toml: sweep.speeds: "), str(ei.value)


def test_sections_the_file_lacks_are_their_readers_defaults_read_on_first_use():
    """analytic: every section is listed (SECTION_READERS order); one the file lacks is its reader's result for an
    empty table, read when first asked for (then the same object); an unknown name is a KeyError; a pickled
    config equals the original."""
    import pickle

    from auvcli.config.scenario import SECTION_READERS, section_reader

    cfg = load_config(None)
    assert list(cfg.sections) == list(SECTION_READERS) and len(cfg.sections) == len(SECTION_READERS)
    absent = [name for name in SECTION_READERS if name not in cfg.raw]
    assert "limits" in absent and "design" not in absent  # regression: the shipped paper config's sections
    for name in absent:
        want = section_reader(name)(Table({}, str(cfg.path), name), cfg.path.resolve().parent)
        assert cfg.section(name) == want, name
        assert cfg.section(name) is cfg.section(name), name
    with pytest.raises(KeyError):
        cfg.sections["no_such_section"]
    assert pickle.loads(pickle.dumps(cfg)) == cfg


def test_the_vehicle_file_is_read_once_per_section():
    """analytic: the [vehicle] section reads its file when the config is loaded; the title and the command's
    work get those (immutable) parameters again; a pickled section carries none and reads its file again."""
    import pickle

    cfg = load_config(None)
    v = cfg.vehicle
    assert v.load() is v.load() and v.title == v.load().name
    back = pickle.loads(pickle.dumps(v))
    assert "_params" not in back.__dict__ and back == v
    assert back.load() == v.load() and back.load() is not v.load()
