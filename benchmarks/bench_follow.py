"""Step rate of a path-following mission vs the single-vehicle engine, measured in the same run.

Usage::

    python benchmarks/bench_follow.py [--duration 1500] [--baseline-duration 300] [--repeat 3]
                                      [--mission configs/missions/example.toml] [--out FILE]

Measures, best of ``--repeat`` each (wall clock, after one warm-up of each):

- **follow**: one mission (the shipped example's waypoints, guidance and current, cut to
  ``--duration`` s of mission time) flown by the SMC autopilot on the 6-DOF model: LOS/ALOS
  guidance block, yaw + depth sliding-mode channels, Gauss-Markov current at the RK4 stage
  times, full-rate probe and decimated recorder (:func:`auvcli.mission.run.run_follow`, B = 1);
- **engine**: the yaw autopilot of ``auvcli simulate`` on the same vehicle
  (:func:`auvcli.simulate.pipeline.fly_manoeuvre`, B = 1, the paper's design and manoeuvre), for
  ``--baseline-duration`` s at the same step;

and prints steps per second of both and their ratio (issue 15's target: the mission within 2x
of the engine, i.e. ratio engine / follow <= 2). Not a test: nothing asserts a speed.
"""

from __future__ import annotations

import argparse
import dataclasses
import sys
import time
from pathlib import Path


def _best(fn, repeat: int) -> float:
    best = float("inf")
    for _ in range(repeat):
        t0 = time.perf_counter()
        fn()
        best = min(best, time.perf_counter() - t0)
    return best


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--duration", type=float, default=1500.0)
    ap.add_argument("--baseline-duration", type=float, default=300.0)
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--mission", type=Path, default=None)
    ap.add_argument("--config", type=Path, default=None)
    ap.add_argument("--out", type=Path, default=None)
    a = ap.parse_args(argv)

    from auvcli.benchmark.measure import machine
    from auvcli.config.scenario import load_config
    from auvcli.config.sections.mission import load_mission
    from auvcli.control.design_stage import design_at_speeds
    from auvcli.mission.run import run_follow
    from auvcli.output.atomic import write_text_atomic
    from auvcli.resources import configs_dir
    from auvcli.simulate.pipeline import fly_manoeuvre
    from auvcli.vehicle.dynamics import compile_model

    cfg = load_config(a.config)
    params = cfg.vehicle.load()
    mission = load_mission(a.mission or configs_dir() / "missions" / "example.toml")
    mission = dataclasses.replace(mission, duration_limit=a.duration, transient=min(mission.transient, a.duration / 2))
    dt = mission.autopilot.dt
    n_follow = int(round(a.duration / dt))

    sim = cfg.section("simulation")
    des = design_at_speeds(params, [mission.speed or 1.5], cfg.section("design").spec())
    model = compile_model(params)
    n_engine = int(round(a.baseline_duration / dt))

    def simulate(duration: float) -> None:  # the [simulation] manoeuvre, B = 1, tanh, the one builder
        fly_manoeuvre(params, des.trim, des.law, dataclasses.replace(sim, duration=duration, dt=dt), switching="tanh",
                      model=model)

    def follow():
        run_follow(params, [mission], laws=("smc",))

    def engine():
        simulate(n_engine * dt)

    print("bench_follow: warm-up", file=sys.stderr)
    follow_short = dataclasses.replace(mission, duration_limit=10.0, transient=0.0)
    run_follow(params, [follow_short], laws=("smc",))
    simulate(10 * dt)
    print(f"bench_follow: engine, {n_engine} steps x {a.repeat}", file=sys.stderr)
    t_engine = _best(engine, a.repeat)
    print(f"bench_follow: follow, {n_follow} steps x {a.repeat}", file=sys.stderr)
    t_follow = _best(follow, a.repeat)
    r_engine = n_engine / t_engine
    r_follow = n_follow / t_follow
    ratio = r_engine / r_follow
    m = machine()
    text = (
        "## Path following vs the single-vehicle engine (B = 1, steps per second, best of "
        f"{a.repeat})\n\n"
        "| run | steps | best wall time (s) | steps/s |\n|---|---:|---:|---:|\n"
        f"| engine (`simulate`, yaw SMC, dt {dt:g} s) | {n_engine} | {t_engine:.3f} | {r_engine:.0f} |\n"
        f"| follow ({a.duration:g} s mission, LOS/ALOS + yaw/depth SMC + Gauss-Markov current) | {n_follow} | "
        f"{t_follow:.3f} | {r_follow:.0f} |\n\n"
        f"**ratio engine / follow = {ratio:.2f}** (target <= 2)\n\n"
        f"machine: {m['nproc']} cores, {m['cpu']}, load average {m['load_average']}, python {m['python']}, "
        f"numpy {m['numpy']}, numba {m['numba']}\n")
    sys.stdout.write(text)
    if a.out is not None:
        write_text_atomic(a.out, text)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
