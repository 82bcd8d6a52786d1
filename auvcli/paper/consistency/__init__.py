"""Where the paper contradicts itself: computed evidence, one :class:`Finding` per relation.

Each finding evaluates a relation the paper states between its own equations (e.g.
"A_c = A - bK", "S is the left null vector of A_c", "(28) is designed from (10)") with
the paper's printed numbers, and, where it fails, shows what the number should be and what
does hold. Nothing here is asserted: every sentence of evidence is formatted from a
number computed in this module (numbers are also returned in ``Finding.numbers`` for the
JSON output and the tests).

Verdicts are computed by :func:`~auvcli.paper.consistency.record.finding_verdict` from the evidence,
never written as literals:
``published-inconsistency`` (the printed numbers violate the stated relation, and the number
they are compared with was computed two independent ways that agree, :mod:`auvcli.paper.evidence`),
``holds-approximately`` (the relation holds to a stated accuracy only), ``holds``, and ``fail``
(our two computations disagree: a bug of ours, no verdict on the paper). The findings on the
model are in :mod:`~auvcli.paper.consistency.model`, those on the design chain in
:mod:`~auvcli.paper.consistency.design`; :func:`findings` lists them all.
"""

from __future__ import annotations

from auvcli.paper.checks.reproduction import Reproduction
from auvcli.paper.consistency.design import finding_eq22, finding_eq23, finding_eq24, finding_eq25, finding_eq28
from auvcli.paper.consistency.model import finding_eq5, finding_eq6, finding_eq9_eq10
from auvcli.paper.consistency.record import Finding


def findings(rep: Reproduction) -> list[Finding]:
    """All findings, in equation order."""
    return [finding_eq5(rep), finding_eq6(rep), finding_eq9_eq10(rep), finding_eq22(rep), finding_eq23(rep),
            finding_eq24(rep), finding_eq25(rep), finding_eq28(rep)]
