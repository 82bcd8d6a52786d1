"""The design study's spec (parsed from ``[study]`` by :mod:`auvcli.config.sections.study`).

A study evaluates sliding-mode design inputs (the closed-loop poles, the reaching gain eta,
the boundary layer phi, the design and trim speed) at many points, either the full factorial
of given values (``mode = "grid"``) or ``points`` random points in given bounds
(``mode = "random"``, one counter-based stream per point).
"""

from __future__ import annotations

import dataclasses
from typing import TYPE_CHECKING

if TYPE_CHECKING:  # a config builds this spec: pandas is loaded only when a table is made
    import pandas as pd

#: Search modes.
MODES = ("grid", "random")
#: Columns of the points table, in order.
POINT_COLUMNS = ("pole1", "pole2", "pole3", "eta", "phi", "speed_mps")


@dataclasses.dataclass(frozen=True)
class StudySection:
    """The ``[study]`` section (SI inside; see :mod:`auvcli.config.sections.study` for the keys).

    Attributes
    ----------
    mode : str
        ``"grid"`` or ``"random"``.
    pole_sets : tuple of (float, float, float)
        Grid: the pole sets (1/s; each with exactly one 0).
    eta, phi, speeds : tuple of float
        Grid: the reaching gains, boundary layers and speeds (m/s).
    points : int
        Random: number of points.
    seed : int
        Random: seed of the point streams.
    pole2_bounds, pole3_bounds, eta_bounds, phi_bounds, speed_bounds : (float, float)
        Random: (low, high) of the second and third pole (the first is 0), eta, phi, speed.
    mc_samples : int
        Monte Carlo samples per point (0: no Monte Carlo).
    mc_seed : int
        Seed of the Monte Carlo samples (the same samples for every point).
    """

    mode: str = "grid"
    pole_sets: tuple[tuple[float, float, float], ...] = ((0.0, -0.41, -0.42),)
    eta: tuple[float, ...] = (0.002,)
    phi: tuple[float, ...] = (0.01,)
    speeds: tuple[float, ...] = (1.0,)
    points: int = 20
    seed: int = 1
    pole2_bounds: tuple[float, float] = (-1.0, -0.2)
    pole3_bounds: tuple[float, float] = (-1.0, -0.2)
    eta_bounds: tuple[float, float] = (0.0005, 0.005)
    phi_bounds: tuple[float, float] = (0.002, 0.05)
    speed_bounds: tuple[float, float] = (0.6, 1.8)
    mc_samples: int = 20
    mc_seed: int = 1

    @property
    def n_points(self) -> int:
        """Number of points of the study."""
        if self.mode == "random":
            return self.points
        return len(self.pole_sets) * len(self.eta) * len(self.phi) * len(self.speeds)

    def points_table(self) -> pd.DataFrame:
        """The design inputs of every point, one row per point (columns :data:`POINT_COLUMNS`).

        Grid: pole set slowest, then eta, phi, speed. Random: point ``i`` from its own stream
        (:func:`auvcli.study.points.random_points`), so the table does not depend on any split.
        """
        from auvcli.study.points import grid, random_points

        if self.mode == "random":
            pts = random_points({"pole2": self.pole2_bounds, "pole3": self.pole3_bounds, "eta": self.eta_bounds,
                                 "phi": self.phi_bounds, "speed_mps": self.speed_bounds}, self.points, self.seed)
            pts.insert(0, "pole1", 0.0)
            return pts[list(POINT_COLUMNS)]
        g = grid({"pole_set": list(range(len(self.pole_sets))), "eta": list(self.eta), "phi": list(self.phi),
                  "speed_mps": list(self.speeds)})
        sets = [self.pole_sets[int(k)] for k in g["pole_set"]]
        import pandas as pd

        out = pd.DataFrame({f"pole{j + 1}": [float(s[j]) for s in sets] for j in range(3)})
        for c in ("eta", "phi", "speed_mps"):
            out[c] = g[c].to_numpy(float)
        return out
