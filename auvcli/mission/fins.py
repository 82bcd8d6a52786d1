"""What ``follow`` puts between its guidance and the plant besides the channels: the fin dynamics of the
vehicle (lag and rate limit, :class:`~auvcli.simulate.blocks.actuator.Actuator`) and the reference filter
after the guidance (:class:`~auvcli.simulate.blocks.ref_filter.RefFilter`), both from ``[mission.autopilot]``.
"""

from __future__ import annotations

import numpy as np

from auvcli.mission.spec import AutopilotSpec
from auvcli.simulate.blocks.ref_filter import RefFilter
from auvcli.simulate.flown import loop_record
from auvcli.simulate.sensor_spec import SensorsSpec
from auvcli.vehicle.params import VehicleParams

#: The references the filter smooths: the heading (an angle), the pitch reference of the PID and the
#: pitch feed-forward of the sliding-mode depth channel (both step at a waypoint switch with pi_v).
FILTERED = (("psi_d", True, "heading"), ("theta_d", False, "pitch"), ("los.path_pitch", False, "pitch"))


def fin_dynamics(params: VehicleParams, ap: AutopilotSpec) -> dict:
    """The fins' lag and rate limit (keywords of :meth:`Actuator.fins`): the vehicle file's, or the
    ``[mission.autopilot]`` overrides; none with ``actuator_lag = false`` (the paper's ideal fins).

    Parameters
    ----------
    params : VehicleParams
    ap : AutopilotSpec

    Returns
    -------
    dict
        ``tau`` (s) and ``rate`` (rad/s).
    """
    if not ap.actuator_lag:
        return {"tau": 0.0, "rate": np.inf}
    tau = ap.fin_time_constant if ap.fin_time_constant is not None else float(params.fin_time_constant)
    rate = ap.fin_rate_limit if ap.fin_rate_limit is not None else float(params.fin_rate_limit)
    return {"tau": float(tau), "rate": float(rate)}


def reference_filters(ap: AutopilotSpec) -> tuple:
    """The reference blocks after the guidance: one :class:`RefFilter` on :data:`FILTERED` (none when the
    filter is off).

    Parameters
    ----------
    ap : AutopilotSpec

    Returns
    -------
    tuple of RefFilter
    """
    rf = ap.reference_filter
    if not rf.enabled:
        return ()
    lim = {"heading": (rf.heading_rate_limit, rf.heading_accel_limit),
           "pitch": (rf.pitch_rate_limit, rf.pitch_accel_limit)}
    n = len(FILTERED)
    return (RefFilter(tuple(name for name, _, _ in FILTERED), tuple(a for _, a, _ in FILTERED),
                      np.full(n, rf.natural_frequency), np.full(n, rf.damping),
                      np.array([lim[k][0] for _, _, k in FILTERED]), np.array([lim[k][1] for _, _, k in FILTERED])),)


def follow_loop_record(params: VehicleParams, ap: AutopilotSpec, sensors: SensorsSpec | None) -> dict:
    """What ``follow`` flies besides the plant and the laws (:func:`auvcli.simulate.flown.loop_record`): the
    sensors and navigation filter, the fins of :func:`fin_dynamics`, the reference filter of ``ap``.

    Parameters
    ----------
    params : VehicleParams
    ap : AutopilotSpec
    sensors : SensorsSpec or None
        As passed to the loops (None or disabled: the true signals).

    Returns
    -------
    dict
    """
    fins = fin_dynamics(params, ap)
    return loop_record(sensors=sensors, fin_time_constant=fins["tau"], fin_rate_limit=fins["rate"],
                       reference_filter=ap.reference_filter.record())
