"""Per-run scenario profiles as a config gives them: a course command and a disturbance (SI).

Plain frozen data, checked on construction; :mod:`auvcli.simulate.scenario` turns them into the padded
batch arrays the engine evaluates (and re-exports them). Reading a ``[simulation]`` section needs only
this module.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Sequence

DISTURBANCE_KINDS = ("none", "constant", "step", "sinusoid")


@dataclasses.dataclass(frozen=True)
class CourseProfile:
    """A piecewise-constant heading command for one run (SI: s, rad).

    Attributes
    ----------
    times_s : tuple of float
        Times at which the command changes (ascending).
    headings_rad : tuple of float
        The commanded heading from each time on.
    """

    times_s: tuple[float, ...] = (5.0,)
    headings_rad: tuple[float, ...] = (math.radians(30.0),)

    def __post_init__(self) -> None:
        if len(self.times_s) != len(self.headings_rad):
            raise ValueError("course: times and headings differ in length")
        if any(b < a for a, b in zip(self.times_s, self.times_s[1:], strict=False)):
            raise ValueError("course: times must be ascending")

    @classmethod
    def from_degrees(cls, entries: Sequence[tuple[float, float]]) -> CourseProfile:
        """From ``[(time_s, heading_deg), ...]``."""
        return cls(tuple(float(t) for t, _ in entries), tuple(math.radians(h) for _, h in entries))


@dataclasses.dataclass(frozen=True)
class DisturbanceProfile:
    """A bounded sway-force / yaw-moment disturbance for one run.

    Attributes
    ----------
    kind : str
        ``none``, ``constant`` (from t = 0), ``step`` (from ``start_s``) or ``sinusoid``
        (``sin(2 pi t / period_s + phase)`` from t = 0).
    sway_force_N, yaw_moment_Nm : float
        Magnitude (amplitude for the sinusoid), N and N m.
    start_s : float
        Onset of the step, s.
    period_s : float
        Period of the sinusoid, s.
    phase_rad : float
        Phase of the sinusoid, rad.
    """

    kind: str = "none"
    sway_force_N: float = 0.0
    yaw_moment_Nm: float = 0.0
    start_s: float = 0.0
    period_s: float = 20.0
    phase_rad: float = 0.0

    def __post_init__(self) -> None:
        if self.kind not in DISTURBANCE_KINDS:
            raise ValueError(f"disturbance kind {self.kind!r} not one of {DISTURBANCE_KINDS}")
        if not self.period_s > 0:
            raise ValueError("disturbance period must be > 0")
