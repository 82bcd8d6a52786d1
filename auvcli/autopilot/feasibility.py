"""Where the depth design works (the result of :func:`auvcli.autopilot.study.feasible_speeds`)."""

from __future__ import annotations

import dataclasses

import pandas as pd


@dataclasses.dataclass(frozen=True)
class Feasibility:
    """Where the depth design works: linear design and a nonlinear depth step per speed.

    Attributes
    ----------
    table : pandas.DataFrame
        speed_mps, trim_ok, design_ok, reason, poles_error (max |achieved - placed|, 1/s),
        the depth-step metrics (tanh), stern_plane_trim_deg, feasible.
    depth_step : float
        Size of the flown depth step, m.
    sensors : str
        The sensors the scan flew: ``ideal`` (the true signals; the design is judged on the true
        state, not on a random draw of the ``[sensors]`` noise and bias).
    """

    table: pd.DataFrame
    depth_step: float
    sensors: str = "ideal"

    def to_pandas(self) -> pd.DataFrame:
        """The table."""
        return self.table

    @property
    def feasible_range(self) -> tuple[float, float] | None:
        """(lowest, highest) speed of the contiguous feasible block containing most speeds, m/s (None: none)."""
        ok = self.table["feasible"].to_numpy()
        sp = self.table["speed_mps"].to_numpy()
        best, cur = None, []
        for s, f in zip(sp, ok, strict=True):
            if f:
                cur.append(s)
                if best is None or len(cur) > len(best):
                    best = list(cur)
            else:
                cur = []
        return (float(best[0]), float(best[-1])) if best else None

    def range_text(self, dash: str = "-") -> str:
        """The feasible range as text, ``none`` or ``"a - b m/s"``; an end that is the scan grid's own end is
        named as such (the design works there and the grid looks no further, so it is not a limit found)."""
        fr = self.feasible_range
        if fr is None:
            return "none"
        sp = self.table["speed_mps"].to_numpy()
        ends = [f"{v:g} is the scan grid's {w} speed" for v, w, e in ((fr[0], "first", sp.min()),
                                                                      (fr[1], "last", sp.max())) if v == e]
        note = "" if not ends or len(sp) == 1 else (
            f" ({' and '.join(ends)} ([autopilot] feasibility_speeds_mps): feasible there, the limit lies beyond)")
        return f"{fr[0]:g} {dash} {fr[1]:g} m/s{note}"
