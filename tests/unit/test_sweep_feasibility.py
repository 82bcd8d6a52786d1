"""Feasibility flags and reasons (auvcli.sweep.feasibility) and the [sweep] config section."""

from __future__ import annotations

import math

import numpy as np
import pytest

from auvcli.config.reader import Table
from auvcli.config.sections.sweep import read_sweep
from auvcli.errors import ConfigError
from auvcli.sweep.feasibility import assess


def test_each_check_adds_its_reason():
    """analytic: thresholds 50 % saturation and 0.5 deg; each violation is named, none silent."""
    feas, why = assess(
        ("", "propeller would need 1592 rpm > 1500 rpm limit", "", "", ""),
        ("", "", "", "", "design failed: S^T b = 0"),
        np.array([0.1, 0.0, 0.8, 0.0, np.nan]),
        np.radians([0.1, 0.1, 0.1, 2.0, np.nan]),
        np.zeros(5, bool),
        max_saturation_fraction=0.5, course_tolerance=math.radians(0.5))
    assert feas.tolist() == [True, False, False, False, False], (feas, why)
    assert why[0] == ""
    assert "propeller" in why[1]
    assert "saturated 80%" in why[2], why[2]
    assert "course not reached" in why[3] and "2.00 deg" in why[3], why[3]
    assert "design failed" in why[4], why[4]
    assert "no final heading (diverged)" in why[4] and "nan" not in why[4], why[4]


def test_divergence_reason_replaces_the_metric_checks():
    """analytic: a diverged run is flagged once, by name, not with NaN numbers."""
    feas, why = assess(("",), ("",), np.array([np.nan]), np.array([np.nan]), np.array([True]),
                       max_saturation_fraction=0.5, course_tolerance=math.radians(0.5))
    assert not feas[0] and why[0] == "simulation diverged (non-finite state)", why


def test_sweep_section_defaults_and_errors(tmp_path):
    """The section reads defaults from an empty table and rejects bad values with the key."""
    s = read_sweep(Table({}, "x.toml", "sweep"), tmp_path)
    assert s.speeds == "0.5:2.0" and s.max_saturation_fraction == 0.5
    assert s.schedule.fixed_design_speed == 0.75
    for bad, key in [({"speeds": "2:1"}, "sweep.speeds"), ({"max_saturation_fraction": 1.5}, "max_saturation"),
                     ({"schedule": {"course_deg": [1.0, 2.0, 3.0]}}, "course_deg"),
                     ({"schedule": {"end_speed_mps": 0.75}}, "end_speed_mps"),
                     ({"bogus": 1}, "bogus")]:
        with pytest.raises(ConfigError) as ei:
            read_sweep(Table(bad, "x.toml", "sweep"), tmp_path)
        assert key in str(ei.value) and "x.toml" in str(ei.value), str(ei.value)
