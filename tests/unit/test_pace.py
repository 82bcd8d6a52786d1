"""The pace factor (auvcli.control.pace): requested poles never slower than the plane's own modes."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from auvcli.config import vehicles
from auvcli.control.pace import pace_autopilot, pace_factor, paced
from auvcli.control.pid import pitch_pid
from auvcli.linearize import numeric
from auvcli.mission.spec import AutopilotSpec
from auvcli.resources import configs_dir
from auvcli.trim import trim
from auvcli.vehicle import models


def _second_order(wn: float, zeta: float) -> np.ndarray:
    return np.array([[[-2.0 * zeta * wn, -wn * wn], [1.0, 0.0]]])


def test_factor_is_the_ratio_of_natural_frequencies():
    # analytic: open-loop |eigenvalues| of [[-2 zeta wn, -wn^2], [1, 0]] have geometric mean wn; the
    # asked poles -0.3, -0.35 have sqrt(0.105); s = wn / sqrt(0.105)
    assert pace_factor(_second_order(0.9, 0.8), (0.0, -0.3, -0.35)) == pytest.approx(0.9 / math.sqrt(0.105), rel=1e-12)
    # analytic: the k = 2 fastest asked poles count (an extra integrator pole -0.05 does not)
    assert pace_factor(_second_order(0.9, 0.8), (-0.6, -0.4, -0.05)) == pytest.approx(0.9 / math.sqrt(0.24), rel=1e-12)


def test_faster_poles_are_left_alone_bit_for_bit():
    # analytic: asked poles faster than the plane: s = 1 exactly, the same tuple back
    poles = (0.0, -0.41, -0.42)
    assert pace_factor(_second_order(0.2, 0.7), poles) == 1.0
    assert paced(poles, 1.0) is not None and paced(poles, 1.0) == poles


def _lm(name: str, speed: float = 1.5):
    entry = models.get(name)
    params = vehicles.load(name, configs_dir() / entry.file, entry.water_density)
    cm = entry.compile(params)
    tp = trim(params, np.array([speed]), model=cm)
    return numeric(params, tp, model=cm)


def test_nps_auv_ii_example_autopilot_untouched():
    # analytic: the NPS AUV II's planes are slower than the example mission's poles (s = 1 for every
    # design): the spec object itself comes back, so its outputs are byte-identical
    ap = AutopilotSpec()
    out, s = pace_autopilot(ap, _lm("nps_auv_ii"))
    assert out is ap
    assert s == {"yaw": 1.0, "depth": 1.0, "heading_pid": 1.0, "pitch_pid": 1.0}


def test_remus_depth_plane_is_paced_and_pitch_feedback_keeps_its_sign():
    # analytic: the REMUS 100's pitch mode (wn^2 = -A_q,theta = z_G W / M_55, 0.80 1/s^2 at 1.5 m/s) is
    # faster than the asked pitch poles; unpaced, the pitch PID's theta gain removes stiffness
    # (closed-loop det of [q, theta] below the open loop's: K_theta b_q < 0, the cause of the
    # depth loop's divergence); paced, the stiffness is at least the vehicle's own
    lm = _lm("remus100")
    ap = AutopilotSpec()
    out, s = pace_autopilot(ap, lm)
    # analytic: the sway is a passenger (A[r, v] = 0): the yaw plane's one acted-on mode is a_rr, so
    # s = |a_rr| / 0.42 (the fastest asked sliding pole) and |a_rr| / 0.5 (the fastest asked PID pole)
    a_rr = abs(float(lm.yaw().A[0, 1, 1]))
    assert s["yaw"] == pytest.approx(a_rr / 0.42, rel=1e-12)
    assert s["heading_pid"] == pytest.approx(a_rr / 0.5, rel=1e-12)
    assert s["depth"] > 2.0 and s["pitch_pid"] > 1.5
    red = lm.dive_reduced()
    b_q = float(red.B[0, 0, 0])
    before = pitch_pid(lm, ap.pitch_pid_poles).K[0, 1]
    after = pitch_pid(lm, out.pitch_pid_poles).K[0, 1]
    assert before * b_q < 0.0 < after * b_q + 1e-12
    # analytic: eta and the integral pole scale with the poles (same boundary layer eta / lambda)
    assert out.depth_eta / out.depth_poles[1] == pytest.approx(ap.depth_eta / ap.depth_poles[1], rel=1e-12)
    assert out.depth_laws.integral_pole == pytest.approx(ap.depth_laws.integral_pole * s["depth"], rel=1e-12)
    assert dataclasses.replace(out, depth_poles=ap.depth_poles, depth_eta=ap.depth_eta, depth_laws=ap.depth_laws,
                               pitch_pid_poles=ap.pitch_pid_poles, yaw_poles=ap.yaw_poles, yaw_eta=ap.yaw_eta,
                               yaw_laws=ap.yaw_laws, heading_pid_poles=ap.heading_pid_poles) == ap  # nothing else


@pytest.fixture(scope="module")
def remus_mission():
    from auvcli.api.studies import follow
    from auvcli.config.scenario import load_config

    # the shipped example mission, default sensors and fins, flown by the REMUS 100
    return follow(None, load_config(None).with_vehicle("remus100"), laws=("smc", "sta", "pid"))


def test_remus_example_mission_finishes_with_smc_sta_pid(remus_mission):
    # regression (2026-12-24, this branch, after the sway-decay correction a185fed): every law finishes, no
    # rudder chattering. Measured smc / sta / pid: cross-track RMS 1.24 / 0.777 / 0.842 m, z_e RMS 0.0458 /
    # 0.0329 / 0.0759 m, rudder TV 5.77 / 429 / 4.90 rad, at the limit 0 / 24.2 / 7.5 s (before the passenger
    # rule: smc TV 1000 rad, 354 s at the limit; sta 1010 rad; pid cross-track 3.7 km). Bounds: 2x measured
    m = remus_mission.to_pandas().set_index("law")
    assert m["finished"].all()
    assert (m["vertical_track_rms_m"] < 0.2).all()
    assert (m["cross_track_rms_m"] < 2.5).all()
    tv = m["rudder_total_variation_rad"]
    assert tv["smc"] < 12.0 and tv["pid"] < 10.0 and tv["sta"] < 900.0
    assert (m["rudder_time_at_limit_s"] < 50.0).all()
