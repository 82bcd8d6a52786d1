"""The water-relative sway the sliding-mode channel feeds back, against its own definition.

An independent review applied one sign error in the water-relative sway to *both* execution
paths (NumPy block and compiled loop): Monte Carlo success fell from 100 % to 12.5 % and no test
failed, because the paths were only compared with each other. These tests check the quantity
itself and its physical consequence.

- *analytic* (Fossen 2021, eq. 2.18): the body-frame current is R(phi, theta, psi)^T v_c with
  R = Rz(psi) Ry(theta) Rx(phi); built here from the three elementary rotations, not from the
  project's formula.
- *analytic* (Galilean invariance): in a uniform, steady current the water-relative dynamics are
  those of still water, so a law that feeds back the water-relative sway reaches the commanded
  heading exactly as in still water, and the vehicle drifts with the water: its ground sway tends
  to the body-frame current.
"""

from __future__ import annotations

import math
import tempfile
from pathlib import Path

import numpy as np
import pytest

import auvcli
from auvcli.resources import configs_dir
from auvcli.simulate.blocks.control import body_current, current_sway


def _rotation(phi: float, theta: float, psi: float) -> np.ndarray:
    rx = np.array([[1, 0, 0], [0, math.cos(phi), -math.sin(phi)], [0, math.sin(phi), math.cos(phi)]])
    ry = np.array([[math.cos(theta), 0, math.sin(theta)], [0, 1, 0], [-math.sin(theta), 0, math.cos(theta)]])
    rz = np.array([[math.cos(psi), -math.sin(psi), 0], [math.sin(psi), math.cos(psi), 0], [0, 0, 1]])
    return rz @ ry @ rx


def test_body_current_is_the_transposed_rotation_of_the_ned_current():
    """analytic (eq. 2.18), 1e-12: every axis, random attitudes and currents."""
    rng = np.random.default_rng(7)
    x = np.zeros((64, 12))
    x[:, 9:12] = rng.uniform([-0.5, -0.5, -math.pi], [0.5, 0.5, math.pi], size=(64, 3))
    c = rng.uniform(-0.5, 0.5, size=(64, 3))
    want = np.stack([_rotation(*x[i, 9:12]).T @ c[i] for i in range(64)])
    for axis in range(3):
        np.testing.assert_allclose(body_current(x, c, axis), want[:, axis], rtol=0, atol=1e-12)
    np.testing.assert_allclose(current_sway(x, c), want[:, 1], rtol=0, atol=1e-12)


def test_cross_current_sway_at_a_heading():
    """analytic: heading 30 deg, level, current 0.1 m/s towards east: sway component +0.1 cos 30 deg
    (the current pushes to starboard); towards north: -0.1 sin 30 deg."""
    x = np.zeros((1, 12))
    x[0, 11] = math.radians(30.0)
    assert current_sway(x, np.array([0.0, 0.1, 0.0]))[0] == pytest.approx(0.1 * math.cos(math.radians(30.0)), abs=1e-15)
    assert current_sway(x, np.array([0.1, 0.0, 0.0]))[0] == pytest.approx(-0.1 * math.sin(math.radians(30.0)),
                                                                          abs=1e-15)


@pytest.fixture(scope="module")
def cross_current_runs():
    """The paper's course change (0 -> 30 deg at 0.75 m/s) in a steady 0.1 m/s current towards east,
    water-relative sway (the default), on the path that runs (the compiled loop where numba is there)."""
    text = (configs_dir() / "paper.toml").read_text()
    text = text.replace("current_ned_mps = [0.0, 0.0, 0.0]", "current_ned_mps = [0.0, 0.1, 0.0]")
    text = text.replace('file = "vehicles/', f'file = "{configs_dir().as_posix()}/vehicles/')
    assert "current_ned_mps = [0.0, 0.1, 0.0]" in text
    with tempfile.TemporaryDirectory() as tmp:
        cfg = Path(tmp) / "cross.toml"
        cfg.write_text(text)
        sim = auvcli.simulate(0.75, cfg, switching=["tanh", "sign"])
    return [sim.trace_frame(i) for i in range(2)]


@pytest.mark.parametrize("run, law", [(0, "tanh"), (1, "sign")])
def test_water_relative_law_reaches_the_heading_and_drifts_with_the_water(cross_current_runs, run, law):
    """analytic (Galilean invariance): the final heading error is within the settling band (0.5 deg,
    the Monte Carlo success rule) and the ground sway tends to the body-frame current (a water-
    relative sway of a few mm/s is left by the trim's asymmetry). A sign error in the water-relative
    sway (v + v_c fed back instead of v - v_c), made in both the NumPy block and the compiled loop,
    left a final heading error of 52 deg here when tried (both laws): it fails both asserts."""
    f = cross_current_runs[run]
    psi, v = float(f["psi"].iloc[-1]), float(f["v"].iloc[-1])
    err = math.degrees(float(f["heading_error"].iloc[-1]))
    vc = 0.1 * math.cos(psi)  # body-frame sway of the eastward current at heading psi
    assert abs(err) < 0.5, (law, err)
    assert abs(v - vc) < 0.01, (law, v, vc)


def test_mission_starts_at_the_cruise_trim_relative_to_the_water(tmp_path):
    """analytic: the mission's initial state is the cruise trim *relative to the water* (its body
    velocity is the trim's plus the body-frame current), so in a steady current the 6-DOF
    accelerations at t = 0 vanish (no initial transient; 1e-9 m/s^2 and rad/s^2, the trim's own
    residual), and the ground velocity is the trim's along the first leg plus the current:
    heading north at 1.5 m/s in 0.3 m/s towards east gives NED rates (1.5, 0.3, 0) m/s.
    A start at the still-water trim (no current in the body velocity) does accelerate."""
    from auvcli.config.sections.mission import load_mission
    from auvcli.mission.run import follow_loops
    from auvcli.vehicle.dynamics import compile_model, state_derivative

    (tmp_path / "m.toml").write_text(
        "[mission]\nwaypoints = [[0, 0, 5], [600, 0, 5]]\nspeed_mps = 1.5\nduration_limit_s = 60.0\n"
        "transient_s = 10.0\n"
        "[mission.current]\nkind = \"constant\"\nspeed_mps = 0.3\ndirection_deg = 90.0\n")
    params = auvcli.load_vehicle()
    fl = follow_loops(params, [load_mission(tmp_path / "m.toml")], laws=("smc",))
    x0, c0 = fl.x0, fl.current(0.0)
    np.testing.assert_allclose(c0[0], [0.0, 0.3, 0.0], atol=1e-12)  # towards east (direction 90 deg)
    xd = state_derivative(compile_model(params), x0, fl.loops["smc"].u_hold, c0)
    np.testing.assert_allclose(xd[0, :6], 0.0, atol=1e-9)
    np.testing.assert_allclose(xd[0, 6:9], [1.5, 0.3, 0.0], atol=1e-9)
    still = x0.copy()
    still[:, 1] = 0.0  # the still-water trim: no current in the body velocity
    wrong = state_derivative(compile_model(params), still, fl.loops["smc"].u_hold, c0)
    assert np.abs(wrong[0, :6]).max() > 1e-3  # the check above can fail: a real transient there
