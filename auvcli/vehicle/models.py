"""The registry of vehicle models: which equations, compiled rows and linearisations a vehicle has.

Every model shares the state layout of :mod:`auvcli.vehicle.dynamics` (12 states u v w p q r x y z
phi theta psi, SI, NED, zyx Euler), the input layout (rudder rad, stern plane rad, propeller
rad/s) and the input signs (the NPS AUV II's: +rudder turns to port, +stern plane pitches the nose
down; a model whose source differs maps its inputs once, where its equations read them, and says
so in ``input_map``). A model is one :class:`VehicleModel` entry of :data:`MODELS`, named in a scenario config
(``[vehicle] model = "remus100"``), by its vehicle file, or by ``--vehicle NAME|FILE``; the code that
needs the equations asks :func:`for_params` (or :func:`for_model`) for the entry of the parameters
(or compiled model) it holds, so trim, linearisation, design and the loops have no per-vehicle case.

Reading a vehicle file is the config layer's job (:mod:`auvcli.config.vehicles` maps each name to
its loader); this module imports nothing heavy at import time (the entries name their functions as
``"module:attribute"`` strings, imported on first use).
"""

from __future__ import annotations

import dataclasses
import importlib
from typing import TYPE_CHECKING, Any

from auvcli.errors import UsageError

if TYPE_CHECKING:
    import numpy as np


def _attr(ref: str) -> Any:
    module, _, name = ref.partition(":")
    return getattr(importlib.import_module(module), name)


def _type_key(obj: Any) -> str:
    cls = type(obj)
    return f"{cls.__module__}:{cls.__qualname__}"


@dataclasses.dataclass(frozen=True, eq=False)
class CompiledModel:
    """What a compiled model of every registered vehicle holds (each model's class adds its own).

    Attributes
    ----------
    params : Any
        The parameters it was compiled from (the model's ``params_type``).
    M, M_inv, M_A, M_RB : ndarray, shape (*P, 6, 6)
        Mass matrix M_RB + M_A, its inverse (computed once), the added and the rigid-body mass.
    C : ndarray, shape (*P, n_coef)
        The coefficients packed, the columns of its terms' ``COEFS`` (what the equations read).
    """

    params: Any
    M: np.ndarray
    M_inv: np.ndarray
    M_A: np.ndarray
    M_RB: np.ndarray
    C: np.ndarray

    @property
    def batch_shape(self) -> tuple[int, ...]:
        """Parameter batch shape P."""
        return self.M.shape[:-2]


@dataclasses.dataclass(frozen=True)
class VehicleModel:
    """One registered vehicle model.

    Attributes
    ----------
    name : str
        Registry name (``--vehicle NAME``, ``[vehicle] model``).
    title : str
        The vehicle as printed (``"NPS AUV II"``).
    file : str
        Its shipped vehicle file, relative to the configs folder.
    citation : str
        Where the equations and data come from.
    water_density : float
        Default rho, kg/m^3, when the scenario does not set one (the density the data assume).
    params_type, model_type : str
        ``"module:Class"`` of its parameters and of its compiled model.
    compile_ref : str
        ``"module:function"``: parameters -> compiled model (NumPy derivative, mass matrix).
    terms : str
        Module of its term functions (``TERMS``, ``KINEMATICS``, ``derivative`` in the row signature of
        :func:`auvcli.vehicle.dynamics_terms.derivative`): the one source its NumPy derivative runs and
        :func:`auvcli.vehicle.dynamics_numba.rows_of` compiles, as for every model.
    analytic_planes : tuple of str
        Planes with a closed-form linearisation (``linearize --method analytic``); the numeric
        one (``linmod``) exists for every model.
    loop_kernels : tuple of 2 str
        Names of the fused loop's RK4-stage kernels in :mod:`auvcli.simulate.blocks.kernels.plant`: the SoA
        rows across a group (batches of at least :data:`auvcli.simulate.blocks.plant.SOA_MIN_BATCH`) and the
        scalar rows one vehicle at a time (the same bits).
    loop_soa : bool
        Whether the loop runs the SoA kernel at those batches (else the scalar one at every batch): where it
        pays. The NPS AUV II's SoA rows vectorise (~10x per derivative); the REMUS 100's call the C library's
        ``arctan2`` / ``exp`` per vehicle, which stops the vectoriser: +6 % loop vehicle-steps/s for twice
        the first-run compile CPU of a batch command (measured), so it flies its scalar rows.
    input_map : str
        How auvcli's inputs map to the source's (auvcli's convention, every model: +rudder turns to
        port, r_dot < 0; +stern plane pitches the nose down, q_dot < 0).
    """

    name: str
    title: str
    file: str
    citation: str
    water_density: float
    params_type: str
    model_type: str
    compile_ref: str
    terms: str
    analytic_planes: tuple[str, ...]
    loop_kernels: tuple[str, str]
    loop_soa: bool
    input_map: str

    def compile(self, params: Any, **flags: bool) -> Any:
        """The compiled model of ``params`` (``flags``: the model's force-group switches)."""
        return _attr(self.compile_ref)(params, **flags)

    def pack(self, model: Any) -> tuple:
        """The four arrays its compiled rows read (coefficients, stations, M^-1, M_A)."""
        return importlib.import_module("auvcli.vehicle.dynamics_numba").pack(model)

    def rows(self) -> Any:
        """Its compiled rows, scalar and SoA (:func:`auvcli.vehicle.dynamics_numba.rows_of`)."""
        return importlib.import_module("auvcli.vehicle.dynamics_numba").rows_of(self)

    def compiled(self, model: Any, soa: bool = False) -> Any:
        """The numba kernel ``f(x (N, 12), u, current) -> x_dot`` of a compiled model
        (:class:`auvcli.vehicle.dynamics_numba.CompiledDerivative`; ``soa``: by the SoA rows)."""
        return importlib.import_module("auvcli.vehicle.dynamics_numba").CompiledDerivative(model, soa=soa)

    def check_analytic(self, plane: str, what: str = "--method analytic") -> None:
        """Refuse a closed-form linearisation this model does not have (one line starting with ``what``, exit 2)."""
        if plane not in self.analytic_planes:
            raise UsageError(f"{what}: the {self.title} has no closed-form {plane}-plane model (the analytic "
                             f"models are the NPS AUV II's, paper eqs. 7-9): use the numeric one ([design] model = "
                             f"\"numeric\"; design --model numeric, linearize --method numeric)")


#: The registered models; the first is the default.
MODELS: dict[str, VehicleModel] = {
    "nps_auv_ii": VehicleModel(
        name="nps_auv_ii", title="NPS AUV II", file="vehicles/nps_auv_ii.toml",
        citation="Healey & Lienard (1993), IEEE J. Oceanic Eng. 18(3):327-339; MSS npsauv.m",
        water_density=1000.0, params_type="auvcli.vehicle.params:VehicleParams",
        model_type="auvcli.vehicle.dynamics:Model", compile_ref="auvcli.vehicle.dynamics:compile_model",
        terms="auvcli.vehicle.dynamics_terms", analytic_planes=("yaw", "dive", "dive-reduced"),
        loop_kernels=("sixdof_deriv", "rows_deriv"), loop_soa=True,
        input_map="as Healey & Lienard (1993): the convention itself"),
    "remus100": VehicleModel(
        name="remus100", title="REMUS 100", file="vehicles/remus100.toml",
        citation="Fossen (2021), Handbook of Marine Craft Hydrodynamics and Motion Control, 2nd ed., sec. 8.4.2; "
                 "MSS remus100.m; after Prestero (2001)",
        water_density=1026.0, params_type="auvcli.vehicle.remus100:Remus100Params",
        model_type="auvcli.vehicle.remus100:Remus100Model", compile_ref="auvcli.vehicle.remus100:compile_model",
        terms="auvcli.vehicle.remus100_terms", analytic_planes=(),
        loop_kernels=("remus100_soa_deriv", "remus100_deriv"), loop_soa=False,
        input_map="rudder negated (remus100.m: +delta_r turns to starboard); stern plane and propeller as remus100.m"),
}
#: The default model (the paper's vehicle).
DEFAULT = "nps_auv_ii"


def get(name: str) -> VehicleModel:
    """The entry called ``name`` (one-line usage error naming the registered ones otherwise)."""
    try:
        return MODELS[name]
    except KeyError:
        raise UsageError(f"vehicle model {name!r} is not registered: choose one of {', '.join(MODELS)}") from None


def title_of(provenance_config: dict | None) -> str:
    """The vehicle's printed name from a provenance config record: ``vehicle.title`` (its file's ``[source]
    name``), else the title of ``vehicle.model`` (default the NPS AUV II)."""
    v = (provenance_config or {}).get("vehicle") or {}
    if v.get("title"):
        return str(v["title"])
    name = v.get("model") or DEFAULT
    return MODELS[name].title if name in MODELS else str(name)


def _entry(field: str, obj: Any, what: str) -> VehicleModel:
    key = _type_key(obj)
    for m in MODELS.values():
        if getattr(m, field) == key:
            return m
    raise TypeError(f"no registered vehicle model {what} of type {key}")


def for_params(params: Any) -> VehicleModel:
    """The entry whose parameter type ``params`` is."""
    return _entry("params_type", params, "has parameters")


def for_model(model: Any) -> VehicleModel:
    """The entry whose compiled-model type ``model`` is."""
    return _entry("model_type", model, "compiles to")


def compile_model(params: Any, **flags: bool) -> Any:
    """The compiled model of ``params``, by the registered model of their type.

    Parameters
    ----------
    params : VehicleParams or Remus100Params (any registered parameter type)
    **flags : bool
        The model's force-group switches (e.g. ``hydrodynamics`` for the NPS AUV II).
    """
    return for_params(params).compile(params, **flags)
