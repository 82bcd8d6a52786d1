"""Mission metrics on synthetic traces with analytic values; a kinematic square mission end to end."""

from __future__ import annotations

import math

import numpy as np
import pytest

from auvcli.mission.metrics import MissionEnd, MissionTrace, mission_metrics


def test_metrics_on_analytic_signals():
    dt = 0.01
    t = np.arange(0.0, 100.0 + dt / 2, dt)
    w = 2 * math.pi / 10.0
    ye = np.stack([3.0 * np.sin(w * t), np.full_like(t, 2.0)], 1)
    ze = np.stack([np.where(t < 20.0, 50.0, 0.5), np.zeros_like(t)], 1)
    fins = np.stack([np.stack([0.1 * np.sin(w * t), np.zeros_like(t)], -1),
                     np.stack([np.full_like(t, 0.2), np.zeros_like(t)], -1)], 1)
    arrival = np.array([[0.0, 30.0, 70.0], [0.0, 40.0, np.nan]])
    m = mission_metrics(MissionTrace(t, ye, ze, fins, arrival, [3, 3]), transient=20.0)
    # mission 0 finishes at 70 s: window [20, 70] = 5 whole periods of 3 sin -> RMS 3/sqrt(2) (sampling: 1e-3)
    assert m.cross_track_rms[0] == pytest.approx(3 / math.sqrt(2), rel=1e-3)
    assert m.cross_track_max[0] == pytest.approx(3.0, rel=1e-4)
    assert m.vertical_track_max[0] == 0.5 and m.vertical_track_rms[0] == pytest.approx(0.5)  # transient removed
    # analytic: total variation of 0.1 sin over 7 periods (0..70 s) = 7 * 4 * 0.1; energy 0.01 * 70 / 2
    assert m.fin_total_variation[0, 0] == pytest.approx(2.8, rel=1e-4)
    assert m.fin_energy[0, 0] == pytest.approx(0.35, rel=1e-4)
    # mission 1 never finishes: window = whole trace; constant 0.2 rad for 100 s -> energy 4, variation 0
    assert not m.finished[1] and np.isnan(m.finish_time[1])
    assert m.fin_energy[1, 0] == pytest.approx(4.0, rel=1e-12) and m.fin_total_variation[1, 0] == 0.0
    assert m.cross_track_rms[1] == pytest.approx(2.0)
    assert np.array_equal(m.leg_times[0], [30.0, 40.0]) and m.leg_times[1, 0] == 40.0 and np.isnan(m.leg_times[1, 1])
    df = m.to_pandas()
    assert list(df.index) == [0, 1] and "rudder_energy_rad2s" in df and "leg1_time_s" in df
    rec = m.record(1)
    assert rec["finish_time_s"] is None and rec["finished"] is False


def test_finish_reason_distance_left_min_depth_and_divergence():
    # three 2-leg missions (p0 -> p1 -> p2 along north, 100 m each) on a 10 s trace
    t = np.linspace(0.0, 10.0, 11)
    z = np.zeros((11, 3))
    wp = np.array([[[0.0, 0.0, 5.0], [100.0, 0.0, 5.0], [200.0, 0.0, 5.0]]] * 3)
    arrival = np.array([[0.0, 4.0, 8.0], [0.0, 4.0, np.nan], [0.0, np.nan, np.nan]])
    leg = np.zeros((11, 3))
    leg[4:, :2] = 1.0
    leg[8:, 0] = 2.0
    end = np.array([[210.0, 0.0, 5.0], [150.0, 0.0, 5.0], [110.0, 3.0, 5.0]])
    depth = np.full((11, 3), 5.0)
    depth[9, 0] = -0.05  # mission 0 breaks the surface after its finish (8 s): outside its window
    depth[2, 1] = -0.05
    m = mission_metrics(MissionTrace(t, z + 1.0, z, np.ones((11, 3, 1)), arrival, [3, 3, 3], ("rudder",)), 0.0,
                        ended=MissionEnd(leg, end, wp), depth_t=t, depth=depth,
                        diverged_time=np.array([np.nan, np.nan, 6.0]))
    # analytic: 0 finished; 1 is 50 m short of p2 on leg 1; 2 ended on leg 0 past p1 (x 110 > 100)
    # outside the sphere -> missed, but it diverged at 6 s, which is the reason given
    assert m.finish_reason.tolist() == ["finished", "duration limit", "diverged"]
    assert m.end_leg.tolist() == [2, 1, 0]
    assert m.distance_left[0] == 0.0 and m.distance_left[1] == pytest.approx(50.0)
    assert m.distance_left[2] == pytest.approx(math.hypot(10.0, 3.0) + 100.0)  # analytic: to p1, then leg 1
    assert m.min_depth.tolist() == [5.0, -0.05, 5.0]
    assert np.isnan(m.cross_track_rms[2]) and np.isnan(m.fin_energy[2, 0]) and m.cross_track_rms[1] == 1.0
    rec = m.record(1)
    assert rec["finish_reason"] == "duration limit" and rec["end_leg"] == 1 and rec["above_surface"] is True
    assert m.record(2)["diverged_time_s"] == 6.0 and m.record(0)["diverged_time_s"] is None
    m2 = mission_metrics(MissionTrace(t, z, z, np.ones((11, 3, 1)), arrival, [3, 3, 3], ("rudder",)), 0.0,
                         ended=MissionEnd(leg, end, wp))
    assert m2.finish_reason[2] == "missed waypoint"  # analytic: past the plane at p1, 10.4 m from it


def test_padding_legs_are_nan():
    t = np.linspace(0, 10, 11)
    z = np.zeros((11, 2))
    m = mission_metrics(MissionTrace(t, z, z, np.zeros((11, 2, 1)), np.array([[0, 4.0, 8.0], [0, 5.0, 5.0]]), [3, 2],
                                     ("rudder",)), 0.0)
    # mission 1 has 2 waypoints (padded to 3): one leg of 5 s, finish at 5 s
    assert m.finish_time.tolist() == [8.0, 5.0] and m.leg_times[1, 0] == 5.0 and np.isnan(m.leg_times[1, 1])


def test_kinematic_square_mission_end_to_end():
    # a point mass at 1.5 m/s with perfect heading/pitch tracking flies a 200 m square with LOS;
    # the metrics see the arrival times of the guidance state.
    from auvcli.guidance.los import LosGuidance

    wp = np.array([[[0.0, 0.0, 10.0], [200.0, 0.0, 10.0], [200.0, 200.0, 10.0], [0.0, 200.0, 10.0],
                    [0.0, 0.0, 10.0]]])
    law = LosGuidance(wp, [5], 20.0, 20.0, 0.0, 0.0, 0.3, 5.0)
    U, dt = 1.5, 0.2
    x = np.zeros((1, 12))
    x[0, 8] = 10.0  # on the path's depth (the point mass flies level): the 5 m spheres are 3-D
    st = law.initial_state(x)
    ts, ys, zs, rud = [], [], [], []
    psi_prev = 0.0
    for k in range(3000):
        refs, st = law.step(k * dt, x, st, dt)
        ts.append(k * dt)
        ys.append(refs["cross_track"].copy())
        zs.append(refs["vertical_track"].copy())
        psi = refs["heading"][0]
        rud.append([[(psi - psi_prev + np.pi) % (2 * np.pi) - np.pi]])  # stand-in "fin": heading increment
        psi_prev = psi
        x[0, 6] += dt * U * np.cos(psi)
        x[0, 7] += dt * U * np.sin(psi)
    m = mission_metrics(MissionTrace(np.array(ts), np.array(ys), np.array(zs), np.array(rud), st.arrival,
                                     law.n_waypoints, ("turn",)), 0.0)
    assert m.finished[0]
    # analytic bounds: the path is 800 m; circles of 5 m and the corner cuts shorten it, the LOS
    # turn-in lengthens it by less than the look-ahead per corner
    assert (800.0 - 4 * 2 * 5.0) / U < m.finish_time[0] < (800.0 + 3 * 20.0) / U
    assert m.cross_track_max[0] < 10.0 and m.cross_track_rms[0] < 3.0
    # the heading turns through about 3 x 90 deg (the 4th corner is the end): total variation >= 3 pi/2
    assert m.fin_total_variation[0, 0] >= 3 * np.pi / 2 - 0.05
    assert np.all(m.leg_times[0] > 0)
