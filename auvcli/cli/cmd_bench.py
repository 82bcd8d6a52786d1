"""``auvcli bench``: closed-loop 6-DOF RK4 throughput of the batch engine against a per-vehicle loop."""

from __future__ import annotations

from pathlib import Path

import typer

from auvcli.cli.app import ConfigOpt, JsonOpt, VehicleOpt, app, emit_json, get_config
from auvcli.config.sections.design import design_spec
from auvcli.errors import UsageError


def _batches(text: str) -> list[int]:
    items = [x.strip() for x in text.split(",")]
    if not text.strip():
        raise UsageError("--batches: empty: need a comma list of batch sizes, e.g. 1,16,256")
    try:
        out = [int(x) for x in items]
    except ValueError:
        raise UsageError(f"--batches: value {text!r} not allowed: need a comma list of integers, e.g. 1,16,256") \
            from None
    if len(set(out)) != len(out):
        raise UsageError(f"--batches: value {text!r} not allowed: batch sizes must not repeat")
    if min(out) < 1 or max(out) > 1_000_000:
        raise UsageError(f"--batches: value {text!r} not allowed: batch sizes must be 1 .. 1000000")
    return out


@app.command("bench")
def bench_cmd(
    batches: str = typer.Option("1,16,256,1024,4096,16384", "--batches", help="Batch sizes, comma list."),
    steps: int = typer.Option(40, "--steps", help="RK4 steps per timed run (>= 1)."),
    repeat: int = typer.Option(2, "--repeat", help="Timed runs per batch size and backend; the best counts "
                               "(the ratios: at least 3)."),
    loop_vehicles: int = typer.Option(4, "--loop-vehicles", help="Vehicles of the per-vehicle loop baseline."),
    threads: int = typer.Option(1, "--threads", help="Threads of the compiled kernel."),
    ratios: bool = typer.Option(True, "--ratios/--no-ratios",
                                help="Also measure the speed ratios of the compiled closed loop (B = 1 over the "
                                     "whole [simulation] manoeuvre, B = max(4096, largest batch); needs numba)."),
    startup: bool = typer.Option(False, "--startup", help="Instead: whole commands (simulate, trim, design, check "
                                 "--quick) in fresh processes against the floor each needs (e.g. python + NumPy + "
                                 "numba + one cached njit call), timed in turn, --repeat rounds (at least 3)."),
    config: Path = ConfigOpt,
    vehicle: str | None = VehicleOpt,
    json_out: bool = JsonOpt,
) -> None:
    """Vehicle-steps per second of the closed-loop engine (NumPy and numba backends) for each batch size,
    and the ratio to a plain per-vehicle Python loop measured in the same run."""
    from rich.console import Console

    from auvcli.benchmark.measure import WorkloadSpec, markdown, run_bench

    bs = _batches(batches)
    if steps < 1:
        raise UsageError(f"--steps: value {steps} not allowed: must be >= 1")
    if repeat < 1:
        raise UsageError(f"--repeat: value {repeat} not allowed: must be >= 1")
    if startup:
        _startup(max(3, repeat), json_out)
        return
    if not 1 <= loop_vehicles <= 1000:
        raise UsageError(f"--loop-vehicles: value {loop_vehicles} not allowed: must be 1 .. 1000")
    cfg = get_config(config, vehicle)
    from auvcli import guards

    runs = 2 * repeat * sum(bs) + repeat * loop_vehicles  # both backends, the loop baseline
    guards.check(guards.Estimate(steps=float(steps) * runs, detail=f"--steps {steps} x {runs} vehicle-runs"),
                 cfg.section("limits"), where="bench: ", lower="fewer --steps, smaller --batches or --repeat")
    work = WorkloadSpec(cfg.vehicle.load(), design_spec(cfg), cfg.section("montecarlo"),
                        cfg.section("simulation"))
    console = Console(stderr=True)
    with console.status("bench") as status:
        res = run_bench(work, batches=bs, steps=steps, repeat=repeat, loop_vehicles=loop_vehicles, threads=threads,
                        on_progress=lambda s: status.update(f"bench: {s}"), ratios=ratios)
    if json_out:
        emit_json(res)
        return
    typer.echo(markdown(res), nl=False)


def _startup(repeat: int, json_out: bool) -> None:
    """``bench --startup``: :func:`auvcli.benchmark.startup.run_startup`, as JSON or a markdown table."""
    from rich.console import Console

    from auvcli.benchmark.startup import run_startup, startup_markdown

    with Console(stderr=True).status("bench --startup") as status:
        res = run_startup(repeat=repeat, on_progress=lambda s: status.update(f"bench --startup: {s}"))
    if json_out:
        emit_json(res)
        return
    typer.echo(startup_markdown(res), nl=False)
