"""Vehicle parameters: constants and nondimensional hydrodynamic derivatives.

Read from a TOML data file (``configs/vehicles/nps_auv_ii.toml``) whose keys carry their
units by :func:`auvcli.config.vehicle_file.load_vehicle` (the config layer), and validated
into an immutable :class:`VehicleParams`. Every numeric field may be a
scalar or an array with one leading batch axis (for Monte Carlo over coefficients); use
:meth:`VehicleParams.stack` or :meth:`VehicleParams.replace` to build batches.

Scaling of the nondimensional derivatives (paper eq. 8, Healey & Lienard 1993):
``r2 = rho L^2/2``, ``r3 = rho L^3/2``, ``r4 = rho L^4/2``, ``r5 = rho L^5/2``.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Mapping
from types import MappingProxyType
from typing import Any

import numpy as np

#: Nondimensional derivatives per axis, as named in the vehicle data file.
DERIVATIVE_GROUPS: dict[str, tuple[str, ...]] = {
    "surge": ("Xpp", "Xqq", "Xrr", "Xpr", "Xudot", "Xwq", "Xvp", "Xvr", "Xqds", "Xqdb2",
              "Xrdr", "Xvv", "Xww", "Xvdr", "Xwds", "Xwdb2", "Xdsds", "Xdrdr", "Xqdsn",
              "Xwdsn", "Xdsdsn"),
    "sway": ("Ypdot", "Yrdot", "Ypq", "Yqr", "Yvdot", "Yp", "Yr", "Yvq", "Ywp", "Ywr", "Yv",
             "Yvw", "Ydr"),
    "heave": ("Zqdot", "Zpp", "Zpr", "Zrr", "Zwdot", "Zq", "Zvp", "Zvr", "Zw", "Zvv", "Zds",
              "Zdb2", "Zqn", "Zwn", "Zdsn"),
    "roll": ("Kpdot", "Krdot", "Kpq", "Kqr", "Kvdot", "Kp", "Kr", "Kvq", "Kwp", "Kwr", "Kv",
             "Kvw", "Kdb2", "Kpn", "Kprop"),
    "pitch": ("Mqdot", "Mpp", "Mpr", "Mrr", "Mwdot", "Muq", "Mvp", "Mvr", "Muw", "Mvv", "Mds",
              "Mdb2", "Mqn", "Mwn", "Mdsn"),
    "yaw": ("Npdot", "Nrdot", "Npq", "Nqr", "Nvdot", "Np", "Nr", "Nvq", "Nwp", "Nwr", "Nv",
            "Nvw", "Ndr", "Nprop"),
}
DERIVATIVE_NAMES: tuple[str, ...] = tuple(n for g in DERIVATIVE_GROUPS.values() for n in g)
#: Added-mass derivatives (the ones that enter the mass matrix).
ADDED_MASS_NAMES: tuple[str, ...] = tuple(n for n in DERIVATIVE_NAMES if n.endswith("dot"))
#: The Monte Carlo spread of the NPS AUV II: (quantity, spread group), in the order of the random
#: stream words (:func:`auvcli.montecarlo.sampling.draw`): every derivative by axis, the mass (weight and
#: buoyancy together), the three moments of inertia.
SPREAD: tuple[tuple[str, str], ...] = (
    tuple((n, g) for g, names in DERIVATIVE_GROUPS.items() for n in names)
    + (("mass", "mass"), ("Ix", "inertia"), ("Iy", "inertia"), ("Iz", "inertia")))

Number = float | np.ndarray


@dataclasses.dataclass(frozen=True)
class VehicleParams:
    """Physical parameters of the vehicle and its water (SI units).

    Attributes
    ----------
    name : str
        Vehicle name.
    length : float
        L, m; reference length of the nondimensional derivatives.
    weight, buoyancy : float
        W and B, N.
    gravity : float
        g, m/s^2.
    cg, cb : tuple of 3 floats
        Centre of gravity r_G and of buoyancy r_B in the body frame, m.
    inertia : tuple of 3 floats
        (I_x, I_y, I_z) about the body origin, kg m^2.
    products_of_inertia : tuple of 3 floats
        (I_xy, I_yz, I_xz), kg m^2; the inertia tensor holds their negatives off-diagonal.
    crossflow_drag_y, crossflow_drag_z : float
        C_dy and C_dz, nondimensional.
    section_height, section_width : float
        h(x) and b(x) of the cross-flow strips, m (constant approximation).
    crossflow_stations : int
        Number of strip-theory stations over [-L/2, L/2].
    hull_drag_coefficient : float
        C_d0 of the propulsion model.
    fin_limit : float
        Fin (rudder / plane) deflection limit, rad.
    propeller_limit : float
        Propeller speed limit, rad/s.
    actuator_time_constant : float
        First-order actuator lag, s.
    fin_rate_limit : float
        Fin (rudder / plane) rate limit, rad/s (inf: none).
    water_density : float
        rho, kg/m^3 (1000 reproduces the paper; 1025 is sea water).
    derivatives : Mapping[str, float]
        Nondimensional hydrodynamic derivatives by name (see ``DERIVATIVE_NAMES``).
    source : str
        Citation of the data.
    """

    name: str
    length: Number
    weight: Number
    buoyancy: Number
    gravity: Number
    cg: tuple[Number, Number, Number]
    cb: tuple[Number, Number, Number]
    inertia: tuple[Number, Number, Number]
    products_of_inertia: tuple[Number, Number, Number]
    crossflow_drag_y: Number
    crossflow_drag_z: Number
    section_height: Number
    section_width: Number
    crossflow_stations: int
    hull_drag_coefficient: Number
    fin_limit: float
    propeller_limit: float
    actuator_time_constant: float
    fin_rate_limit: float
    water_density: Number
    derivatives: Mapping[str, Number]
    source: str = ""

    def __post_init__(self) -> None:
        object.__setattr__(self, "derivatives", MappingProxyType(dict(self.derivatives)))
        missing = set(DERIVATIVE_NAMES) - set(self.derivatives)
        extra = set(self.derivatives) - set(DERIVATIVE_NAMES)
        if missing or extra:
            raise ValueError(f"derivatives: missing {sorted(missing)}, unknown {sorted(extra)}")

    @property
    def mass(self) -> Number:
        """m = W / g, kg."""
        return self.weight / self.gravity

    @property
    def fin_time_constant(self) -> float:
        """The fins' first-order lag, s (:attr:`actuator_time_constant`; the name every vehicle model shares)."""
        return self.actuator_time_constant

    @property
    def batch_shape(self) -> tuple[int, ...]:
        """Broadcast shape of all numeric fields (``()`` for a single vehicle)."""
        shapes = [np.shape(v) for v in self._numeric_values()]
        return np.broadcast_shapes(*shapes) if shapes else ()

    def _numeric_values(self) -> list[Any]:
        vals: list[Any] = [self.length, self.weight, self.buoyancy, self.gravity,
                           *self.cg, *self.cb, *self.inertia, *self.products_of_inertia,
                           self.crossflow_drag_y, self.crossflow_drag_z, self.section_height,
                           self.section_width, self.hull_drag_coefficient, self.water_density]
        vals.extend(self.derivatives.values())
        return vals

    def replace(self, **changes: Any) -> VehicleParams:
        """A copy with fields changed; ``derivatives`` may be a partial mapping to update."""
        if "derivatives" in changes:
            d = dict(self.derivatives)
            for k in changes["derivatives"]:
                if k not in d:
                    raise KeyError(f"unknown derivative {k!r}")
            d.update(changes["derivatives"])
            changes["derivatives"] = d
        return dataclasses.replace(self, **changes)

    def spread(self, f: Mapping[str, np.ndarray], n: int) -> VehicleParams:
        """``n`` vehicles around this one: each quantity of :data:`SPREAD` times its factor ``f[name]`` (n,).

        The mass factor scales weight and buoyancy together (the vehicle stays neutrally buoyant).
        """
        derivs = {name: self.derivatives[name] * f[name] for name, g in SPREAD if g not in ("mass", "inertia")}
        return self.broadcast(n).replace(
            derivatives=derivs, weight=self.weight * f["mass"], buoyancy=self.buoyancy * f["mass"],
            inertia=tuple(self.inertia[i] * f[f"I{a}"] for i, a in enumerate("xyz")),
        )

    @staticmethod
    def spread_quantities() -> tuple[tuple[str, str], ...]:
        """(quantity, spread group) of the Monte Carlo spread (:data:`SPREAD`)."""
        return SPREAD

    def without_products_of_inertia(self, which: tuple[str, ...] = ("xy", "yz")) -> VehicleParams:
        """A copy with the named products of inertia (``"xy"``, ``"yz"``, ``"xz"``) set to 0."""
        idx = {"xy": 0, "yz": 1, "xz": 2}
        poi = list(self.products_of_inertia)
        for w in which:
            poi[idx[w]] = 0.0
        return self.replace(products_of_inertia=tuple(poi))

    def map_numeric(self, fn) -> VehicleParams:
        """A copy with ``fn`` applied to every numeric field (scalars and derivatives)."""
        return dataclasses.replace(
            self,
            length=fn(self.length), weight=fn(self.weight), buoyancy=fn(self.buoyancy),
            gravity=fn(self.gravity), cg=tuple(fn(v) for v in self.cg),
            cb=tuple(fn(v) for v in self.cb), inertia=tuple(fn(v) for v in self.inertia),
            products_of_inertia=tuple(fn(v) for v in self.products_of_inertia),
            crossflow_drag_y=fn(self.crossflow_drag_y),
            crossflow_drag_z=fn(self.crossflow_drag_z),
            section_height=fn(self.section_height), section_width=fn(self.section_width),
            hull_drag_coefficient=fn(self.hull_drag_coefficient),
            water_density=fn(self.water_density),
            derivatives={k: fn(v) for k, v in self.derivatives.items()},
        )

    @staticmethod
    def stack(items: list[VehicleParams]) -> VehicleParams:
        """Stack single-vehicle parameter sets into one batched set (leading axis)."""
        if not items:
            raise ValueError("nothing to stack")
        first = items[0]
        for it in items[1:]:
            if (it.crossflow_stations, it.fin_limit, it.propeller_limit) != (
                first.crossflow_stations, first.fin_limit, first.propeller_limit
            ):
                raise ValueError("stations and actuator limits must agree across the batch")
        flat = [_flatten(it) for it in items]
        cols = np.array(flat, dtype=float).T  # (n_fields, B)
        it_cols = iter(cols)
        return first.map_numeric(lambda _v: next(it_cols).copy())

    def broadcast(self, batch: int) -> VehicleParams:
        """A batched copy of a single-vehicle set, repeated ``batch`` times."""
        return self.map_numeric(lambda v: np.full(batch, float(v)) if np.ndim(v) == 0 else v)

    def index(self, i: int) -> VehicleParams:
        """Vehicle ``i`` of a batched parameter set, as a single-vehicle set."""
        return self.map_numeric(lambda v: float(np.asarray(v)[i]) if np.ndim(v) else v)

    def select(self, idx) -> VehicleParams:
        """The vehicles at indices (or boolean mask) ``idx`` of a batched set."""
        return self.map_numeric(lambda v: np.asarray(v)[idx] if np.ndim(v) else v)

    def to_dict(self) -> dict[str, Any]:
        """A JSON-friendly dict of a single-vehicle parameter set (SI units)."""
        d = dataclasses.asdict(self)
        d["derivatives"] = dict(self.derivatives)
        return d


def _flatten(p: VehicleParams) -> list[float]:
    out: list[float] = []
    p.map_numeric(lambda v: out.append(float(v)) or v)
    return out
