"""Reproduced numbers against the paper's printed ones: :class:`Check` records with verdicts from evidence.

Every check compares one number with one printed number (or, for eq. 8, whose paper prints
formulas only, with the full 6-DOF model; or, for eq. 22, tests a stated inequality). Two
labels say what it is:

``kind`` (:data:`KINDS`): *what is compared with what*
    ``model-vs-paper``: our model/design (from the config) against the paper; only these count
    as reproduction passes. ``paper-vs-paper``: a relation between the paper's own printed
    numbers (internal consistency of the paper; computed from printed numbers only, with the
    paper's printed design inputs, whatever the config says). ``formula-vs-model``: one of our
    computations against another of ours (internal: eq. 8 on the data file vs the model's
    coefficients, the Euler-rate map vs the rotation matrix). ``config-vs-paper``: a design
    input of the config (poles, eta, phi, the Delta f bound) against the paper's printed input.
``comparison`` (:data:`COMPARISONS`): *how*
    ``published`` (reproduced vs the printed value), ``analytic`` (reproduced vs a reference
    from the model, no printed value), ``condition`` (a margin that must be > 0).

Verdicts (:func:`verdict`, :func:`condition_verdict`), never written as literals:

``pass``
    within the tolerance of ``published.csv`` (and, where a second computation exists, our
    two computations agree);
``published-inconsistency``
    outside the tolerance, but only when the reproduced number was computed two independent
    ways (:mod:`auvcli.paper.evidence`) that agree with each other to the stated
    ``agreement_tol`` *and* both disagree with the printed number: then the paper is wrong,
    not our code;
``fail``
    any other disagreement: one computation only, or our two computations disagree (a bug of
    ours), or a formula-vs-model or config-vs-paper difference.

The model-vs-paper checks use the config: vehicle and rho, ``[design]`` poles, eta rule, phi
and the Delta f bound, and the ``[simulation]`` manoeuvre for the model evaluation of eq. 22
(:func:`~auvcli.paper.checks.reproduction.eq22_model_evaluation`).
:func:`~auvcli.paper.checks.reproduction.reproduce` runs trim -> linearize -> design once;
:func:`~auvcli.paper.checks.paper_checks` turns the result into the list of checks (no figures, no
files: this is what ``auvcli check`` and the acceptance tests use).
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pandas as pd

from auvcli.paper import published as P

STATUSES = ("pass", "fail", "published-inconsistency")


#: What a check compares (see the module docstring); only model-vs-paper passes reproduce the paper.
KINDS = ("model-vs-paper", "paper-vs-paper", "formula-vs-model", "config-vs-paper")


#: Text of each kind, for checks.json readers, ``auvcli check`` and the report.
KIND_TEXT = {
    "model-vs-paper": "our model and design (from the config) vs the printed number: a reproduction",
    "paper-vs-paper": "a relation between the paper's own printed numbers (its internal consistency)",
    "formula-vs-model": "one of our computations vs another (internal: a formula vs the model)",
    "config-vs-paper": "a design input of the config vs the paper's printed input",
}


#: What a check compares (see the module docstring).
COMPARISONS = ("published", "analytic", "condition")


#: Text of each comparison, for checks.json readers and the report.
COMPARISON_TEXT = {
    "published": "reproduced vs the printed value: |reproduced - published| <= tolerance",
    "analytic": "the paper prints a formula only (published = null): reproduced = the formula on the data file, "
                "reference = the same coefficient in the full 6-DOF model, |reproduced - reference| <= tolerance",
    "condition": "an inequality the paper states: published = the printed input, reference = the bound it must "
                 "exceed, reproduced = the margin (published - reference), required > 0; no abs/rel error",
}


#: Table key -> (equation as printed, heading), in report order.
TABLES: dict[str, tuple[str, str]] = {
    "inputs": ("(23)-(29)", "Design inputs: the config's against the printed ones"),
    "eq5": ("(5)", "Euler-rate transform J2 (kinematics)"),
    "eq6": ("(6)", "Trim inputs"),
    "eq8": ("(8)", "Dimensional coefficients (formulas only in the paper)"),
    "eq9": ("(9)", "Analytic yaw-plane model at 0.75 m/s"),
    "eq10": ("(10)", "Numeric (linmod) yaw-plane model at 0.75 m/s"),
    "eq23": ("(23)", "Ackermann K from the printed eq. 10"),
    "eq24": ("(24)", "Closed-loop matrix A_c = A - bK"),
    "eq25": ("(25)", "Sliding surface S (left null vector of A_c)"),
    "eq22": ("(22)", "Switching-gain condition eta > ||S|| ||Delta f||: as printed, and on the model"),
    "eq28": ("(28)", "Control law at 0.75 m/s"),
    "eq29": ("(29)", "Control law at 1.5 m/s"),
}


@dataclasses.dataclass(frozen=True)
class Check:
    """One reproduced number against one printed number.

    Attributes
    ----------
    id : str
        Unique id (the ``published.csv`` id where there is one, e.g. ``"eq10.A.v.r"``).
    equation : str
        Equation number as the paper prints it, e.g. ``"(28)"``.
    quantity : str
        What the number is.
    published : float or None
        The printed number (``None`` when the paper prints only a formula, eq. 8).
    reproduced : float
        Our number.
    tolerance : float
        Absolute tolerance on ``|reproduced - reference|``.
    status : str
        ``pass``, ``fail`` or ``published-inconsistency`` (from :func:`verdict`).
    evidence : str
        How the reproduced number was obtained and, for an inconsistency, what should be
        printed, which relation fails and what holds.
    unit : str
        Unit of the number.
    table : str
        Table key (see :data:`TABLES`).
    kind : str
        What is compared (:data:`KINDS`).
    reference : float or None
        The number compared with when it is not ``published`` (eq. 8), or the bound of a
        condition (eq. 22).
    comparison : str
        ``published``, ``analytic`` or ``condition`` (:data:`COMPARISONS`).
    independent : float or None
        The same number computed a second, independent way (:mod:`auvcli.paper.evidence`).
    agreement_tol : float or None
        How closely ``reproduced`` and ``independent`` must agree.
    tolerance_reason : str
        Why the tolerance is what it is (``published.csv``).
    computed_by : str
        ``module:function`` that built the check (:func:`paper_checks` fills it in), so a
        reader can go from a row of the report to the code behind it.
    """

    id: str
    equation: str
    quantity: str
    published: float | None
    reproduced: float
    tolerance: float
    status: str
    evidence: str
    unit: str = ""
    table: str = ""
    kind: str = "model-vs-paper"
    reference: float | None = None
    comparison: str = ""
    independent: float | None = None
    agreement_tol: float | None = None
    tolerance_reason: str = ""
    computed_by: str = ""

    def __post_init__(self) -> None:
        if not self.comparison:
            object.__setattr__(self, "comparison", "published" if self.published is not None else "analytic")
        if self.comparison not in COMPARISONS:
            raise ValueError(f"comparison must be one of {COMPARISONS}, got {self.comparison!r}")
        if self.status not in STATUSES:
            raise ValueError(f"status must be one of {STATUSES}, got {self.status!r}")
        if self.kind not in KINDS:
            raise ValueError(f"kind must be one of {KINDS}, got {self.kind!r}")

    @property
    def target(self) -> float | None:
        """The number compared with (``published``, else ``reference``; ``None`` for a condition)."""
        if self.comparison == "condition":
            return None
        return self.published if self.published is not None else float(self.reference)

    @property
    def abs_error(self) -> float | None:
        """|reproduced - target| (``None`` for a condition)."""
        t = self.target
        return None if t is None else abs(self.reproduced - t)

    @property
    def rel_error(self) -> float | None:
        """abs_error / |target| (``None`` when the target is 0 or for a condition)."""
        t = self.target
        return self.abs_error / abs(t) if t is not None and t != 0 else None

    @property
    def agreement(self) -> float | None:
        """|reproduced - independent| (``None`` without a second computation)."""
        return None if self.independent is None else abs(self.reproduced - self.independent)

    def record(self) -> dict:
        """JSON-ready dict (the ``checks.json`` entry)."""
        return {
            "id": self.id, "equation": self.equation, "quantity": self.quantity, "kind": self.kind,
            "published": self.published, "reproduced": self.reproduced,
            "reference": self.reference, "abs_error": self.abs_error, "rel_error": self.rel_error,
            "tolerance": self.tolerance, "tolerance_reason": self.tolerance_reason, "status": self.status,
            "unit": self.unit, "comparison": self.comparison, "independent": self.independent,
            "agreement": self.agreement, "agreement_tol": self.agreement_tol, "evidence": self.evidence,
            "computed_by": self.computed_by,
        }


def _within(a: float, b: float, tol: float) -> bool:
    # a relative slack of 1e-12 on the tolerance absorbs round-off in computing the tolerance
    # itself; a tolerance of 0 (structural zeros and ones) demands exact equality
    return math.isfinite(a) and math.isfinite(b) and abs(a - b) <= tol * (1.0 + 1e-12)


def verdict(target: float, reproduced: float, tolerance: float, independent: float | None = None,
            agreement_tol: float | None = None, *, kind: str = "model-vs-paper") -> str:
    """Status of a comparison, from the evidence.

    Parameters
    ----------
    target : float
        The printed number (or the model reference).
    reproduced : float
        Our number.
    tolerance : float
        Absolute tolerance of ``|reproduced - target|``.
    independent : float, optional
        The same number computed a second, independent way.
    agreement_tol : float, optional
        Required ``|reproduced - independent|`` (needed with ``independent``).
    kind : str
        One of :data:`KINDS`; formula-vs-model and config-vs-paper differences are always ``fail``.

    Returns
    -------
    str
        ``pass`` (within tolerance, and our two computations agree), ``published-inconsistency``
        (both computations agree with each other and both are out of tolerance of the printed
        number) or ``fail`` (anything else).
    """
    if kind not in KINDS:
        raise ValueError(f"kind must be one of {KINDS}, got {kind!r}")
    agree = None
    if independent is not None:
        if agreement_tol is None:
            raise ValueError("agreement_tol is required with an independent value")
        agree = _within(reproduced, independent, agreement_tol)
        if not agree:
            return "fail"  # our two computations disagree: a bug of ours, whatever the paper says
    if _within(reproduced, target, tolerance):
        return "pass"
    if agree and kind in ("model-vs-paper", "paper-vs-paper") and not _within(independent, target, tolerance):
        return "published-inconsistency"
    return "fail"


def condition_verdict(margin: float, independent: float | None = None, agreement_tol: float | None = None,
                      *, equality_tol: float = 0.0, kind: str = "model-vs-paper") -> str:
    """Status of a strict inequality ``margin > 0`` (a margin within ``equality_tol`` of 0 does not hold).

    Parameters
    ----------
    margin : float
        Our margin.
    independent : float, optional
        The margin computed a second, independent way.
    agreement_tol : float, optional
        Required agreement of the two margins.
    equality_tol : float
        |margin| up to this is equality (round-off must not decide a strict inequality).
    kind : str
        One of :data:`KINDS`.

    Returns
    -------
    str
    """
    if independent is not None:
        if agreement_tol is None:
            raise ValueError("agreement_tol is required with an independent value")
        if not _within(margin, independent, agreement_tol):
            return "fail"
    if math.isfinite(margin) and margin > equality_tol:
        return "pass"
    if independent is not None and kind in ("model-vs-paper", "paper-vs-paper") and not independent > equality_tol:
        return "published-inconsistency"
    return "fail"


def _check(pid: str, reproduced: float, evidence: str, *, kind: str = "model-vs-paper", table: str | None = None,
           tolerance: float | None = None, floor: float = 0.0, inconsistency_evidence: str = "",
           independent: float | None = None, agreement_tol: float | None = None) -> Check:
    """A check against the printed number ``pid`` of ``published.csv``."""
    pub = P.get(pid)
    tol = max(pub.tolerance() if tolerance is None else tolerance, floor)
    rep = float(reproduced)
    ind = None if independent is None else float(independent)
    st = verdict(pub.value, rep, tol, ind, agreement_tol, kind=kind)
    ev = evidence + (" " + inconsistency_evidence if st == "published-inconsistency" and inconsistency_evidence else "")
    if st == "fail" and ind is not None and not _within(rep, ind, agreement_tol):
        ev += (f" FAIL: our two computations disagree ({rep:.10g} vs independent {ind:.10g}, "
               f"agreement required {agreement_tol:.1e}).")
    return Check(pid, pub.equation, pub.quantity, pub.value, rep, tol, st, ev, pub.unit,
                 table or pid.split(".")[0], kind, independent=ind, agreement_tol=agreement_tol,
                 tolerance_reason=pub.tolerance_reason)


def _matrix_checks(prefix: str, M: np.ndarray, evidence: str, *, kind: str = "model-vs-paper", floor: float = 0.0,
                   inconsistency=None) -> list[Check]:
    st = ("v", "r", "psi")
    out = []
    for a, row in zip(st, M, strict=True):
        for b, val in zip(st, row, strict=True):
            pid = f"{prefix}.{a}.{b}"
            inc = inconsistency(a, b, val) if inconsistency else ""
            out.append(_check(pid, val, evidence, kind=kind, floor=floor, inconsistency_evidence=inc))
    return out


def _vector_checks(prefix: str, v: np.ndarray, evidence: str, *, kind: str = "model-vs-paper", floor: float = 0.0,
                   inconsistency=None, tolerance: float | None = None) -> list[Check]:
    out = []
    for n, val in zip(("v", "r", "psi"), v, strict=True):
        pid = f"{prefix}.{n}"
        inc = inconsistency(n, val) if inconsistency else ""
        out.append(_check(pid, val, evidence, kind=kind, floor=floor, tolerance=tolerance,
                          inconsistency_evidence=inc))
    return out


def counts(checks: list[Check]) -> dict[str, int]:
    """Number of checks per status (all three keys present)."""
    return {s: sum(c.status == s for c in checks) for s in STATUSES}


def counts_by_kind(checks: list[Check]) -> dict[str, dict[str, int]]:
    """Checks per kind and status: ``{kind: {"n": .., "pass": .., "fail": .., "published-inconsistency": ..}}``.

    Only the ``model-vs-paper`` passes are reproduction passes.
    """
    out = {}
    for k in KINDS:
        cs = [c for c in checks if c.kind == k]
        out[k] = {"n": len(cs), **counts(cs)}
    return out


def summary_line(checks: list[Check]) -> str:
    """One sentence: checks by kind and verdict (``auvcli check``, the report, README)."""
    by = counts_by_kind(checks)
    n = counts(checks)
    m = by["model-vs-paper"]
    parts = [f"{len(checks)} checks: {n['pass']} pass, {n['published-inconsistency']} published-inconsistency, "
             f"{n['fail']} fail. Reproduction (model vs paper): {m['pass']} of {m['n']} pass"
             + (f", {m['published-inconsistency']} published-inconsistency" if m["published-inconsistency"] else "")
             + (f", {m['fail']} FAIL" if m["fail"] else "")]
    for k, label in (("paper-vs-paper", "paper vs paper (its internal consistency)"),
                     ("formula-vs-model", "formula vs model (internal)"),
                     ("config-vs-paper", "config inputs vs printed inputs")):
        b = by[k]
        parts.append(f"{label}: {b['n']} ({b['pass']} pass, {b['published-inconsistency']} published-inconsistency, "
                     f"{b['fail']} fail)")
    return "; ".join(parts) + "."


def failed(checks: list[Check]) -> list[Check]:
    """The checks with status ``fail``."""
    return [c for c in checks if c.status == "fail"]


def to_frame(checks: list[Check]) -> pd.DataFrame:
    """The checks as a table (one row per check)."""
    cols = ["id", "equation", "quantity", "kind", "comparison", "published", "reference", "reproduced", "abs_error",
            "rel_error", "tolerance", "status", "unit", "independent", "agreement", "agreement_tol", "tolerance_reason",
            "evidence", "computed_by"]
    return pd.DataFrame([c.record() for c in checks], columns=cols)
