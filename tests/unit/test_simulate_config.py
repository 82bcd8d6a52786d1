"""The [simulation] config section: defaults, units at the boundary, and bad values."""

from __future__ import annotations

import math

import pytest

from auvcli.config.scenario import load_config
from auvcli.errors import ConfigError


def _write(tmp_path, body: str):
    p = tmp_path / "c.toml"
    p.write_text('[vehicle]\nfile = "vehicles/nps_auv_ii.toml"\n' + body)
    return p


def test_empty_section_gives_defaults(tmp_path):
    sim = load_config(_write(tmp_path, "")).section("simulation")
    assert sim.dt == 0.05 and sim.switching == "tanh" and sim.disturbance.kind == "none"
    assert sim.rudder_saturation and not sim.actuator_lag and sim.reaching_band is None


def test_degrees_converted_and_sequence_read(tmp_path):
    sim = load_config(_write(tmp_path, """
[simulation]
duration_s = 100.0
initial_heading_deg = 10.0
current_ned_mps = [0.1, 0.0, 0.0]
[[simulation.course]]
time_s = 2.0
heading_deg = 45.0
[[simulation.course]]
time_s = 40.0
heading_deg = -15.0
[simulation.disturbance]
kind = "step"
yaw_moment_Nm = 5.0
start_s = 3.0
""")).section("simulation")
    assert sim.course.times_s == (2.0, 40.0)
    assert [round(math.degrees(h), 12) for h in sim.course.headings_rad] == [45.0, -15.0]
    assert math.isclose(sim.initial_heading, math.radians(10.0))
    assert sim.disturbance.kind == "step" and sim.disturbance.start_s == 3.0
    assert sim.current_ned == (0.1, 0.0, 0.0)


@pytest.mark.parametrize("body, key", [
    ("[simulation]\ndt_s = 0\n", "simulation.dt_s"),
    ("[simulation]\nswitching = 'relay'\n", "simulation.switching"),
    ("[simulation]\nduraton_s = 10\n", "simulation.duraton_s"),
    ("[simulation]\ncurrent_ned_mps = [0, 0]\n", "simulation.current_ned_mps"),
    ("[simulation.disturbance]\nkind = 'gust'\n", "simulation.disturbance.kind"),
    ("[[simulation.course]]\ntime_s = 5.0\n", "simulation.course[0].heading_deg"),
    ("[[simulation.course]]\ntime_s = 5.0\nheading_deg = 1\n[[simulation.course]]\ntime_s = 1.0\nheading_deg = 2\n",
     "simulation.course[1].time_s"),
])
def test_bad_values_name_file_and_key(tmp_path, body, key):
    p = _write(tmp_path, body)
    with pytest.raises(ConfigError) as ei:
        load_config(p)
    assert key in str(ei.value) and str(p) in str(ei.value), str(ei.value)
