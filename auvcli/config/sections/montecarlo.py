"""The ``[montecarlo]`` config section: what is uncertain, and by how much.

Layout (every key optional; SI unless the unit is in the name)::

    [montecarlo]
    samples = 1000
    seed = 1
    speed_mps = 0.75
    switching = "tanh"                 # law under test: tanh | sign
    distribution = "uniform"           # uniform: +-spread; normal: spread = 1 sigma
    heading_tolerance_deg = 0.5        # success: |final heading error| below this ...
    max_saturation_fraction = 0.2      # ... and rudder saturated for less than this share
    baseline_heading_poles = [-0.05, -0.06]  # linear baseline -K x - k_i int(e_psi): its two extra poles, 1/s
    current_speed_max_mps = 0.1        # ocean current: uniform speed in [0, max], random direction
    initial_heading_error_deg = 5.0    # uniform in [-x, +x] on top of the course command

    [montecarlo.spread]                # relative spread of each group (0.2 = +-20 %)
    surge = 0.2
    sway = 0.2
    heave = 0.2
    roll = 0.2
    pitch = 0.2
    yaw = 0.2
    mass = 0.05
    inertia = 0.1
"""

from __future__ import annotations

import math
from pathlib import Path

from auvcli.config.reader import Table

# The spec type lives with the library (auvcli.montecarlo.spec); this module parses into it.
from auvcli.montecarlo.spec import GROUPS, MonteCarloSection

__all__ = ["GROUPS", "MonteCarloSection", "read_montecarlo"]


def _heading_poles(t: Table, default: tuple[float, float]) -> tuple[float, float]:
    p = t.numbers("baseline_heading_poles", list(default), length=2, ge=-10.0, lt=0.0)
    if p[0] == p[1]:
        raise t.error("baseline_heading_poles", f"value {list(p)} not allowed: the two poles must differ")
    return (float(p[0]), float(p[1]))


def read_montecarlo(t: Table, base: Path) -> MonteCarloSection:
    """Read ``[montecarlo]``; defaults for absent keys, errors for unknown ones."""
    d = MonteCarloSection()
    sp = t.table("spread")
    spread = tuple((g, sp.number(g, d.spread_of(g), ge=0.0, lt=1.0)) for g in GROUPS)
    sp.finish()
    out = MonteCarloSection(
        samples=t.integer("samples", d.samples, ge=1, le=1_000_000),
        seed=t.integer("seed", d.seed, ge=0, le=2**63 - 1),
        speed=t.number("speed_mps", d.speed, gt=0.0, le=10.0),
        switching=t.string("switching", d.switching, choices=("tanh", "sign")),
        distribution=t.string("distribution", d.distribution, choices=("uniform", "normal")),
        heading_tolerance=math.radians(t.number("heading_tolerance_deg", 0.5, gt=0.0, le=90.0)),
        max_saturation_fraction=t.number("max_saturation_fraction", d.max_saturation_fraction,
                                         ge=0.0, le=1.0),
        baseline_heading_poles=_heading_poles(t, d.baseline_heading_poles),
        current_speed_max=t.number("current_speed_max_mps", d.current_speed_max, ge=0.0, le=5.0),
        initial_heading_error=math.radians(t.number("initial_heading_error_deg", 5.0, ge=0.0,
                                                    le=180.0)),
        spread=spread,
    )
    t.finish()
    return out
