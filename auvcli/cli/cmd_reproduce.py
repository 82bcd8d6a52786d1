"""``auvcli reproduce-paper``: every table and figure of the paper, regenerated and checked (issue 4)."""

from __future__ import annotations

import time
from pathlib import Path

import typer

import auvcli.cli.app as cli
from auvcli.config.sections.design import design_spec
from auvcli.errors import CheckFailed

OutOpt = cli.out_folder_option("reports/paper")


@cli.app.command("reproduce-paper")
def reproduce_paper_cmd(
    config: Path = cli.ConfigOpt,
    vehicle: str | None = cli.VehicleOpt,
    out: Path = OutOpt,
    force: bool = cli.ForceOpt,
    json_out: bool = cli.JsonOpt,
    formats: str = cli.FormatOpt,
    dpi: float = cli.DpiOpt,
    self_contained: bool = cli.SelfContainedOpt,
) -> None:
    """Run trim, linearise, design and simulate at 0.75 and 1.5 m/s and write the checked report.

    Exit status 0 when no check fails, 1 when any does (the report is written either way). The paper's
    checks apply to its vehicle, the NPS AUV II, only (another --vehicle is refused).
    """
    t0 = time.perf_counter()
    fmts, dpi_v = cli.figure_options(formats, dpi)
    cfg = cli.get_config(config, vehicle)
    cli.paper_vehicle_only(cfg, "reproduce-paper")
    _guard(cfg)
    from auvcli.output.folder import OutputDir

    OutputDir(out, force=force, command="reproduce-paper").precheck()  # refuse a bad --out before the minutes of work
    params, spec = cfg.vehicle.load(), design_spec(cfg, command="reproduce-paper")
    from auvcli.paper.study import run_paper_study
    from auvcli.report.paper_report import write

    report = run_paper_study(params, spec, cfg.section("simulation"), tuning=cfg.section("design").tuning)
    cmd = " ".join(["auvcli", "reproduce-paper", *(["--config", str(config)] if config else []),
                    "--out", str(out), *(["--force"] if force else [])])
    files = write(report, cfg, out, force=force, command=cmd, formats=fmts, dpi=dpi_v, self_contained=self_contained)
    wall = time.perf_counter() - t0
    n = report.counts
    failed = [c for c in report.checks if c.status == "fail"]
    if json_out:
        cli.emit_json({"out": str(out), "n_checks": len(report.checks), "counts": n, "ok": report.ok,
                       "failed": [c.id for c in failed],
                       "inconsistencies": [c.id for c in report.checks if c.status == "published-inconsistency"],
                       "inputs": [x["id"] for x in report.inputs],
                       "findings": [{"id": f.id, "equation": f.equation, "verdict": f.verdict, "summary": f.summary}
                                    for f in report.findings],
                       "files": files})
    else:
        typer.echo(f"wrote {out}/index.html and {len(files) - 1} more files")
        from auvcli.paper.checks.record import summary_line

        typer.echo(summary_line(report.checks))  # the same sentence as `auvcli check` and the report
        for f in report.findings:
            if f.verdict == "published-inconsistency":
                typer.echo(f"  inconsistency eq. {f.equation}: {f.summary}")
        typer.echo(f"wall time {wall:.2f} s")
    if failed:
        raise CheckFailed(f"{len(failed)} check(s) failed: " + ", ".join(c.id for c in failed)
                          + f" (report written to {out})")


def _guard(cfg) -> None:
    """Refuse (exit 2) a [simulation] scenario too large for the paper's runs and logs, before any work."""
    from auvcli import guards
    from auvcli.paper.study import PAPER_RUNS

    n = len(PAPER_RUNS)
    guards.check(guards.simulation_estimate(cfg.section("simulation"), n, trace=True, logs=n),
                 cfg.section("limits"), where=f"{cfg.display_path}: ",
                 lower="a larger dt_s, a shorter duration_s or a larger log_every in [simulation]")
