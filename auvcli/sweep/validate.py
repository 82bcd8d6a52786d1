"""Checks of a sweep's inputs that need more than one config section, run BEFORE any work.

The section readers validate each key on its own at load time; what depends on the vehicle
or on another section is checked here, before the output folder is opened and before the
sweep runs, so a bad request fails at once with exit status 2 and a line naming the file and
key (or the option):

- ``design.model = "printed-eq10"`` cannot be swept (the printed eq. 10 holds at 0.75 m/s);
- every grid speed lies in the trim model's range [:data:`auvcli.trim.MIN_SPEED`,
  :data:`auvcli.trim.MAX_SPEED`] m/s (speeds inside it but beyond the propeller limit are
  fine: they stay in the table, flagged);
- the ``[sweep.schedule]`` start, end and fixed-design speeds have a trim within the
  actuator limits (propeller limit) of the vehicle.
"""

from __future__ import annotations

import numpy as np

from auvcli.control.spec import DesignSpec
from auvcli.errors import ConfigError
from auvcli.speedgrid import check_speed_range
from auvcli.trim import MAX_SPEED, MIN_SPEED, TrimPoint, trim
from auvcli.vehicle.dynamics import Model
from auvcli.vehicle.models import compile_model
from auvcli.vehicle.params import VehicleParams

#: ``[sweep.schedule]`` keys whose speeds need a trim within the actuator limits.
SCHEDULE_SPEED_KEYS = (("start_speed_mps", "start_speed"), ("end_speed_mps", "end_speed"),
                       ("fixed_design_speed_mps", "fixed_design_speed"))


def check_grid(design: DesignSpec, speeds: np.ndarray, *, name: str = "--speeds", file: str | None = None,
               config_file: str | None = None) -> None:
    """The design can be swept and every speed is in the trim model's range.

    Parameters
    ----------
    design : DesignSpec
        The design every speed gets (its model source must cover any speed).
    speeds : ndarray (N,)
        The grid, m/s.
    name : str
        Option or config key the grid came from (for the message).
    file : str, optional
        Config file the grid came from (``None`` for a command-line value).
    config_file : str, optional
        Config file of the design (for the message about ``design.model``).

    Raises
    ------
    ConfigError or UsageError
        (exit 2) naming the file/key or option and what is allowed.
    """
    why = design.model.not_sweepable
    if why:
        raise ConfigError(config_file, "design.model",
                          f"value {design.model.name!r} cannot be swept: {why}; use numeric or analytic for a sweep")
    check_speed_range(speeds, MIN_SPEED, MAX_SPEED, name=name, file=file, why="the trim model's range")


def check_schedule(schedule, params: VehicleParams, model: Model | None = None, *,
                   config_file: str | None = None) -> TrimPoint:
    """The ``[sweep.schedule]`` speeds have a trim within the vehicle's actuator limits.

    Returns the trim of the start, end and fixed-design speeds (one batch, in that order), which
    the schedule demonstration flies from (:func:`auvcli.sweep.schedule.fly_schedule`), so it is
    solved once.

    Parameters
    ----------
    schedule : ScheduleManoeuvre
        The ``[sweep.schedule]`` manoeuvre (:class:`auvcli.sweep.spec.ScheduleManoeuvre`).
    params : VehicleParams
    model : Model, optional
        Compiled model of ``params``.
    config_file : str, optional
        Config file (for the message).

    Raises
    ------
    ConfigError
        (exit 2) naming the file, ``sweep.schedule.<key>``, the value and the trim's reason
        (e.g. the propeller would need more than its rpm limit).
    """
    man = schedule
    sp = np.array([getattr(man, attr) for _, attr in SCHEDULE_SPEED_KEYS], float)
    file = config_file
    for (key, _), u in zip(SCHEDULE_SPEED_KEYS, sp, strict=True):
        if not MIN_SPEED <= u <= MAX_SPEED:
            raise ConfigError(file, f"sweep.schedule.{key}", f"value {u:g} m/s not allowed: must lie in the trim "
                                                              f"model's range [{MIN_SPEED:g}, {MAX_SPEED:g}] m/s")
    tp = trim(params, sp, model=model or compile_model(params), require_feasible=False)
    for i, (key, _) in enumerate(SCHEDULE_SPEED_KEYS):
        if not tp.feasible[i]:
            raise ConfigError(file, f"sweep.schedule.{key}",
                              f"value {sp[i]:g} m/s has no trim within the actuator limits: {tp.reason[i]}")
    return tp


def check_sweep(design: DesignSpec, schedule, speeds: np.ndarray, params: VehicleParams,
                model: Model | None = None, *, name: str = "--speeds", file: str | None = None,
                config_file: str | None = None) -> TrimPoint:
    """All checks of this module (:func:`check_grid`, :func:`check_schedule`); cheap (one 3-speed trim).

    Returns the trim of the ``[sweep.schedule]`` speeds (see :func:`check_schedule`).

    Parameters
    ----------
    design : DesignSpec
    schedule : ScheduleManoeuvre
    speeds : ndarray (N,)
    params : VehicleParams
    model : Model, optional
    name, file : str
        Where the grid came from (see :func:`check_grid`).
    config_file : str, optional
        The config file (for messages about its keys).
    """
    check_grid(design, speeds, name=name, file=file, config_file=config_file)
    return check_schedule(schedule, params, model, config_file=config_file)
