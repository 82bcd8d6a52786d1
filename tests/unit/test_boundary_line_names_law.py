"""The printed boundary-layer line of a follow run names the law it describes (issue 25 item 3 leftovers).

With a user's depth law (``--laws module:Name``) the yaw plane is flown by the shipped smc: the line must
say so, not read as if it described the user's law.
"""

from __future__ import annotations

from auvcli.mission.boundary import BoundaryLayer, design_lines

# regression: the smc yaw layer of the example autopilot at 1.5 m/s (follow --json, designs.<law>.yaw)
_BL = {"phi": 0.122, "rule": "balance", "phi_spec": 0.01, "eta_over_lambda": 0.122, "lambda_per_s": 0.41,
       "noise_sigma": 5.6e-4, "noise_floor": 1.68e-3, "noise_factor": 3.0, "layer_pole_per_s": 0.41,
       "lag_bandwidth_per_s": 1.667}


def _layer() -> BoundaryLayer:
    b = _BL
    return BoundaryLayer(b["phi"], b["rule"], b["phi_spec"], b["eta_over_lambda"], b["lambda_per_s"],
                         b["noise_sigma"], b["noise_floor"], b["lag_bandwidth_per_s"],
                         b["layer_pole_per_s"] * b["phi"])


def test_user_depth_law_line_names_smc_yaw_beside_it():
    designs = {"WrongDepth": {"depth": {"law": "WrongDepth", "source": "x.py:WrongDepth", "plane": "depth"},
                              "yaw": {"boundary_layer": _BL}}}
    (line,) = design_lines(designs)
    # analytic: the yaw plane's law is the shipped smc; the user's depth law is named as its neighbour
    assert line == "boundary layer " + _layer().line("yaw (beside your depth law WrongDepth)", "smc")
    assert line.startswith("boundary layer smc yaw (beside your depth law WrongDepth): phi = 0.122")


def test_shipped_law_line_unchanged():
    (line,) = design_lines({"smc": {"yaw": {"boundary_layer": _BL}}})
    assert line == "boundary layer " + _layer().line("yaw", "smc")  # analytic: the law's own name
