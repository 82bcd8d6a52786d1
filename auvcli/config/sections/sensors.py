"""The ``[sensors]`` config section: the navigation sensors ``follow``, ``autopilot`` and
``montecarlo --autopilot coupled`` fly with (the controllers and the guidance see these signals,
never the true state or current; ``reproduce-paper`` and the paper's studies fly the paper's
ideal signals and ignore the section).

Layout (optional; these are the defaults, typical published specifications, 1 sigma; the sources
are in :mod:`auvcli.simulate.sensor_spec`)::

    [sensors]
    enabled = true                 # false (or follow --ideal-sensors): fly on the true signals
    seed = 0                       # added to every run's seed (the mission's current seed)
    # AHRS (Xsens MTi-300 class)
    attitude_noise_deg = 0.05      # roll, pitch, heading white noise (MTi angular resolution)
    roll_pitch_bias_deg = 0.2      # per-run constant (MTi-300: 0.2 deg static)
    heading_bias_deg = 1.0         # per-run constant (MTi-300: 1.0 deg yaw)
    rate_noise_dps = 0.0707        # p, q, r (0.01 deg/s/sqrt(Hz) over 50 Hz)
    rate_bias_dps = 0.00278        # 10 deg/h
    ahrs_rate_hz = 100.0
    # pressure depth (Paroscientific Digiquartz / Keller 33X class: 0.01 % of a 300 m range)
    depth_noise_m = 0.01
    depth_bias_m = 0.03
    depth_rate_hz = 10.0
    # DVL (Teledyne RDI Workhorse Navigator 600 kHz class)
    dvl_noise_mps = 0.003          # bottom track, per ping
    dvl_bias_mps = 0.004           # bottom track, per run (+-0.3 % +-0.2 cm/s at 1.5 m/s)
    dvl_water_noise_mps = 0.01     # water track, per ping (typical)
    dvl_water_bias_mps = 0.004
    dvl_rate_hz = 5.0
    # position: aided-INS output (x, y)
    position_noise_m = 0.02        # short-term jitter of the filtered position (our estimate)
    position_bias_m = 0.0
    position_rate_hz = 10.0
    # navigation filter after the sensors (the same for every law; auvcli.simulate.blocks.nav_filter)
    filter = true
    filter_rate_time_constant_s = 0.5       # p, q, r low-pass
    filter_velocity_time_constant_s = 1.0   # u, v, w (DVL bottom track) low-pass
    filter_attitude_time_constant_s = 2.0   # phi, theta, psi complementary with the gyro
    filter_position_time_constant_s = 2.0   # x, y, z complementary with the DVL's velocity over ground
    filter_current_time_constant_s = 30.0   # the measured current low-pass (0 for any: unfiltered)

Parsed at the edge into a frozen :class:`~auvcli.simulate.sensor_spec.SensorsSpec` (SI);
a bad value is one line naming the file and the key.
"""

from __future__ import annotations

from pathlib import Path

from auvcli.config.reader import Table
from auvcli.simulate.sensor_spec import DEFAULTS, FILTER_KEYS, KEYS, SensorsSpec

#: Largest noise / bias accepted, per unit (beyond: a typo, not a sensor).
_LIMITS = {"deg": 90.0, "dps": 100.0, "m": 1000.0, "mps": 10.0, "hz": 1e6}


def read_sensors(t: Table, base: Path) -> SensorsSpec:
    """Read and validate ``[sensors]`` (the defaults for an empty or absent table) into a
    :class:`SensorsSpec`; the parameters of every section reader (:func:`auvcli.config.sections.limits.read_limits`)."""
    values = {"enabled": t.boolean("enabled", DEFAULTS.enabled), "seed": t.integer("seed", DEFAULTS.seed, ge=0,
                                                                                    le=2**62)}
    for key, (field, unit) in KEYS.items():
        hi = _LIMITS[key.rsplit("_", 1)[1]]
        default = getattr(DEFAULTS, field) / unit
        if key.endswith("_hz"):
            values[field] = t.number(key, default, gt=0.0, le=hi) * unit
        else:
            values[field] = t.number(key, default, ge=0.0, le=hi) * unit
    values["filter"] = t.boolean("filter", DEFAULTS.filter)
    for key, field in FILTER_KEYS.items():
        values[field] = t.number(key, getattr(DEFAULTS, field), ge=0.0, le=3600.0)
    t.finish()
    return SensorsSpec(**values)


def autopilot_with_sensors(cfg, ideal: bool = False) -> object:
    """The config's ``[autopilot]`` manoeuvre with its ``[sensors]`` (what ``autopilot`` and
    ``montecarlo --autopilot coupled`` fly).

    Parameters
    ----------
    cfg : Config
    ideal : bool
        Fly on the true signals (``--ideal-sensors``).

    Returns
    -------
    ManoeuvreSpec
    """
    import dataclasses

    sensors = cfg.section("sensors")
    if ideal or not sensors.enabled:
        return dataclasses.replace(cfg.section("autopilot"), sensors=None)
    # the autopilot holds the depth and heading it measures: its true error includes the sensors' bias
    nav = (NAVIGATION_BIAS_FACTOR * sensors.depth_bias, NAVIGATION_BIAS_FACTOR * sensors.heading_bias)
    return dataclasses.replace(cfg.section("autopilot"), sensors=sensors, navigation_band=nav)


#: The bands of the autopilot's flown runs grow by this many bias standard deviations of the depth and
#: heading sensors (99.7 % of the per-run bias draws of a normal distribution).
NAVIGATION_BIAS_FACTOR = 3.0
