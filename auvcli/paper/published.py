"""The seed paper's printed numbers, with equation, unit and tolerance.

Source: Akcakaya, Yildiz, Saglam & Gurleyen, "Sliding Mode Control of Autonomous
Underwater Vehicle" (shared/seed/akcakaya-sliding-mode-control-auv.txt). The values live
in ``published.csv`` beside this module (units in the ``unit`` column; tolerances are
relative when ``tolerance_rel`` is set, otherwise absolute; ``tolerance_reason`` says why each
tolerance is what it is: printed precision and known model differences). Tests and the report both
read them from here; nothing else in the package hard-codes a printed number.

Also here: the printed matrices that later equations are computed *from* (eq. 10's A and
b feed eq. 23; :func:`printed_eq10_model` and the design-model source
:class:`PrintedEq10Source` serve them as a linear model), and the paper's design inputs
(poles, eta, phi; :func:`paper_design_spec`), which are inputs of the paper's design rather
than results to check. Nothing outside :mod:`auvcli.paper` uses them as defaults.
"""

from __future__ import annotations

import dataclasses
import functools
import math
from pathlib import Path

import numpy as np
import pandas as pd

from auvcli.control.spec import NUMERIC, DesignSpec, EtaRule, ModelSource
from auvcli.errors import UsageError
from auvcli.linearize import LinearModel

CSV_PATH = Path(__file__).with_name("published.csv")
CITATION = ("Akcakaya H., Yildiz H. A., Saglam G., Gurleyen F., Sliding Mode Control of "
            "Autonomous Underwater Vehicle (seed paper)")

#: Design inputs stated in the paper (section 5).
PAPER_POLES = (0.0, -0.41, -0.42)
PAPER_ETA = {0.75: 0.002, 1.5: 0.004}
PAPER_PHI = 0.01
PAPER_DELTA_F_BOUND = 0.002
PAPER_SPEEDS = (0.75, 1.5)


@dataclasses.dataclass(frozen=True)
class Published:
    """One printed number."""

    id: str
    equation: str
    quantity: str
    row: str
    col: str
    value: float
    unit: str
    tolerance_rel: float | None
    tolerance_abs: float | None
    note: str
    tolerance_reason: str = ""

    def tolerance(self) -> float:
        """Absolute tolerance implied by the row (relative ones scale with |value|)."""
        if self.tolerance_rel is not None:
            return self.tolerance_rel * abs(self.value)
        return self.tolerance_abs or 0.0

    def within(self, reproduced: float) -> bool:
        """Whether ``reproduced`` is within tolerance (zero tolerance: exactly equal)."""
        return abs(reproduced - self.value) <= self.tolerance() + 1e-15


@functools.lru_cache(maxsize=1)
def table() -> pd.DataFrame:
    """All printed numbers as a DataFrame indexed by ``id``."""
    return pd.read_csv(CSV_PATH, dtype={"row": str, "col": str, "note": str, "tolerance_reason": str}).set_index("id")


def get(pid: str) -> Published:
    """The printed number with id ``pid`` (e.g. ``"eq10.A.v.r"``)."""
    try:
        return _rows()[pid]
    except KeyError:
        raise KeyError(pid) from None


@functools.lru_cache(maxsize=1)
def _rows() -> dict[str, Published]:
    """Every row of :func:`table` as a :class:`Published`, by id (built once: ~600 look-ups per report)."""
    def opt(v):
        return None if (v is None or (isinstance(v, float) and math.isnan(v))) else float(v)

    def s(v):
        return "" if (v is None or (isinstance(v, float) and math.isnan(v))) else str(v)

    out = {}
    for pid, r in table().to_dict("index").items():
        out[pid] = Published(pid, str(r["equation"]), str(r["quantity"]), s(r["row"]), s(r["col"]),
                             float(r["published"]), str(r["unit"]), opt(r["tolerance_rel"]),
                             opt(r["tolerance_abs"]), s(r["note"]), s(r.get("tolerance_reason")))
    return out


def ids(prefix: str) -> list[str]:
    """Ids starting with ``prefix``, in file order."""
    return [i for i in table().index if i.startswith(prefix)]


def matrix(prefix: str, states: tuple[str, ...] = ("v", "r", "psi")) -> np.ndarray:
    """A printed matrix (e.g. ``"eq10.A"``) as an array over ``states``."""
    return np.array([[get(f"{prefix}.{a}.{b}").value for b in states] for a in states])


def vector(prefix: str, names: tuple[str, ...] = ("v", "r", "psi")) -> np.ndarray:
    """A printed vector (e.g. ``"eq10.b"``, ``"eq28.K"``) as an array."""
    return np.array([get(f"{prefix}.{n}").value for n in names])


# --------------------------------------------------------------------------------------
# the printed eq. 10 as a source of a linear model, and the paper's design spec

#: Speed of the paper's printed eq. 10 (the first of its operating points), m/s.
PRINTED_EQ10_SPEED = float(PAPER_SPEEDS[0])


def printed_eq10_model(speeds=(PRINTED_EQ10_SPEED,)) -> LinearModel:
    """The printed eq. 10 (A, b of the yaw plane v, r, psi; rudder) as a :class:`~auvcli.linearize.LinearModel`.

    Parameters
    ----------
    speeds : sequence of float
        Speeds to label the (identical) copies with, m/s; each must be the printed speed.

    Returns
    -------
    LinearModel
        ``method`` ``"printed-eq10"``, one copy of the printed matrices per speed.

    Raises
    ------
    UsageError
        A speed other than :data:`PRINTED_EQ10_SPEED` (eq. 10 holds there only).
    """
    sp = np.atleast_1d(np.asarray(speeds, dtype=float))
    if np.any(np.abs(sp - PRINTED_EQ10_SPEED) > 1e-12):
        raise UsageError(f"[design] model = \"printed-eq10\": the printed eq. 10 holds at {PRINTED_EQ10_SPEED:g} m/s "
                         f"only, and this command designs at {', '.join(f'{v:g}' for v in sp.tolist())} m/s; use "
                         "model = \"numeric\" or \"analytic\" (or fly 0.75 m/s only)")
    A = np.broadcast_to(matrix("eq10.A"), (sp.size, 3, 3)).copy()
    B = np.broadcast_to(vector("eq10.b")[:, None], (sp.size, 3, 1)).copy()
    return LinearModel(A, B, ("v", "r", "psi"), ("rudder",), sp, "printed-eq10")


@dataclasses.dataclass(frozen=True)
class PrintedEq10Source(ModelSource):
    """Design-model source ``printed-eq10``: the printed eq. 10 (no trim, no vehicle; 0.75 m/s only).

    Nothing else (A_c, S, gain) is forced to printed values: what follows from eq. 10 is reported.
    """

    name: str = "printed-eq10"
    not_sweepable = f"the printed eq. 10 is only valid at {PRINTED_EQ10_SPEED:g} m/s"

    def build(self, params, speeds, plane: str = "yaw", *, trim_points=None) -> tuple[LinearModel, None]:
        """:func:`printed_eq10_model` at ``speeds`` and no trim (``params`` unused).

        Parameters
        ----------
        params : VehicleParams or None
            Only checked to be the NPS AUV II (the paper's vehicle); ``None`` is allowed.
        speeds : ndarray (N,)
            Must all be :data:`PRINTED_EQ10_SPEED`.
        plane : str
            Must be ``"yaw"``.
        trim_points : TrimPoint, optional
            Ignored (no trim).
        """
        if plane != "yaw":
            raise UsageError(f"model printed-eq10: the printed eq. 10 is the yaw plane, not {plane!r}")
        if params is not None:
            from auvcli.vehicle.models import for_params

            vm = for_params(params)
            if vm.name != "nps_auv_ii":
                raise UsageError(f"model printed-eq10: the printed eq. 10 is the paper's NPS AUV II model, not the "
                                 f"{vm.title}'s: use the numeric one ([design] model = \"numeric\"; design --model "
                                 f"numeric)")
        return printed_eq10_model(speeds), None


def paper_design_spec() -> DesignSpec:
    """The paper's design inputs (section 5) as a :class:`~auvcli.control.spec.DesignSpec`.

    Poles ``PAPER_POLES``; eta proportional to u0 through ``PAPER_ETA`` (0.002 at 0.75 m/s,
    hence 0.004 at 1.5 m/s); phi ``PAPER_PHI``; declared ||Delta f|| bound
    ``PAPER_DELTA_F_BOUND``; the numeric model of the yaw plane.
    """
    ref = PRINTED_EQ10_SPEED
    return DesignSpec(tuple(PAPER_POLES), EtaRule("proportional", float(PAPER_ETA[ref]), ref), float(PAPER_PHI),
                      float(PAPER_DELTA_F_BOUND), NUMERIC, "yaw", "the paper's design inputs (section 5)")
