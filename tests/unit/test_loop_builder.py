"""The one loop builder's set-up (auvcli/simulate/build.py, simulate/yaw.py): what each LoopSetup field builds.

Each expected value is *analytic*: it follows from the field's definition (which slots saturate,
which state the run starts in, which plant flies), not from another run.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from auvcli.control import smc
from auvcli.errors import UsageError
from auvcli.paper.published import paper_design_spec
from auvcli.simulate.blocks import LinearPlant, SixDofPlant
from auvcli.simulate.build import RUDDER, STERN_PLANE, coupled_loop
from auvcli.simulate.scenario import CourseProfile, DisturbanceProfile, course_batch
from auvcli.simulate.setup import LoopSetup
from auvcli.simulate.yaw import law_rows, yaw_loop, yaw_result, yaw_setup
from auvcli.vehicle.dynamics import STATE_NAMES

Z, PSI, V = (STATE_NAMES.index(n) for n in ("z", "psi", "v"))


@pytest.fixture(scope="module")
def law(yaw_numeric, trim_paper):
    return smc.design(yaw_numeric, paper_design_spec())


def _yaw(params, trim_paper, law, model, **fields):
    B = len(trim_paper)
    course = course_batch([CourseProfile()] * B, np.zeros(B))
    return yaw_loop(params, trim_paper, law, course=course, setup=LoopSetup(**fields), model=model)


def test_fin_slots_choose_the_saturated_and_lagged_fins(params, trim_paper, law, model):
    # analytic: saturation +-fin_limit and lag tau on exactly the slots named; the others stay ideal
    fin, tau = float(params.fin_limit), float(params.actuator_time_constant)
    loop, _ = _yaw(params, trim_paper, law, model, fin_slots=(RUDDER,), actuator_lag=True)
    a = loop.actuator
    assert np.all(a.upper[:, RUDDER] == fin) and np.all(a.lower[:, RUDDER] == -fin)
    assert np.all(a.tau[:, RUDDER] == tau)
    assert np.all(np.isinf(a.upper[:, STERN_PLANE])) and np.all(a.tau[:, STERN_PLANE] == 0.0)
    both, _ = _yaw(params, trim_paper, law, model, actuator_lag=True)  # default: rudder and stern plane
    assert np.all(both.actuator.upper[:, STERN_PLANE] == fin) and np.all(both.actuator.tau[:, STERN_PLANE] == tau)
    off, _ = _yaw(params, trim_paper, law, model, fin_saturation=False)
    assert np.all(np.isinf(off.actuator.upper))


def test_initial_state_is_the_trim_with_heading_and_depth(params, trim_paper, law, model):
    # analytic: x0 = trim state, psi = initial_heading, z = initial_depth (None: the trim depth)
    psi0 = np.radians([10.0, -20.0])
    _, x0 = _yaw(params, trim_paper, law, model, initial_heading=psi0, initial_depth=None)
    expected = trim_paper.state.copy()
    expected[:, PSI] = psi0
    np.testing.assert_array_equal(x0, expected)
    _, x5 = _yaw(params, trim_paper, law, model, initial_depth=5.0)
    assert np.all(x5[:, Z] == 5.0)


def test_linear_plant_flies_the_laws_own_model_in_deviations(params, trim_paper, law, model):
    # analytic: the linear plant holds (v - v_trim, r, psi) and the law's (A, b); gains with zero trim
    psi0 = np.radians([3.0, 4.0])
    loop, x0 = _yaw(params, trim_paper, law, model, plant="linear", initial_heading=psi0)
    assert isinstance(loop.plant, LinearPlant)
    np.testing.assert_array_equal(loop.plant.A, law.A)
    np.testing.assert_array_equal(x0, np.stack([np.zeros(2), np.zeros(2), psi0], -1))
    assert np.all(loop.channels[0].gains.trim == 0.0)
    six, _ = _yaw(params, trim_paper, law, model)
    assert isinstance(six.plant, SixDofPlant)
    np.testing.assert_array_equal(six.channels[0].gains.trim[:, 0], trim_paper.state[:, V])


def test_bad_setups_are_refused(params, trim_paper, law, model, yaw_numeric):
    # analytic: an unknown plant, the linear plant in a current or with a depth law: one-line errors
    with pytest.raises(UsageError, match="plant"):
        LoopSetup(plant="quadratic")
    with pytest.raises(UsageError, match="ocean current"):
        _yaw(params, trim_paper, law, model, plant="linear", current_ned=np.array([0.0, 0.1, 0.0]))
    with pytest.raises(UsageError, match="depth channel"):
        coupled_loop(params, trim_paper, law, law, references=(), setup=LoopSetup(plant="linear"), model=model)
    sim = dataclasses.make_dataclass("Sim", [("sway_reference", str), ("rudder_saturation", bool),
                                             ("actuator_lag", bool), ("disturbance", object)])
    with pytest.raises(UsageError, match="sway_reference"):
        yaw_setup(sim("body", True, False, DisturbanceProfile()), 2, switching="tanh")


def test_per_run_integrator_gain_and_rows_reach_the_channel(params, trim_paper, law, model):
    # analytic: yaw_ki per run is the channel's ki; law_rows(law, [1, 0]) swaps the laws' rows
    swapped = law_rows(law, [1, 0])
    np.testing.assert_array_equal(swapped.K, law.K[[1, 0]])
    loop, _ = _yaw(params, trim_paper, swapped, model, yaw_ki=np.array([0.0, 0.05]))
    np.testing.assert_array_equal(loop.channels[0].ki, [0.0, 0.05])
    np.testing.assert_array_equal(loop.channels[0].gains.K, law.K[[1, 0]])


def test_yaw_result_refuses_bad_steps(params, trim_paper, law, model):
    # analytic: dt and duration must be positive and finite, on_divergence one of raise | flag
    loop, x0 = _yaw(params, trim_paper, law, model)
    for kw in (dict(dt=0.0), dict(dt=math.nan), dict(duration=-1.0), dict(on_divergence="ignore")):
        args = dict(dt=0.05, duration=1.0, speed=trim_paper.speed) | kw
        with pytest.raises(UsageError):
            yaw_result(loop, x0, **args)
