"""Gain scheduling (auvcli.sweep.closedloop.GainTable, auvcli.sweep.schedule)."""

from __future__ import annotations

import numpy as np
import pytest

from auvcli.control.smc import design
from auvcli.linearize import analytic_yaw
from auvcli.paper.published import PAPER_POLES
from auvcli.sweep.closedloop import GainTable


@pytest.fixture(scope="module")
def laws(params):
    sp = np.array([0.5, 1.0, 1.5])
    lm = analytic_yaw(params, sp)
    return design(lm.A, lm.B[..., 0], poles=PAPER_POLES, eta=0.002 * sp / 0.75, phi=0.01, speed=sp)


def test_schedule_interpolates_linearly_and_holds_ends(laws):
    """analytic: at a grid speed the table returns that law exactly; halfway between two grid
    speeds the mean of their gains (linear in u); outside the grid the end values."""
    tab = GainTable.concat([GainTable.scheduled(laws, np.zeros(3), np.zeros(3)),
                            GainTable.fixed(laws.index(0), np.zeros(1), np.zeros(1))])
    K, S, g, phi, d0, v0 = tab.at(np.array([1.0, 1.0]))
    assert np.abs(K[0] - laws.K[1]).max() < 1e-15, f"K at a grid speed: {K[0]} vs {laws.K[1]}"
    assert abs(g[0] - laws.switching_gain[1]) < 1e-15
    assert np.abs(K[1] - laws.K[0]).max() < 1e-15, "the fixed run ignores u"
    K, S, g, *_ = tab.at(np.array([1.25, 1.25]))
    mid = 0.5 * (laws.K[1] + laws.K[2])
    assert np.abs(K[0] - mid).max() < 1e-12, f"midpoint K {K[0]} vs mean {mid}"
    assert abs(g[0] - 0.5 * (laws.switching_gain[1] + laws.switching_gain[2])) < 1e-15
    K, S, g, *_ = tab.at(np.array([3.0, 0.1]))
    assert np.abs(K[0] - laws.K[2]).max() < 1e-15, "above the grid: hold the last law"
    K, S, g, *_ = tab.at(np.array([0.1, 0.1]))
    assert np.abs(K[0] - laws.K[0]).max() < 1e-15, "below the grid: hold the first law"


def test_scheduled_equals_fixed_when_speed_does_not_change(params, model):
    """analytic: with the propeller held at trim, u stays at the design speed, so a schedule whose
    grid point is that speed flies the same trajectory as the fixed law there (tol 1e-6 deg;
    u drifts slightly during the turn, and the neighbouring laws are close)."""
    from auvcli.linearize import numeric
    from auvcli.simulate.scenario import CourseProfile, course_batch
    from auvcli.sweep.closedloop import simulate_table
    from auvcli.trim import trim

    sp = np.array([0.75, 0.7500001])
    tp = trim(params, sp, model=model)
    lm = numeric(params, tp, model=model).yaw()
    law = design(lm.A, lm.B[..., 0], poles=PAPER_POLES, eta=0.002 * sp / 0.75, phi=0.01, speed=sp)
    tab = GainTable.concat([GainTable.scheduled(law, tp.inputs[:, 0], tp.state[:, 1]),
                            GainTable.fixed(law.index(0), tp.inputs[:1, 0], tp.state[:1, 1])])
    cb = course_batch([CourseProfile((0.0,), (np.radians(10.0),))] * 2, np.zeros(2))
    run = simulate_table(model, tab, np.repeat(tp.state[:1], 2, 0), np.full(2, tp.inputs[0, 1]),
                         lambda t: np.full(2, tp.inputs[0, 2]), cb, duration=20.0, dt=0.1, eta=law.eta)
    d = np.degrees(np.abs(run.state[:, 0, 11] - run.state[:, 1, 11]).max())
    assert d < 1e-6, f"scheduled vs fixed heading differ by {d:.2e} deg"
    assert run.metrics["rms_heading_error_deg"][0] > 1.0, "the course step must actually be flown"
