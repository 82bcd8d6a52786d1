"""A finding of :mod:`auvcli.paper.consistency`: its record, its verdict from the evidence, and the
formatting and linear-algebra helpers the findings share."""

from __future__ import annotations

import dataclasses
import math

import numpy as np

VERDICTS = ("published-inconsistency", "holds-approximately", "holds", "fail")


#: Relative agreement below which our model "reproduces" a printed gain (the eq. 28/29 tolerance).
MODEL_MATCH_RTOL = 0.01


#: Derivatives that couple sway/yaw with roll through the added-mass matrix.
ROLL_COUPLING_DERIVATIVES = ("Ypdot", "Kvdot", "Krdot", "Npdot")


@dataclasses.dataclass(frozen=True)
class Finding:
    """One relation of the paper, evaluated.

    Attributes
    ----------
    id : str
        Short id, e.g. ``"F24"``.
    equation : str
        Equation(s) concerned, as printed, e.g. ``"(24)"``.
    title : str
        The relation tested.
    verdict : str
        One of :data:`VERDICTS`.
    summary : str
        One sentence: what is wrong (or what holds).
    evidence : tuple of str
        The computed evidence, one statement per item.
    numbers : dict
        The numbers behind the evidence (JSON-ready).
    """

    id: str
    equation: str
    title: str
    verdict: str
    summary: str
    evidence: tuple[str, ...]
    numbers: dict

    def record(self) -> dict:
        """JSON-ready dict."""
        return {"id": self.id, "equation": self.equation, "title": self.title, "verdict": self.verdict,
                "summary": self.summary, "evidence": list(self.evidence), "numbers": _jsonable(self.numbers)}


def finding_verdict(discrepancy: float, tol: float, agreement: float = 0.0, agreement_tol: float = 0.0,
                    approx_tol: float | None = None) -> str:
    """The verdict of a relation from its evidence.

    Parameters
    ----------
    discrepancy : float
        How far the printed numbers are from satisfying the relation (>= 0).
    tol : float
        Up to this the relation holds (print precision).
    agreement : float
        Disagreement between our two independent computations of the comparison value.
    agreement_tol : float
        Up to this they agree.
    approx_tol : float, optional
        Up to this the relation holds approximately.

    Returns
    -------
    str
        ``fail`` when our computations disagree (or a number is not finite), else ``holds``,
        ``holds-approximately`` or ``published-inconsistency``.
    """
    if not (math.isfinite(discrepancy) and math.isfinite(agreement)) or agreement > agreement_tol * (1 + 1e-12):
        return "fail"
    if discrepancy <= tol * (1 + 1e-12):
        return "holds"
    if approx_tol is not None and discrepancy <= approx_tol:
        return "holds-approximately"
    return "published-inconsistency"


_FAIL_SUMMARY = "Our two independent computations disagree ({}): no verdict on the paper (a bug of ours)."


def _jsonable(o):
    if isinstance(o, dict):
        return {k: _jsonable(v) for k, v in o.items()}
    if isinstance(o, (list, tuple)):
        return [_jsonable(v) for v in o]
    if isinstance(o, np.ndarray):
        return _jsonable(o.tolist())
    if isinstance(o, (complex, np.complexfloating)):
        return {"re": float(o.real), "im": float(o.imag)}
    if isinstance(o, (np.floating, np.integer)):
        return o.item()
    if isinstance(o, np.bool_):
        return bool(o)
    return o


def _v(x, prec: int = 4) -> str:
    return "[" + ", ".join(f"{float(e):.{prec}f}" for e in np.ravel(x)) + "]"


def _set(x, prec: int = 4) -> str:
    return "{" + ", ".join(f"{float(e):.{prec}f}" for e in np.ravel(x)) + "}"


def _cset(ev, prec: int = 4) -> str:
    out = []
    for z in sorted(np.asarray(ev, complex), key=lambda z: (-z.real, z.imag)):
        if abs(z.imag) < 1e-9:
            out.append(f"{z.real:.{prec}f}")
        elif z.imag > 0:
            out.append(f"{z.real:.{prec}f} +/- {z.imag:.{prec}f}i")
    return "{" + ", ".join(out) + "}"


def _real_sorted(ev) -> np.ndarray:
    ev = np.asarray(ev)
    return np.array(sorted(ev.real, reverse=True)) if np.allclose(ev.imag, 0, atol=1e-12) else ev


def left_null_vector(A: np.ndarray) -> tuple[np.ndarray, float]:
    """Unit vector s (s_1 > 0) minimising |s^T A| (exact null vector when A is singular), and |s^T A|."""
    _, sv, Vt = np.linalg.svd(np.asarray(A, float).T)
    s = Vt[-1]
    s = s if s[0] > 0 else -s
    return s, float(sv[-1])


def rank1_ratio(D: np.ndarray) -> float:
    """sigma_2 / sigma_1 of a matrix: 0 when it is rank one (D = b K^T for some b, K)."""
    sv = np.linalg.svd(np.asarray(D, float), compute_uv=False)
    return float(sv[1] / sv[0]) if sv[0] > 0 else 0.0


