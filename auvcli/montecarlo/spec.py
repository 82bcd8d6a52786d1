"""The Monte Carlo study's spec (parsed from ``[montecarlo]`` by :mod:`auvcli.config.sections.montecarlo`)."""

from __future__ import annotations

import dataclasses
import math

#: Most samples of one call (``--samples`` / ``samples``).
MAX_SAMPLES = 1_000_000
#: Largest random seed (``--seed`` / ``seed``; a NumPy seed is any integer >= 0, kept to int64).
MAX_SEED = 2**63 - 1

#: Parameter groups with their own relative spread.
GROUPS = ("surge", "sway", "heave", "roll", "pitch", "yaw", "mass", "inertia")


@dataclasses.dataclass(frozen=True)
class MonteCarloSection:
    """The ``[montecarlo]`` section (SI inside; see the module docstring for the keys)."""

    samples: int = 1000
    seed: int = 1
    speed: float = 0.75
    switching: str = "tanh"
    distribution: str = "uniform"
    heading_tolerance: float = math.radians(0.5)
    max_saturation_fraction: float = 0.2
    baseline_heading_poles: tuple[float, float] = (-0.05, -0.06)
    current_speed_max: float = 0.1
    initial_heading_error: float = math.radians(5.0)
    spread: tuple[tuple[str, float], ...] = tuple(
        (g, 0.05 if g == "mass" else 0.1 if g == "inertia" else 0.2) for g in GROUPS)

    def spread_of(self, group: str) -> float:
        """Relative spread of a parameter group."""
        return dict(self.spread)[group]

    def not_applied(self, quantities: tuple[tuple[str, str], ...]) -> dict:
        """``{"spread_not_applied": [...]}``: the groups given a spread that the vehicle model has no quantity
        in (``quantities``: its (quantity, group) spread; the REMUS 100 has no ``inertia`` quantity, its inertia
        follows the spheroid's mass density), so a report does not claim an uncertainty that was not flown;
        ``{}`` when there is none."""
        groups = {g for _, g in quantities}
        missing = [g for g, v in self.spread if v > 0 and g not in groups]
        return {"spread_not_applied": missing} if missing else {}


def check_overrides(*, samples: object = None, seed: object = None, name: str = "") -> dict:
    """``samples`` and ``seed`` overrides checked (``None``: not given): the changes of the section.

    Parameters
    ----------
    samples, seed : int or None
    name : str
        Prefix of the argument names in the messages (``"--"`` for the CLI options).

    Returns
    -------
    dict
        ``{"samples": ..., "seed": ...}`` for the values given.

    Raises
    ------
    auvcli.errors.UsageError
        Not an integer, or out of range (``samples`` 1 .. MAX_SAMPLES, ``seed`` 0 .. 2**63 - 1).
    """
    from auvcli.guards import check_int

    changes: dict = {}
    if samples is not None:
        changes["samples"] = check_int(samples, f"{name}samples", 1, MAX_SAMPLES)
    if seed is not None:
        changes["seed"] = check_int(seed, f"{name}seed", 0, MAX_SEED, hi_text="2**63 - 1")
    return changes


def check_mode(autopilot: str, *, switching: object = None, ideal_sensors: bool = False, name: str = "") -> None:
    """Refuse an option the chosen Monte Carlo does not use (instead of ignoring it silently).

    Parameters
    ----------
    autopilot : {"yaw", "coupled"}
        Already checked.
    switching : str or None
        ``--switching`` (``None``: not given): which yaw-only law's worst samples ``worst.csv`` lists.
    ideal_sensors : bool
        ``--ideal-sensors``: only the coupled Monte Carlo flies measured signals.
    name : str
        Prefix of the argument names in the messages (``"--"`` for the CLI options).

    Raises
    ------
    auvcli.errors.UsageError
        ``ideal_sensors`` without ``autopilot = "coupled"``; ``switching`` with it.
    """
    from auvcli.errors import UsageError

    if ideal_sensors and autopilot != "coupled":
        raise UsageError(f"{name}ideal{'-' if name else '_'}sensors: allowed only with {name}autopilot coupled "
                         "(the yaw Monte Carlo flies the true state: [sensors] do not apply to it)")
    if switching is not None and autopilot == "coupled":
        raise UsageError(f"{name}switching: not allowed with {name}autopilot coupled (it flies sign and tanh, and "
                         "the ismc / sta of [autopilot] switching, on the same samples; the option picks the law of "
                         "the yaw Monte Carlo's worst.csv)")
