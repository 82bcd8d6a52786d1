"""What a loop flew between its plant and its laws, as one JSON record: the sensors, the navigation
filter, the fin dynamics and the reference filter actually flown (not the config as written: with
``--ideal-sensors`` or ``[sensors] enabled = false`` the sensors are ``None``).

Every ``follow``, ``autopilot`` and ``montecarlo --autopilot coupled`` result carries it as ``loop``
(its ``summary()``, metrics.json / summary.json and provenance.json ``extra.loop``); the report pages
state it in one line (:func:`auvcli.report.flown.loop_line`). The keys and units are the config's
(``[sensors]``, ``[mission.autopilot]``, the vehicle file's ``[actuators]``)::

    {"sensors": {"seed": 0, "attitude_noise_deg": 0.05, ...} | None,      # None: the true signals
     "navigation_filter": {"filter_rate_time_constant_s": 0.5, ...} | None,
     "fins": {"time_constant_s": 0.1, "rate_limit_deg_s": 30.0} | None,   # None: ideal fins (saturation only)
     "reference_filter": {"reference_natural_frequency_rad_s": 1.0, ...} | None}
"""

from __future__ import annotations

import math
from collections.abc import Mapping

from auvcli.simulate.sensor_spec import SensorsSpec


def loop_record(*, sensors: SensorsSpec | None, fin_time_constant: float, fin_rate_limit: float,
                reference_filter: Mapping | None = None) -> dict:
    """The record of what a loop flew (see the module docstring).

    Parameters
    ----------
    sensors : SensorsSpec or None
        The sensors passed to the loop (None or disabled: the true signals).
    fin_time_constant : float
        The fins' first-order lag, s (0: none).
    fin_rate_limit : float
        The fins' rate limit, rad/s (inf: none).
    reference_filter : mapping or None
        The reference filter's record (``ReferenceFilterSpec.record()``; None: none flown).

    Returns
    -------
    dict
        JSON-ready.
    """
    lag = float(fin_time_constant)
    rate = float(fin_rate_limit)
    fins = None if lag == 0.0 and math.isinf(rate) else {
        "time_constant_s": lag, "rate_limit_deg_s": None if math.isinf(rate) else float(f"{math.degrees(rate):.12g}")}
    return {"sensors": None if sensors is None else sensors.record(),
            "navigation_filter": None if sensors is None else sensors.filter_record(),
            "fins": fins, "reference_filter": None if reference_filter is None else dict(reference_filter)}


def setup_record(params, setup) -> dict:
    """The record of a loop built from ``setup`` by :func:`auvcli.simulate.build.coupled_loop` (the fins' lag
    and rate limit from the vehicle, under the same flags the build reads; no reference filter).

    Parameters
    ----------
    params : VehicleParams
        The vehicle (a batch: its first run's fins, the Monte Carlo does not draw them).
    setup : LoopSetup

    Returns
    -------
    dict
    """
    import numpy as np

    def first(v) -> float:
        return float(np.asarray(v, float).ravel()[0])

    return loop_record(sensors=setup.sensors,
                       fin_time_constant=first(params.fin_time_constant) if setup.actuator_lag else 0.0,
                       fin_rate_limit=first(params.fin_rate_limit) if setup.fin_rate_limit else math.inf)
