"""Success of a Monte Carlo run: one rule per manoeuvre kind, used by every Monte Carlo.

- **heading** (a course change; the yaw autopilot of ``auvcli montecarlo``, the per-point Monte
  Carlo of ``auvcli study`` and the heading channel of ``--autopilot coupled``):
  ``|final heading error| <= heading_tolerance`` (compared in radians) and the rudder saturated
  for less than ``max_saturation_fraction`` of the run.
- **depth** (a depth change; the depth channel of ``--autopilot coupled``):
  ``|final depth error| <= depth_tolerance`` (m, the ``[autopilot]`` depth band) and the stern
  plane saturated for less than ``max_saturation_fraction`` of the run.

A run of both (the coupled autopilot) succeeds when both rules hold. A diverged run has NaN
metrics and fails (every comparison with NaN is false).
"""

from __future__ import annotations

import numpy as np

#: The manoeuvre kinds with a success rule.
KINDS = ("heading", "depth")


def heading_success(error_final_deg, saturation_fraction, spec) -> np.ndarray:
    """Success of course-change runs (the heading rule of the module docstring).

    Parameters
    ----------
    error_final_deg : array_like
        Final heading error of each run, deg.
    saturation_fraction : array_like
        Share of the run with the rudder saturated.
    spec : MonteCarloSection
        ``heading_tolerance`` (rad) and ``max_saturation_fraction``.

    Returns
    -------
    ndarray of bool
    """
    err = np.abs(np.radians(np.asarray(error_final_deg, float)))
    sat = np.asarray(saturation_fraction, float)
    with np.errstate(invalid="ignore"):
        return (err <= spec.heading_tolerance) & (sat < spec.max_saturation_fraction)


def depth_success(error_final_m, saturation_fraction, depth_tolerance: float, spec) -> np.ndarray:
    """Success of depth-change runs (the depth rule of the module docstring).

    Parameters
    ----------
    error_final_m : array_like
        Final depth error of each run, m.
    saturation_fraction : array_like
        Share of the run with the stern plane saturated.
    depth_tolerance : float
        Largest |final depth error| that counts as reached, m.
    spec : MonteCarloSection
        ``max_saturation_fraction``.

    Returns
    -------
    ndarray of bool
    """
    err = np.abs(np.asarray(error_final_m, float))
    sat = np.asarray(saturation_fraction, float)
    with np.errstate(invalid="ignore"):
        return (err <= depth_tolerance) & (sat < spec.max_saturation_fraction)


def success_of(metrics: dict, spec) -> np.ndarray:
    """Success per run of a course change: the heading rule (:func:`heading_success`)
    on the metrics of :mod:`auvcli.simulate.metrics` with the tolerances of ``spec``."""
    return heading_success(metrics["heading_error_final_deg"], metrics["saturation_fraction"], spec)
