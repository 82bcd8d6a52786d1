"""Reproduced numbers against the paper's printed ones: every check, in report order.

:func:`~auvcli.paper.checks.reproduction.reproduce` runs trim -> linearize -> design once;
:func:`paper_checks` turns the result into the list of checks (no figures, no files: this is
what ``auvcli check`` and the acceptance tests use), one builder per table
(:mod:`~auvcli.paper.checks.model`, :mod:`~auvcli.paper.checks.printed`). What a check is, its
kinds and verdicts: :mod:`~auvcli.paper.checks.record`; the tolerances and second computations:
:mod:`~auvcli.paper.checks.references`.
"""

from __future__ import annotations

import dataclasses

from auvcli.control.spec import DesignSpec
from auvcli.paper.checks.model import (
    eq5_checks,
    eq6_checks,
    eq8_checks,
    eq9_checks,
    eq10_checks,
    input_checks,
    law_checks,
)
from auvcli.paper.checks.printed import cross_checks, eq22_checks, eq23_checks, eq24_checks, eq25_checks
from auvcli.paper.checks.record import Check
from auvcli.paper.checks.reproduction import Reproduction, reproduce
from auvcli.vehicle.params import VehicleParams


def paper_checks(rep: Reproduction) -> list[Check]:
    """All checks, in report order.

    Parameters
    ----------
    rep : Reproduction
        From :func:`reproduce`.

    Returns
    -------
    list of Check
    """
    groups = ((input_checks, (rep,)), (eq5_checks, (rep,)), (eq6_checks, (rep,)), (eq8_checks, (rep,)),
              (eq9_checks, (rep,)), (eq10_checks, (rep,)), (eq23_checks, (rep,)), (eq24_checks, (rep,)),
              (eq25_checks, (rep,)), (eq22_checks, (rep,)), (law_checks, (rep, "eq28", 0.75)),
              (cross_checks, (rep,)), (law_checks, (rep, "eq29", 1.5)))
    checks = []
    for fn, args in groups:
        by = f"{__name__}:{fn.__name__}"  # the builders are called from here: names that resolve, as before the split
        checks += [c if c.computed_by else dataclasses.replace(c, computed_by=by) for c in fn(*args)]
    ids = [c.id for c in checks]
    if len(set(ids)) != len(ids):
        raise RuntimeError("duplicate check ids")
    return checks


def run_checks(params: VehicleParams, spec: DesignSpec | None = None,
               simulation=None) -> tuple[Reproduction, list[Check]]:
    """:func:`reproduce` then :func:`paper_checks` (what ``auvcli check`` runs).

    Parameters
    ----------
    params : VehicleParams
        The config's vehicle (and rho).
    spec : DesignSpec, optional
        The config's design inputs (the paper's when omitted).
    simulation : SimulationSection, optional
        The ``[simulation]`` manoeuvre: evaluate eq. 22 on the model along it (a closed-loop
        run at each paper speed); ``None`` skips those checks.

    Returns
    -------
    (Reproduction, list of Check)
    """
    rep = reproduce(params, spec=spec, simulation=simulation)
    return rep, paper_checks(rep)
