"""``auvcli check``: the paper's printed numbers against the reproduction, as a compact table (no figures).

Uses the config: vehicle and rho, ``[design]`` (poles, eta rule, phi, Delta f bound) and the
``[simulation]`` manoeuvre along which eq. 22 is evaluated on the model (``--quick`` skips that
closed-loop run and says so). Prints the summary and the rows that fail (``--verbose``: every
row). Exit status 0 when no check fails, 1 when any does. Each row
names its kind (model-vs-paper, paper-vs-paper, formula-vs-model, config-vs-paper); the
summary counts them separately, and only model-vs-paper passes are reproduction passes. The
same checks as ``reproduce-paper`` (:mod:`auvcli.paper.checks`); the acceptance tests are built
on them.
"""

from __future__ import annotations

from pathlib import Path

import typer

from auvcli.cli.app import ConfigOpt, JsonOpt, VehicleOpt, app, emit_json, get_config, paper_vehicle_only
from auvcli.errors import CheckFailed

_MARK = {"pass": "pass", "fail": "FAIL", "published-inconsistency": "INCONSISTENT"}
_KIND_SHORT = {"model-vs-paper": "model", "paper-vs-paper": "paper", "formula-vs-model": "internal",
               "config-vs-paper": "input"}


def _g(x) -> str:
    return "-" if x is None else f"{x:.6g}"


@app.command("check")
def check_cmd(
    config: Path = ConfigOpt, json_out: bool = JsonOpt,
    vehicle: str | None = VehicleOpt,
    quick: bool = typer.Option(False, "--quick", help="Skip the closed-loop evaluation of eq. 22 on the model "
                               "(the [simulation] manoeuvre at both speeds); its checks are then not run."),
    verbose: bool = typer.Option(False, "--verbose", "-v", help="Print every check row (default: the summary and "
                                 "the rows that fail)."),
) -> None:
    """Check every printed number of the paper against the model (summary and failures; exit 1 on a fail).

    The paper's checks apply to its vehicle, the NPS AUV II, only (another --vehicle is refused).
    """
    from auvcli.paper.checks import run_checks
    from auvcli.paper.checks.record import KIND_TEXT, counts, counts_by_kind, summary_line

    cfg = get_config(config, vehicle)
    paper_vehicle_only(cfg, "check")
    from auvcli.config.sections.design import design_spec

    if not quick:  # eq. 22 on the model: the [simulation] manoeuvre at each paper speed, traced every step
        from auvcli import guards
        from auvcli.paper.published import PAPER_SPEEDS

        sim = cfg.section("simulation")
        guards.check(guards.run_estimate(sim.duration, sim.dt, len(PAPER_SPEEDS), trace=True), cfg.section("limits"),
                     where=f"{cfg.path}: ", lower="--quick, or a larger dt_s / shorter duration_s in [simulation]")
    _, checks = run_checks(cfg.vehicle.load(), design_spec(cfg, command="check"),
                           None if quick else cfg.section("simulation"))
    n = counts(checks)
    by = counts_by_kind(checks)
    if json_out:
        emit_json({"n_checks": len(checks), "counts": n, "counts_by_kind": by,
                   "reproduction_passes": by["model-vs-paper"]["pass"], "eq22_on_model": not quick,
                   "ok": n["fail"] == 0, "checks": [c.record() for c in checks]})
    else:
        typer.echo(f"The paper's checks on the {cfg.vehicle.title} (they apply to that vehicle only: its printed "
                   "numbers are this vehicle's)")
        shown = checks if verbose else [c for c in checks if c.status == "fail"]
        w = max([len(c.id) for c in shown] or [2])
        if shown:
            typer.echo(f"{'id':<{w}}  {'eq.':<9} {'kind':<8} {'target':>16} {'reproduced':>16} {'rel err':>9} "
                       f"{'tol':>9}  verdict")
        for c in shown:
            rel = "-" if c.rel_error is None else f"{100 * c.rel_error:.3g}%"
            if c.comparison == "condition":  # printed input vs the bound it must exceed; reproduced = margin
                # the margin must exceed its equality tolerance (e.g. the print precision of S): shown as such
                tol = f"> {c.tolerance:.3g}" if c.tolerance else "> 0"
                tgt, rep = f"{_g(c.published)} > {_g(c.reference)}?", f"margin {_g(c.reproduced)}"
            else:
                tgt = _g(c.published) if c.comparison == "published" else "model " + _g(c.reference)
                rep, tol = _g(c.reproduced), f"{c.tolerance:.3g}"
            typer.echo(f"{c.id:<{w}}  {c.equation:<9} {_KIND_SHORT[c.kind]:<8} {tgt:>16} {rep:>16} {rel:>9} "
                       f"{tol:>9}  {_MARK[c.status]}")
        typer.echo(summary_line(checks))
        if not verbose:
            inc = [c.id for c in checks if c.status == "published-inconsistency"]
            typer.echo(("No check fails." if not n["fail"] else f"The {n['fail']} failing row(s) are listed above.")
                       + (f" Published inconsistencies ({len(inc)}): {', '.join(inc)}." if inc else "")
                       + " --verbose prints all rows; --json all fields.")
        if shown:
            typer.echo("Kinds: " + "; ".join(f"{_KIND_SHORT[k]} = {v}" for k, v in KIND_TEXT.items()) + ".")
        if quick:
            typer.echo("--quick: eq. 22 was not evaluated on the model along the [simulation] manoeuvre.")
    if n["fail"]:
        raise CheckFailed(f"{n['fail']} check(s) failed: " + ", ".join(c.id for c in checks if c.status == "fail"))
