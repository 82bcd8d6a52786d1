"""One rudder / stern-plane sign convention for every registered vehicle model (auvcli.vehicle.models).

auvcli's convention is the NPS AUV II's (Healey & Lienard 1993): a positive rudder turns the vehicle
to port (r_dot < 0), a positive stern plane pitches the nose down (q_dot < 0). A model whose source
uses other signs maps its inputs where its equations read them (the REMUS 100: remus100.m's rudder
is negated), so a law written once flies every vehicle the same way round.
"""

from __future__ import annotations

import numpy as np
import pytest

from auvcli.config import vehicles
from auvcli.resources import configs_dir
from auvcli.trim import trim
from auvcli.vehicle import models


def _at_trim(name: str, speed: float = 1.5):
    entry = models.get(name)
    params = vehicles.load(name, configs_dir() / entry.file, entry.water_density)
    model = entry.compile(params)
    t = trim(params, np.array([speed]), model=model)
    return model, t.state[0], t.inputs[0]


@pytest.mark.parametrize("name", list(models.MODELS))
def test_positive_rudder_turns_to_port(name):
    # analytic: the convention; d(r_dot)/d(delta_r) at trim by a central difference (+-0.01 rad)
    model, x, u = _at_trim(name)
    h = np.array([0.01, 0.0, 0.0])
    b = (model.derivative(x, u + h) - model.derivative(x, u - h)) / 0.02
    assert b[5] < 0.0
    assert abs(b[4]) < 1e-2 * abs(b[5])       # analytic: the rudder acts in the yaw plane


@pytest.mark.parametrize("name", list(models.MODELS))
def test_positive_stern_plane_pitches_nose_down(name):
    # analytic: the convention; d(q_dot)/d(delta_s) at trim by a central difference (+-0.01 rad)
    model, x, u = _at_trim(name)
    h = np.array([0.0, 0.01, 0.0])
    b = (model.derivative(x, u + h) - model.derivative(x, u - h)) / 0.02
    assert b[4] < 0.0
    assert abs(b[5]) < 1e-2 * abs(b[4])       # analytic: the stern plane acts in the vertical plane


def test_every_model_says_how_its_inputs_map():
    # regression: each record names its map; the REMUS 100's says the rudder is negated
    assert all(m.input_map for m in models.MODELS.values())
    assert "rudder negated" in models.get("remus100").input_map
