"""The vehicle data file (TOML, units in the key names) -> a validated :class:`VehicleParams`.

Reading files is the config layer's job: :mod:`auvcli.vehicle` holds the parameter type and
the dynamics and imports nothing from :mod:`auvcli.config`.
"""

from __future__ import annotations

import math
from pathlib import Path

from auvcli.config.reader import Table, load_toml
from auvcli.errors import ConfigError
from auvcli.vehicle.params import DERIVATIVE_GROUPS, VehicleParams


def _check_inertia(c, inertia, poi) -> None:
    """Refuse a rigid-body inertia tensor no body has: I_g = [[I_x, -I_xy, -I_xz], [-I_xy, I_y, -I_yz],
    [-I_xz, -I_yz, I_z]] must be positive definite and its principal moments must satisfy the triangle
    inequality lambda_i <= lambda_j + lambda_k (each is an integral of the squared distances to two axes;
    Fossen 2021, sec. 3.3). The added mass can hide such an error from the mass-matrix check."""
    import numpy as np

    (ix, iy, iz), (ixy, iyz, ixz) = inertia, poi
    lam = np.linalg.eigvalsh(np.array([[ix, -ixy, -ixz], [-ixy, iy, -iyz], [-ixz, -iyz, iz]], float))
    tol = 1e-9 * float(np.abs(lam).max())
    if lam.min() <= 0 or lam.max() > lam.sum() - lam.max() + tol:
        raise c.error("products_of_inertia_kg_m2",
                      f"with inertia_kg_m2 {list(inertia)} no rigid body has these products (I_xy, I_yz, I_xz): the "
                      f"principal moments {', '.join(f'{v:.4g}' for v in lam)} kg m^2 must be > 0 and each at most the "
                      "sum of the other two")

def load_vehicle(path: str | Path, water_density: float = 1000.0) -> VehicleParams:
    """Load and validate a vehicle data file.

    Parameters
    ----------
    path : str or Path
        TOML file with ``[source]``, ``[constants]``, ``[actuators]`` and
        ``[derivatives.<axis>]`` tables; every key is required and no other is allowed.
    water_density : float
        rho, kg/m^3, an environment parameter supplied by the scenario config.

    Returns
    -------
    VehicleParams
    """
    file = str(path)
    root = Table(load_toml(path), file)
    src = root.table("source", required=True)
    citation = src.string("citation", required=True)
    name = src.string("name", required=True)
    src.finish()

    c = root.table("constants", required=True)
    pos = dict(gt=0.0)
    length = c.number("length_m", required=True, **pos)
    weight = c.number("weight_N", required=True, **pos)
    buoyancy = c.number("buoyancy_N", required=True, ge=0.0)
    gravity = c.number("gravity_m_s2", required=True, **pos)
    cg = c.numbers("cg_m", required=True, length=3)
    cb = c.numbers("cb_m", required=True, length=3)
    inertia = c.numbers("inertia_kg_m2", required=True, length=3)
    if min(inertia) <= 0:
        raise c.error("inertia_kg_m2", "moments of inertia must be > 0")
    poi = c.numbers("products_of_inertia_kg_m2", required=True, length=3)
    _check_inertia(c, inertia, poi)
    cdy = c.number("crossflow_drag_y", required=True, ge=0.0)
    cdz = c.number("crossflow_drag_z", required=True, ge=0.0)
    hh = c.number("section_height_m", required=True, ge=0.0)
    bb = c.number("section_width_m", required=True, ge=0.0)
    stations = c.integer("crossflow_stations", required=True, ge=2, le=1001)
    cd0 = c.number("hull_drag_coefficient", required=True, ge=0.0)
    c.finish()

    a = root.table("actuators", required=True)
    fin_deg = a.number("fin_limit_deg", required=True, gt=0.0, le=90.0)
    rpm = a.number("propeller_limit_rpm", required=True, gt=0.0)
    tau = a.number("time_constant_s", required=True, ge=0.0)
    if not a.has("fin_rate_limit_deg_s"):
        # A file written by an earlier ``auvcli init`` lacks the key: say what it is and a typical value.
        raise a.error("fin_rate_limit_deg_s", "missing required key (the fin rate limit, deg/s, a number > 0; "
                                              "new in this version: the NPS AUV II file uses 30.0)")
    fin_rate = a.number("fin_rate_limit_deg_s", required=True, gt=0.0)
    a.finish()

    dt = root.table("derivatives", required=True)
    derivs: dict[str, float] = {}
    for group, names in DERIVATIVE_GROUPS.items():
        g = dt.table(group, required=True)
        for n in names:
            derivs[n] = g.number(n, required=True)
        g.finish()
    dt.finish()
    root.finish()
    if not (math.isfinite(water_density) and water_density > 0):
        raise ConfigError(None, "water_density_kg_m3", f"value {water_density} must be > 0")
    params = VehicleParams(
        name=name, length=length, weight=weight, buoyancy=buoyancy, gravity=gravity,
        cg=cg, cb=cb, inertia=inertia, products_of_inertia=poi, crossflow_drag_y=cdy,
        crossflow_drag_z=cdz, section_height=hh, section_width=bb, crossflow_stations=stations,
        hull_drag_coefficient=cd0, fin_limit=math.radians(fin_deg),
        propeller_limit=rpm * 2.0 * math.pi / 60.0, actuator_time_constant=tau,
        fin_rate_limit=math.radians(fin_rate),
        water_density=water_density, derivatives=derivs, source=citation,
    )
    _check_mass_matrix(params, file)
    return params


#: Diagonal of the mass matrix: the axis, its added-mass derivative and the table it is in.
_DIAGONAL = (("surge", "Xudot", "m"), ("sway", "Yvdot", "m"), ("heave", "Zwdot", "m"),
             ("roll", "Kpdot", "Ix"), ("pitch", "Mqdot", "Iy"), ("yaw", "Nrdot", "Iz"))


def _check_mass_matrix(params: VehicleParams, file: str) -> None:
    """Refuse a vehicle whose mass matrix M = M_RB + M_A is not positive definite.

    The kinetic energy 1/2 nu^T M nu of every motion must be positive (Fossen 2021, sec. 6.3:
    M = M^T > 0 for a body in an ideal fluid), i.e. every eigenvalue of M's symmetric part; an
    added-mass derivative of the wrong sign or scale (e.g. Xudot = +7.6 with m - X_udot < 0)
    otherwise gives a model that accelerates against its force and trims, linearises and flies
    without complaint.
    """
    import numpy as np

    from auvcli.vehicle.dynamics import mass_matrices

    M = np.add(*mass_matrices(params))  # M of the compiled model (the check compiles no model)
    least = float(np.linalg.eigvalsh(0.5 * (M + M.T)).min())
    if least > 0 and np.isfinite(M).all():
        return
    bad = [(axis, name, f"{axis} {inertia} - {name} = {M[i, i]:.4g}")
           for i, (axis, name, inertia) in enumerate(_DIAGONAL) if not M[i, i] > 0]
    key = f"derivatives.{bad[0][0]}.{bad[0][1]}" if bad else "derivatives"
    terms = "".join(f"; {b[2]}" for b in bad)
    raise ConfigError(file, key, "the mass matrix M_RB + M_A is not positive definite (least eigenvalue of its "
                                 f"symmetric part {least:.4g}{terms}), so the "
                                 "kinetic energy of some motion would be negative: check the sign and scaling of "
                                 "the added-mass derivatives (X_udot ... N_rdot, normally < 0)")


