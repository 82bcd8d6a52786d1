"""The REMUS 100 vehicle file (TOML, units in the key names) -> a validated :class:`Remus100Params`.

The file's shape is ``configs/vehicles/remus100.toml``: ``[source]``, ``[hull]``, ``[damping]``,
``[lift_drag]``, ``[crossflow]``, ``[propeller]``, ``[fins]`` and ``[actuators]``; every key is
required and no other is allowed. A bad file raises one :class:`~auvcli.errors.ConfigError` line
naming the file, the key and what is allowed (exit status 2).
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from auvcli.config.reader import Table, load_toml
from auvcli.errors import ConfigError
from auvcli.vehicle.remus100 import Remus100Params, compile_model

#: (section, key in the file, field of Remus100Params, range keywords) of the plain numbers.
_NUMBERS: tuple[tuple[str, str, str, dict], ...] = (
    ("hull", "length_m", "length", dict(gt=0.0)),
    ("hull", "diameter_m", "diameter", dict(gt=0.0)),
    ("hull", "spheroid_scale", "spheroid_scale", dict(gt=0.0)),
    ("hull", "mass_density_kg_m3", "mass_density", dict(gt=0.0)),
    ("hull", "gravity_m_s2", "gravity", dict(gt=0.0)),
    ("hull", "buoyancy_ratio", "buoyancy_ratio", dict(ge=0.0)),
    ("hull", "roll_added_inertia_ratio", "roll_added_inertia_ratio", dict(ge=0.0)),
    ("damping", "surge_time_constant_s", "surge_time_constant", dict(gt=0.0)),
    ("damping", "sway_time_constant_s", "sway_time_constant", dict(gt=0.0)),
    ("damping", "yaw_time_constant_s", "yaw_time_constant", dict(gt=0.0)),
    ("damping", "roll_damping_ratio", "roll_damping_ratio", dict(ge=0.0)),
    ("damping", "pitch_damping_ratio", "pitch_damping_ratio", dict(ge=0.0)),
    ("damping", "surge_damping_decay_s_m", "surge_damping_decay", dict(ge=0.0)),
    ("damping", "sway_damping_decay_s_m", "sway_damping_decay", dict(ge=0.0)),
    ("lift_drag", "planform_fraction", "planform_fraction", dict(gt=0.0, le=1.0)),
    ("lift_drag", "hull_drag_coefficient", "hull_drag_coefficient", dict(ge=0.0)),
    ("lift_drag", "oswald_efficiency", "oswald_efficiency", dict(gt=0.0, le=1.0)),
    ("crossflow", "drag_coefficient", "crossflow_drag_coefficient", dict(ge=0.0)),
    ("propeller", "diameter_m", "propeller_diameter", dict(gt=0.0)),
    ("propeller", "thrust_deduction", "thrust_deduction", dict(ge=0.0, lt=1.0)),
    ("propeller", "wake_fraction", "wake_fraction", dict(ge=0.0, lt=1.0)),
    ("propeller", "kt0", "kt0", dict(gt=0.0)),
    ("propeller", "kq0", "kq0", dict(ge=0.0)),
    ("propeller", "kt_max", "kt_max", dict(ge=0.0)),
    ("propeller", "kq_max", "kq_max", dict(ge=0.0)),
    ("propeller", "ja_max", "ja_max", dict(gt=0.0)),
    ("propeller", "roll_torque_scale", "roll_torque_scale", dict(ge=0.0)),
    ("fins", "rudder_area_m2", "rudder_area", dict(gt=0.0)),
    ("fins", "stern_plane_area_m2", "stern_plane_area", dict(gt=0.0)),
    ("fins", "rudder_lift_coefficient", "rudder_lift_coefficient", dict(gt=0.0)),
    ("fins", "stern_plane_lift_coefficient", "stern_plane_lift_coefficient", dict(gt=0.0)),
    ("fins", "rudder_x_m", "rudder_x", dict(lt=0.0)),
    ("fins", "stern_plane_x_m", "stern_plane_x", dict(lt=0.0)),
)
_SECTIONS = ("hull", "damping", "lift_drag", "crossflow", "propeller", "fins", "actuators")


def load_remus100(path: str | Path, water_density: float = 1026.0) -> Remus100Params:
    """Load and validate a REMUS 100 vehicle file.

    Parameters
    ----------
    path : str or Path
        The TOML file.
    water_density : float
        rho, kg/m^3, an environment parameter supplied by the scenario (MSS: 1026).

    Returns
    -------
    Remus100Params

    Raises
    ------
    ConfigError
        On a missing, unknown or out-of-range key (one line naming it).
    """
    file = str(path)
    root = Table(load_toml(path), file)
    src = root.table("source", required=True)
    citation = src.string("citation", required=True)
    name = src.string("name", required=True)
    src.finish()
    tables = {s: root.table(s, required=True) for s in _SECTIONS}
    values = {field: tables[sec].number(key, required=True, **rng) for sec, key, field, rng in _NUMBERS}
    hull = tables["hull"]
    cg = hull.numbers("cg_m", required=True, length=3)
    cb = hull.numbers("cb_m", required=True, length=3)
    if not cg[2] > cb[2]:
        raise hull.error("cg_m", f"z_G = {cg[2]:g} m must be below the centre of buoyancy z_B = {cb[2]:g} m "
                                 "(z_G > z_B: the roll and pitch natural frequencies of the damping need it)")
    a = tables["actuators"]
    fins = {k: math.radians(a.number(k, required=True, gt=0.0, le=90.0))
            for k in ("rudder_limit_deg", "stern_plane_limit_deg")}
    if fins["rudder_limit_deg"] != fins["stern_plane_limit_deg"]:
        raise a.error("stern_plane_limit_deg", "must equal rudder_limit_deg for now (one fin limit per vehicle)")
    rpm = a.number("propeller_limit_rpm", required=True, gt=0.0)
    t_fin = a.number("fin_time_constant_s", required=True, ge=0.0)
    t_prop = a.number("propeller_time_constant_s", required=True, ge=0.0)
    rate = a.number("fin_rate_limit_deg_s", required=True, gt=0.0)
    for t in tables.values():
        t.finish()
    root.finish()
    if values["spheroid_scale"] * values["diameter"] >= values["spheroid_scale"] * values["length"]:
        raise hull.error("diameter_m", f"{values['diameter']:g} m must be less than length_m "
                                       f"{values['length']:g} (a prolate spheroid)")
    if not (math.isfinite(water_density) and water_density > 0):
        raise ConfigError(None, "water_density_kg_m3", f"value {water_density} must be > 0")
    params = Remus100Params(
        name=name, source=citation, cg=cg, cb=cb, water_density=water_density, **values,
        fin_limit=fins["rudder_limit_deg"], propeller_limit=rpm * math.pi / 30.0,
        fin_time_constant=t_fin, propeller_time_constant=t_prop, fin_rate_limit=math.radians(rate),
    )
    M = compile_model(params).M
    least = float(np.linalg.eigvalsh(0.5 * (M + np.swapaxes(M, -1, -2))).min())
    if not (least > 0 and np.isfinite(M).all()):
        raise hull.error("spheroid_scale", f"the mass matrix M_RB + M_A is not positive definite (least eigenvalue "
                                           f"{least:.4g}): check the hull dimensions and cg_m")
    return params
