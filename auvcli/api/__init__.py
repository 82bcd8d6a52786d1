"""The Python API: the pipeline's stages as plain functions (what the CLI commands call).

Each function takes plain arguments — speeds in m/s, a config (a path, a loaded
:class:`~auvcli.config.scenario.Config`, or ``None`` for the usual resolution: ``auvcli.toml``
in the working folder, else the shipped paper config) and optional overrides — and returns the
library's own result object. Every tabular result has ``to_pandas()``; linear models give a
python-control ``StateSpace`` through :meth:`~auvcli.linearize.LinearModel.to_ss`. Nothing here
computes anything the CLI does not: both call the same study functions.

>>> import auvcli
>>> tp = auvcli.trim([0.75, 1.5])                  # doctest: +SKIP
>>> lin = auvcli.linearize(1.5)                    # yaw plane (v, r, psi; rudder)
>>> lin.to_ss()                                    # python-control StateSpace
>>> law = auvcli.design([0.75, 1.5]).to_pandas()   # K, S, gain, eq. 22 per speed
>>> sim = auvcli.simulate(1.5, switching=["tanh", "sign"])
>>> sim.trace_frame(0)                             # time series of run 0
>>> fr = auvcli.follow(seeds=[0, 1])               # the shipped mission, two current seeds
>>> ap = auvcli.autopilot("configs/autopilot.toml").checks.all_passed

The studies (sweep, Monte Carlo, follow, autopilot, design study, paper report) are in
:mod:`auvcli.api.studies`; :mod:`auvcli` exposes both.

Arguments are checked as the CLI checks its options (the same functions and messages, named
without ``--``): a value that is not allowed raises :class:`~auvcli.errors.UsageError` before
any work.
"""

from __future__ import annotations

import os
from collections.abc import Sequence
from typing import TYPE_CHECKING, Any

import numpy as np

from auvcli.config.scenario import Config
from auvcli.config.scenario import load_config as _load_config

if TYPE_CHECKING:  # pragma: no cover
    from auvcli.control.design_stage import DesignResult
    from auvcli.linearize import LinearModel
    from auvcli.simulate.result import SimResult
    from auvcli.trim import TrimPoint
    from auvcli.vehicle.params import VehicleParams

__all__ = ["load_config", "load_vehicle", "trim", "linearize", "design", "simulate", "METHODS", "PLANES", "SWITCHING"]

#: Linearisation methods of :func:`linearize`.
METHODS: tuple[str, ...] = ("numeric", "analytic")
#: Planes of :func:`linearize` (``full``: all 12 states and 3 inputs; numeric only).
PLANES: tuple[str, ...] = ("yaw", "dive", "dive-reduced", "full")
#: Switching functions of the sliding-mode law.
SWITCHING: tuple[str, ...] = ("tanh", "sign")


def load_config(config: str | os.PathLike[str] | Config | None = None, *, vehicle: str | None = None) -> Config:
    """Load and validate a scenario config.

    Parameters
    ----------
    config : path, Config or None
        A TOML file; a :class:`Config` is returned as it is; ``None``: ``auvcli.toml`` in the
        current working folder if there is one, else the shipped paper config (the CLI's rule).
    vehicle : str, optional
        A registered model (``"remus100"``) or a vehicle file, replacing the config's ``[vehicle]`` as
        ``--vehicle`` does (another model swims in its own default water).

    Returns
    -------
    Config
        ``config.path`` is the file used, ``config.origin`` how it was chosen.

    Raises
    ------
    auvcli.errors.ConfigError
        Syntax, unknown key, bad type or range (naming the file and key).
    """
    cfg = config if isinstance(config, Config) else _load_config(config)
    return cfg.with_vehicle(vehicle)


def load_vehicle(config: str | os.PathLike[str] | Config | None = None, *, vehicle: str | None = None) -> VehicleParams:
    """The vehicle of a config (``[vehicle] file`` and water density), validated.

    Parameters
    ----------
    config : path, Config or None
        See :func:`load_config`.
    vehicle : str, optional
        A registered model (``"remus100"``) or a vehicle file, replacing the config's ``[vehicle]`` as
        ``--vehicle`` does (another model swims in its own default water).

    Returns
    -------
    VehicleParams
    """
    return load_config(config, vehicle=vehicle).vehicle.load()


def _speeds(speeds: float | Sequence[float] | np.ndarray, name: str = "speeds") -> np.ndarray:
    from auvcli.errors import UsageError
    from auvcli.guards import check_speed

    try:
        if speeds is None or isinstance(speeds, (bool, str)):
            raise TypeError(type(speeds).__name__)
        sp = np.atleast_1d(np.asarray(speeds, dtype=float))
    except (TypeError, ValueError):
        raise UsageError(f"{name}: value {speeds!r} not allowed: need a number or a sequence of numbers > 0 "
                         "(m/s)") from None
    if sp.ndim != 1 or sp.size == 0:
        raise UsageError(f"{name}: value {speeds!r} not allowed: need a number or a non-empty sequence of "
                         "numbers > 0 (m/s)")
    if not np.all(np.isfinite(sp)):  # e.g. [1.0, None]: name the value as given, not the nan it became
        raise UsageError(f"{name}: value {speeds!r} not allowed: need finite numbers > 0 (m/s)")
    for v in sp.tolist():
        check_speed(v, name)
    return sp


def trim(speeds: float | Sequence[float] | np.ndarray, config: str | os.PathLike[str] | Config | None = None,
         *, require_feasible: bool = True, vehicle: str | None = None) -> TrimPoint:
    """Straight, level-flight trim at each speed (paper eq. 6).

    Parameters
    ----------
    speeds : float or sequence of float
        Surge speeds u0, m/s (> 0).
    config : path, Config or None
        See :func:`load_config`.
    vehicle : str, optional
        A registered model (``"remus100"``) or a vehicle file, replacing the config's ``[vehicle]`` as
        ``--vehicle`` does (another model swims in its own default water).
    require_feasible : bool
        Raise :class:`~auvcli.errors.InfeasibleError` when a speed needs more than the actuator
        limits (else the row is marked infeasible with its reason).

    Returns
    -------
    TrimPoint
        ``to_pandas()``: one row per speed (rudder, stern plane, propeller rpm, pitch, residual).
    """
    from auvcli.trim import trim as _trim

    return _trim(load_vehicle(config, vehicle=vehicle), _speeds(speeds), require_feasible=require_feasible)


def linearize(speeds: float | Sequence[float] | np.ndarray, config: str | os.PathLike[str] | Config | None = None,
              *, method: str = "numeric", plane: str = "yaw", vehicle: str | None = None) -> LinearModel:
    """The linear model at the straight, level trim of each speed (paper eqs. 7-10).

    Parameters
    ----------
    speeds : float or sequence of float
        Trim speeds, m/s.
    config : path, Config or None
        See :func:`load_config`.
    vehicle : str, optional
        A registered model (``"remus100"``) or a vehicle file, replacing the config's ``[vehicle]`` as
        ``--vehicle`` does (another model swims in its own default water).
    method : {"numeric", "analytic"}
        ``numeric``: central differences of the full 6-DOF model (linmod; eq. 10);
        ``analytic``: the paper's closed-form derivative model (eqs. 7-9; not for ``full``).
    plane : {"yaw", "dive", "dive-reduced", "full"}
        ``yaw`` (v, r, psi; rudder), ``dive`` (w, q, theta, z; stern plane), ``dive-reduced``
        (q, theta, z) or ``full`` (12 states, 3 inputs).

    Returns
    -------
    LinearModel
        Batch over speeds; ``to_ss(i)`` gives a python-control ``StateSpace``, ``to_pandas()``
        the entries of A and B in long form.
    """
    from auvcli.errors import UsageError
    from auvcli.guards import check_choice
    from auvcli.linearize import analytic_yaw, numeric
    from auvcli.linearize.dive import analytic_dive, analytic_dive_reduced
    from auvcli.trim import trim as _trim

    check_choice(method, "method", METHODS)
    check_choice(plane, "plane", PLANES)
    params = load_vehicle(config, vehicle=vehicle)
    sp = _speeds(speeds)
    if method == "analytic":
        if plane == "full":
            raise UsageError("plane 'full' needs method 'numeric' (the analytic models are yaw, dive, dive-reduced)")
        return {"yaw": analytic_yaw, "dive": analytic_dive, "dive-reduced": analytic_dive_reduced}[plane](params, sp)
    lm = numeric(params, _trim(params, sp))
    return {"yaw": lm.yaw, "dive": lm.dive, "dive-reduced": lm.dive_reduced, "full": lambda: lm}[plane]()


def _design_spec(cfg: Config, eta: float | None, phi: float | None, poles: Sequence[float] | None,
                 model: str | None) -> Any:
    from auvcli.config.sections.design import design_spec, model_source

    return design_spec(cfg).replace(eta=eta, phi=phi, poles=poles,
                                    model=None if model is None else model_source(model))


def design(speeds: float | Sequence[float] | np.ndarray, config: str | os.PathLike[str] | Config | None = None,
           *, eta: float | None = None, phi: float | None = None, poles: Sequence[float] | None = None,
           model: str | None = None, vehicle: str | None = None) -> DesignResult:
    """The sliding-mode yaw law at each speed (paper eqs. 16-29), from the config's ``[design]``.

    Parameters
    ----------
    speeds : float or sequence of float
        Design speeds, m/s.
    config : path, Config or None
        See :func:`load_config`.
    vehicle : str, optional
        A registered model (``"remus100"``) or a vehicle file, replacing the config's ``[vehicle]`` as
        ``--vehicle`` does (another model swims in its own default water).
    eta : float, optional
        Reaching-law gain (constant at every speed); default: the ``[design]`` eta rule.
    phi : float, optional
        Boundary-layer thickness of tanh(sigma/phi); default ``[design] phi``.
    poles : sequence of float, optional
        Closed-loop poles of A - bK (one at 0), 1/s; default ``[design] poles``.
    model : {"numeric", "analytic", "printed-eq10"}, optional
        Design model; default ``[design] model``.

    Returns
    -------
    DesignResult
        ``.law`` (K, S, S'b, switching gain per speed), ``.linear`` (the model designed on),
        ``to_pandas()``: one row per speed.
    """
    from auvcli.control.design_stage import design_at_speeds

    cfg = load_config(config, vehicle=vehicle)
    spec = _design_spec(cfg, eta, phi, poles, model)
    params = cfg.vehicle.load()  # printed-eq10 checks it is the paper's vehicle
    return design_at_speeds(params, _speeds(speeds), spec)


def simulate(speeds: float | Sequence[float] | np.ndarray, config: str | os.PathLike[str] | Config | None = None,
             *, switching: str | Sequence[str] | None = None, plant: str = "nonlinear", trace: bool = True,
             eta: float | None = None, phi: float | None = None, poles: Sequence[float] | None = None,
             model: str | None = None, laws: str | object | None = None, vehicle: str | None = None) -> SimResult:
    """Design, then fly the config's ``[simulation]`` manoeuvre in closed loop (paper Figs. 4-5).

    One run per element of ``speeds`` x ``switching`` (broadcast: a single speed with two
    switching functions gives two runs), all integrated together as one batch.

    Parameters
    ----------
    speeds : float or sequence of float
        Trim speeds, m/s.
    config : path, Config or None
        See :func:`load_config`.
    vehicle : str, optional
        A registered model (``"remus100"``) or a vehicle file, replacing the config's ``[vehicle]`` as
        ``--vehicle`` does (another model swims in its own default water).
    switching : str or sequence of str, optional
        ``tanh`` or ``sign`` per run (a single value applies to every speed); default the
        ``[simulation] switching`` of the config.
    plant : {"nonlinear", "linear"}
        The 6-DOF model or the law's yaw-plane model.
    trace : bool
        Keep the time series (:meth:`~auvcli.simulate.result.SimResult.trace_frame`).
    eta : float, optional
        Design override, see :func:`design`.
    phi : float, optional
        Design override, see :func:`design`.
    poles : sequence of float, optional
        Design override, see :func:`design`.
    model : str, optional
        Design override, see :func:`design`.
    laws : str, class or function, optional
        ``"smc"`` (the designed law, as the default) or your own rudder law: ``FILE.py:Name``, ``module:Name``
        or the class or function itself (:mod:`auvcli.control.user_laws`), flown instead of the designed one
        (``law_backend`` of the result: the loop that flew it).

    Returns
    -------
    SimResult
        ``to_pandas()``: metrics per run; ``trace_frame(i)``: time series of run ``i``.
    """
    from auvcli.errors import UsageError
    from auvcli.guards import check_choice
    from auvcli.simulate.pipeline import run_design_and_simulate

    cfg = load_config(config, vehicle=vehicle)
    sim = cfg.section("simulation")
    sp = _speeds(speeds)
    sw = [sim.switching] if switching is None else ([switching] if isinstance(switching, str) else list(switching))
    for s in sw:
        check_choice(s, "switching", SWITCHING)
    if len(sp) == 1 and len(sw) > 1:
        sp = np.repeat(sp, len(sw))
    elif len(sw) == 1:
        sw = sw * len(sp)
    elif len(sw) != len(sp):
        raise UsageError(f"switching: {len(sw)} values for {len(sp)} speeds (give one, or one per speed)")
    check_choice(plant, "plant", ("nonlinear", "linear"))
    spec = _design_spec(cfg, eta, phi, poles, model)
    user = None
    if laws is not None and not (isinstance(laws, str) and laws.strip() == "smc"):  # smc: the designed law
        from auvcli.control.user_laws import load

        user = load(laws.strip() if isinstance(laws, str) else laws)
    res, _ = run_design_and_simulate(cfg.vehicle.load(), spec, sim, list(sp), sw, plant=plant, trace=trace,
                                     user_law=user)
    return res
