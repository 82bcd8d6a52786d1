"""The Python API of the studies: sweep, Monte Carlo, follow, autopilot, design study and the paper report.

The same functions the CLI commands call, with the conventions of :mod:`auvcli.api` (a config
path, a loaded :class:`~auvcli.config.scenario.Config` or ``None``; arguments checked as the CLI
checks its options; result objects with ``to_pandas()``).
"""

from __future__ import annotations

import dataclasses
import os
from collections.abc import Sequence
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from auvcli.api import SWITCHING, _speeds, load_config
from auvcli.config.scenario import Config

if TYPE_CHECKING:  # pragma: no cover
    from auvcli.autopilot.montecarlo import CoupledMonteCarloResult
    from auvcli.autopilot.study import AutopilotResult
    from auvcli.mission.result import FollowResult
    from auvcli.mission.spec import MissionSpec
    from auvcli.montecarlo.run import MonteCarloResult
    from auvcli.paper.study import PaperReport
    from auvcli.study.result import StudyResult
    from auvcli.sweep.run import SweepResult

__all__ = ["sweep", "montecarlo", "follow", "autopilot", "study", "reproduce_paper"]


def sweep(speeds: str | Sequence[float] | np.ndarray | None = None,
          config: str | os.PathLike[str] | Config | None = None, *, vehicle: str | None = None) -> SweepResult:
    """Trim, models, design and closed-loop metrics across a grid of speeds (``auvcli sweep``).

    Parameters
    ----------
    speeds : str, sequence of float or None
        ``"START:STOP[:STEP]"`` or ``"a,b,c"`` (m/s), or the speeds themselves; default the
        config's ``[sweep] speeds``.
    config : path, Config or None
        See :func:`load_config`.
    vehicle : str, optional
        A registered model (``"remus100"``) or a vehicle file, replacing the config's ``[vehicle]`` as
        ``--vehicle`` does (another model swims in its own default water).

    Returns
    -------
    SweepResult
        ``to_pandas()``: one row per speed (the CLI's ``sweep.csv``).
    """
    from auvcli.config.sections.design import design_spec
    from auvcli.speedgrid import parse_speed_grid
    from auvcli.sweep.run import run_sweep
    from auvcli.sweep.validate import check_sweep
    from auvcli.vehicle.models import compile_model

    cfg = load_config(config, vehicle=vehicle)
    sec = cfg.section("sweep")
    name, file = "speeds", None
    if speeds is None:
        name, file = "sweep.speeds", str(cfg.path)
        grid = parse_speed_grid(sec.speeds, name=name, file=file)
    elif isinstance(speeds, str):
        grid = parse_speed_grid(speeds, name=name)
    else:
        grid = _speeds(speeds)
    params = cfg.vehicle.load()
    model = compile_model(params)
    spec = design_spec(cfg, command="sweep")
    check_sweep(spec, sec.schedule, grid, params, model, name=name, file=file,
                config_file=None if cfg.path is None else str(cfg.path))
    return run_sweep(params, grid, spec, cfg.section("simulation"), sec, model=model)


def montecarlo(config: str | os.PathLike[str] | Config | None = None, *, samples: int | None = None,
               seed: int | None = None, speed: float | None = None, switching: str | None = None,
               threads: int | None = 1, autopilot: str = "yaw", ideal_sensors: bool = False,
               laws: str | Sequence[str] | None = None, vehicle: str | None = None,
               ) -> MonteCarloResult | CoupledMonteCarloResult:
    """Robustness over random vehicles, currents and initial headings (``auvcli montecarlo``).

    Every sample flies the ``[simulation]`` manoeuvre with each law (sign, tanh, a linear
    baseline), designed on the nominal model. The arguments are checked as the CLI's options
    are (the same checks and messages, named without ``--``).

    Parameters
    ----------
    config : path, Config or None
        See :func:`load_config`.
    vehicle : str, optional
        A registered model (``"remus100"``) or a vehicle file, replacing the config's ``[vehicle]`` as
        ``--vehicle`` does (another model swims in its own default water).
    samples : int, optional
        Number of samples, 1 .. 1000000 (default ``[montecarlo] samples``).
    seed : int, optional
        Random seed, 0 .. 2**63 - 1 (default ``[montecarlo] seed``); same seed, same numbers.
    speed : float, optional
        Design and trim speed, m/s (default ``[montecarlo] speed_mps``).
    switching : {"tanh", "sign"}, optional
        ``yaw``: the law whose worst samples are listed (default the config's).
    threads : int or None
        Threads of the compiled plant kernel, both autopilots (the numbers do not depend on it; None:
        numba's default).
    autopilot : {"yaw", "coupled"}
        ``yaw``: the yaw law alone on the ``[simulation]`` manoeuvre; ``coupled``: the yaw and
        depth laws together on the ``[autopilot]`` combined manoeuvre (``--autopilot coupled``).
    ideal_sensors : bool
        ``coupled`` only: fly on the true state and current (default: the config's ``[sensors]``).
    laws : str or sequence of str, optional
        Your own laws, as ``montecarlo --laws``: ``"FILE.py:Name"`` / ``"module:Name"`` (a comma list or a
        sequence), flown after the shipped ones on the same samples (``yaw``: yaw-plane laws; ``coupled``:
        its plane, the configured law on the other; beside the users' laws ``[autopilot] switching`` names).

    Returns
    -------
    MonteCarloResult or CoupledMonteCarloResult
        ``to_pandas()``: one row per (sample, law); ``summary()``: success rates and medians.

    Raises
    ------
    auvcli.errors.UsageError
        An argument that is not allowed (e.g. ``samples=0``, ``samples=2.5``, ``seed=-1``,
        ``switching="bogus"``, ``ideal_sensors=True`` with ``autopilot="yaw"``, ``switching`` with
        ``autopilot="coupled"``, a shipped name or a depth law in ``laws`` of the yaw study), before any work.
    """
    from auvcli.config.sections.design import design_spec
    from auvcli.guards import check_choice, check_speed
    from auvcli.montecarlo.chunks import run_montecarlo_chunked
    from auvcli.montecarlo.spec import check_mode, check_overrides

    changes: dict[str, Any] = check_overrides(samples=samples, seed=seed)
    if speed is not None:
        changes["speed"] = check_speed(speed, "speed")
    if switching is not None:
        changes["switching"] = check_choice(switching, "switching", SWITCHING)
    check_choice(autopilot, "autopilot", ("yaw", "coupled"))
    check_mode(autopilot, switching=switching, ideal_sensors=ideal_sensors)
    from auvcli.montecarlo.users import montecarlo_users
    from auvcli.vehicle.plant import numba_threads

    with numba_threads(threads):  # threads checked before any work
        pass
    users = montecarlo_users(laws, autopilot, "laws")
    cfg = load_config(config, vehicle=vehicle)
    spec = dataclasses.replace(cfg.section("montecarlo"), **changes)
    if autopilot == "coupled":
        from auvcli.autopilot.montecarlo import run_coupled_montecarlo, with_user_laws
        from auvcli.config.sections.dive import dive_design_spec
        from auvcli.config.sections.sensors import autopilot_with_sensors

        man = dataclasses.replace(autopilot_with_sensors(cfg, ideal_sensors),
                                  law_tuning=cfg.section("design").tuning)  # ismc / sta
        man, users = with_user_laws(man, None if cfg.path is None else str(cfg.path), users)
        return run_coupled_montecarlo(cfg.vehicle.load(), design_spec(cfg, command="montecarlo"),
                                      lambda u: dive_design_spec(cfg, u),
                                      spec, man, users=users, threads=threads)
    return run_montecarlo_chunked(cfg.vehicle.load(), design_spec(cfg, command="montecarlo"), spec,
                                  cfg.section("simulation"), threads=threads, users=users)


def follow(mission: str | os.PathLike[str] | MissionSpec | None = None,
           config: str | os.PathLike[str] | Config | None = None, *,
           seeds: int | Sequence[int] | str | None = None, guidance: str | None = None,
           laws: str | Sequence[str] = ("smc", "pid"), ideal_sensors: bool = False,
           vehicle: str | None = None) -> FollowResult:
    """Fly a 3-D waypoint mission with LOS/ALOS guidance, the sliding-mode and PID autopilots (``auvcli follow``).

    Parameters
    ----------
    mission : path, MissionSpec or None
        A mission file (TOML with ``[mission]``), an already read mission, or ``None``: the CLI's
        rule (the config's ``[mission]``, else ``missions/example.toml`` next to the config, else
        the shipped ``configs/missions/example.toml``).
    config : path, Config or None
        The vehicle's config, see :func:`load_config`.
    vehicle : str, optional
        A registered model (``"remus100"``) or a vehicle file, replacing the config's ``[vehicle]`` as
        ``--vehicle`` does (another model swims in its own default water).
    seeds : int, sequence of int or str, optional
        Current seeds flown in one batch (1 to 64 seeds, each >= 0); default the mission's. A
        string is read as ``follow --seeds`` reads it: ``"0:4"`` (0, 1, 2, 3; 4 excluded) or ``"1,5,9"``.
    guidance : {"los", "alos", "both"}, optional
        Default the mission's.
    laws : str or sequence of str
        Autopilots, of ``smc``, ``ismc``, ``sta``, ``pid`` (:mod:`auvcli.control.laws`), or ``"all"``.
    ideal_sensors : bool
        Fly on the true state and current (``--ideal-sensors``; default: the config's ``[sensors]``).

    Returns
    -------
    FollowResult
        ``to_pandas()``: the metrics per run (the report's ``metrics.csv``); ``record()``: the
        JSON the CLI prints with ``--json``.
    """
    import numbers

    from auvcli.config.sections.mission import resolve_mission
    from auvcli.errors import UsageError
    from auvcli.guards import check_choice, check_int
    from auvcli.mission.run import LAWS, run_follow
    from auvcli.mission.spec import MAX_SEEDS, MissionSpec, check_laws, mission_batch, parse_seeds

    law_list = check_laws(laws, LAWS, "laws")
    if guidance is not None:
        check_choice(guidance, "guidance", ("los", "alos", "both"))
    seed_list = None
    if isinstance(seeds, str):  # the CLI's forms, "A:B" (B excluded) or "a,b,c", by the CLI's parser
        seed_list = parse_seeds(seeds, "seeds")
    elif seeds is not None:
        many = not isinstance(seeds, numbers.Integral)
        if many and (not hasattr(seeds, "__len__") or not 1 <= len(seeds) <= MAX_SEEDS):
            raise UsageError(f"seeds: value {seeds!r} not allowed: 1 to {MAX_SEEDS} seeds, each >= 0")
        seed_list = [check_int(s, "seeds", 0, 2**63 - 1, hi_text="2**63 - 1") for s in (seeds if many else [seeds])]
    cfg = load_config(config, vehicle=vehicle)
    spec = mission if isinstance(mission, MissionSpec) else resolve_mission(cfg, mission)[0]
    kinds = [spec.guidance.kind] if guidance is None else (["alos", "los"] if guidance == "both" else [guidance])
    missions = mission_batch(spec, kinds, [spec.current.seed] if seed_list is None else seed_list)
    return run_follow(cfg.vehicle.load(), missions, laws=law_list,
                      sensors=None if ideal_sensors else cfg.section("sensors"))


def autopilot(config: str | os.PathLike[str] | Config | None = None, *, ideal_sensors: bool = False,
              vehicle: str | None = None) -> AutopilotResult:
    """The coupled yaw + depth autopilot study (``auvcli autopilot``) of the config's ``[autopilot]``.

    Designs the yaw ([design]) and depth ([design.dive]) laws at ``speeds_mps``, flies every
    (speed, switching, variant) manoeuvre on the 6-DOF model, repeats the depth design over
    ``feasibility_speeds_mps`` and evaluates the acceptance checks. A failed check is reported
    in ``result.checks`` (the CLI exits 1 for it); nothing is raised.

    Parameters
    ----------
    config : path, Config or None
        See :func:`load_config`.
    vehicle : str, optional
        A registered model (``"remus100"``) or a vehicle file, replacing the config's ``[vehicle]`` as
        ``--vehicle`` does (another model swims in its own default water).
    ideal_sensors : bool
        Fly on the true state and current (``--ideal-sensors``; default: the config's ``[sensors]``).

    Returns
    -------
    AutopilotResult
        ``design``, ``study`` (``to_pandas()``: one row per run), ``feasibility``, ``checks``
        (``checks.all_passed``); ``summary()``: the CLI's ``--json``.
    """
    from auvcli.autopilot.checks import study_checks
    from auvcli.autopilot.study import AutopilotResult, design_autopilot, feasible_speeds, run_study
    from auvcli.config.sections.design import design_spec
    from auvcli.config.sections.dive import dive_design_spec
    from auvcli.config.sections.sensors import autopilot_with_sensors

    cfg = load_config(config, vehicle=vehicle)
    spec = dataclasses.replace(autopilot_with_sensors(cfg, ideal_sensors),
                               law_tuning=cfg.section("design").tuning)  # ismc / sta entries of switching
    params = cfg.vehicle.load()
    yaw_spec = design_spec(cfg, command="autopilot")

    def dive_at(u: float) -> Any:
        return dive_design_spec(cfg, u)

    design = design_autopilot(params, spec.speeds, yaw_spec, dive_at)
    flown = run_study(params, design, spec)
    feas = feasible_speeds(params, spec.feasibility_speeds, yaw_spec, dive_at, spec)
    return AutopilotResult(design, flown, feas, study_checks(flown))


def study(config: str | os.PathLike[str] | Config | None = None, *, vehicle: str | None = None) -> StudyResult:
    """A grid or random search over design inputs with its Pareto front (``auvcli study``), from ``[study]``.

    Every point (poles, eta, phi, speed) is designed and flies the ``[simulation]`` manoeuvre
    and ``mc_samples`` Monte Carlo samples (``[montecarlo]``).

    Parameters
    ----------
    config : path, Config or None
        See :func:`load_config` (the shipped ``configs/study.toml`` or the one ``auvcli init``
        writes has a ``[study]``; a config without one, such as the paper config, is refused
        with :class:`auvcli.errors.ConfigError`).
    vehicle : str, optional
        A registered model (``"remus100"``) or a vehicle file, replacing the config's ``[vehicle]`` as
        ``--vehicle`` does (another model swims in its own default water).

    Returns
    -------
    StudyResult
        ``to_pandas()``: one row per point (``study.csv``); ``front()``: the Pareto front
        (``pareto.csv``); ``summary()``: counts and the front (``study.json``).
    """
    from auvcli.config.sections.design import design_spec
    from auvcli.config.sections.study import study_section
    from auvcli.study.run import run_study

    cfg = load_config(config, vehicle=vehicle)
    sec = cfg.section("design")  # its law (smc: the paper's) flies every point
    return run_study(cfg.vehicle.load(), study_section(cfg), design_spec(cfg), cfg.section("simulation"),
                     cfg.section("montecarlo"), law=sec.law, tuning=sec.tuning)


def reproduce_paper(config: str | os.PathLike[str] | Config | None = None, *, simulate: bool = True,
                    out: str | os.PathLike[str] | None = None, force: bool = False) -> PaperReport:
    """Every table and figure of the paper, regenerated and checked (``auvcli reproduce-paper``).

    Parameters
    ----------
    config : path, Config or None
        See :func:`load_config`.
    simulate : bool
        Run the closed-loop runs of Figs. 4-5 (and eq. 22 on the model); ``False`` is faster.
    out : path, optional
        Also write the report folder there (index.html, checks.json, figures ...).
    force : bool
        Replace an ``out`` folder auvcli did not write.

    Returns
    -------
    PaperReport
        ``checks`` (each with ``record()``), ``findings``, ``counts``; ``to_pandas()``: one row
        per check.
    """
    from auvcli.config.sections.design import design_spec
    from auvcli.paper.study import run_paper_study

    cfg = load_config(config)
    command = "auvcli.reproduce_paper (Python API)"
    if out is not None:  # a bad out is refused before the study, as the CLI does
        from auvcli.output.folder import OutputDir

        OutputDir(out, force=force, command=command, option="out").precheck()
    report = run_paper_study(cfg.vehicle.load(), design_spec(cfg), cfg.section("simulation"), simulate=simulate,
                             tuning=cfg.section("design").tuning)
    if out is not None:
        from auvcli.report.paper_report import write

        write(report, cfg, Path(out), force=force, command=command, option="out")
    return report
