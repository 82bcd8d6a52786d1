"""``auvcli check``: the paper's printed numbers against the reproduction, as a compact table (no figures).

Exit status 0 when no check fails, 1 when any does. The same checks as ``reproduce-paper``
(:mod:`auvcli.paper.checks`); the acceptance tests are built on them.
"""

from __future__ import annotations

from pathlib import Path

import typer

from auvcli.cli.app import ConfigOpt, JsonOpt, app, emit_json, get_config
from auvcli.errors import CheckFailed

_MARK = {"pass": "pass", "fail": "FAIL", "published-inconsistency": "INCONSISTENT"}


def _g(x) -> str:
    return "-" if x is None else f"{x:.6g}"


@app.command("check")
def check_cmd(config: Path = ConfigOpt, json_out: bool = JsonOpt) -> None:
    """Check every printed number of the paper against the model (compact table; exit 1 on a fail)."""
    from auvcli.paper.checks import counts, run_checks

    cfg = get_config(config)
    _, checks = run_checks(cfg.vehicle.load())
    n = counts(checks)
    if json_out:
        emit_json({"n_checks": len(checks), "counts": n, "ok": n["fail"] == 0,
                   "checks": [c.record() for c in checks]})
    else:
        w = max(len(c.id) for c in checks)
        typer.echo(f"{'id':<{w}}  {'eq.':<5} {'compared':<9} {'target':>16} {'reproduced':>16} {'rel err':>9} "
                   f"{'tol':>9}  verdict")
        for c in checks:
            rel = "-" if c.rel_error is None else f"{100 * c.rel_error:.3g}%"
            if c.comparison == "condition":  # printed input vs the bound it must exceed; reproduced = margin
                tgt, rep, tol = f"{_g(c.published)} > {_g(c.reference)}?", f"margin {_g(c.reproduced)}", "> 0"
            else:
                tgt = _g(c.published) if c.comparison == "published" else "model " + _g(c.reference)
                rep, tol = _g(c.reproduced), f"{c.tolerance:.3g}"
            typer.echo(f"{c.id:<{w}}  {c.equation:<5} {c.comparison:<9} {tgt:>16} {rep:>16} {rel:>9} "
                       f"{tol:>9}  {_MARK[c.status]}")
        typer.echo(f"{len(checks)} checks: {n['pass']} pass, {n['published-inconsistency']} published-inconsistency, "
                   f"{n['fail']} fail (compared: published = printed value, analytic = eq. 8 formula vs the "
                   "model's coefficient, condition = printed input vs the bound of an inequality)")
    if n["fail"]:
        raise CheckFailed(f"{n['fail']} check(s) failed: " + ", ".join(c.id for c in checks if c.status == "fail"))
