"""The ``[study]`` config section: a grid or random search over sliding-mode design inputs.

Layout (every key optional; SI unless the unit is in the name)::

    [study]
    mode = "grid"                  # grid: the full factorial of [study.grid]; random: [study.random]
    mc_samples = 20                # Monte Carlo samples per point for the success rate (0: none);
                                   # uncertainty and success criteria from [montecarlo]
    mc_seed = 1                    # the same samples for every point (common random numbers)

    [study.grid]
    poles = [[0.0, -0.41, -0.42]]  # pole sets, 1/s: each exactly one 0, the others < 0 and distinct
    eta = [0.002]                  # reaching-law gains eta (constant over the point's speed)
    phi = [0.01]                   # boundary-layer thicknesses
    speeds_mps = [1.0]             # design and trim speeds

    [study.random]
    points = 20
    seed = 1
    pole2 = [-1.0, -0.2]           # [low, high] of the second and third pole, 1/s (the first is 0)
    pole3 = [-1.0, -0.2]
    eta = [0.0005, 0.005]          # [low, high]
    phi = [0.002, 0.05]
    speed_mps = [0.6, 1.8]

The design model (numeric or analytic) and ``delta_f_bound`` come from ``[design]``; the
manoeuvre every point flies from ``[simulation]``.
"""

from __future__ import annotations

from pathlib import Path

from auvcli.config.reader import Table, check_number
from auvcli.errors import AuvcliError
from auvcli.study.spec import MODES, StudySection

__all__ = ["MAX_POINTS", "MAX_MC_SAMPLES", "StudySection", "read_study"]

#: Largest number of points of a study.
MAX_POINTS = 100_000
#: Largest number of Monte Carlo samples per point.
MAX_MC_SAMPLES = 10_000
_SPEED = {"gt": 0.0, "le": 10.0}


def _pole_sets(t: Table, default) -> tuple[tuple[float, float, float], ...]:
    from auvcli.control.smc import validate_poles

    value = t._get("poles", [list(p) for p in default], False)
    if not isinstance(value, list) or not value or not all(isinstance(v, list) for v in value):
        raise t.error("poles", f"expected an array of pole sets such as [[0.0, -0.4, -0.5]], got {value!r}"[:160])
    sets = []
    for i, ps in enumerate(value):
        key = f"poles[{i}]"
        if len(ps) != 3:
            raise t.error(key, f"expected 3 poles, got {len(ps)}")
        p = tuple(check_number(v, t.file, f"{t.key(key)}[{j}]") for j, v in enumerate(ps))
        try:
            validate_poles(p)
        except AuvcliError as exc:
            msg = str(exc)
            raise t.error(key, msg.split(": ", 1)[1] if msg.startswith("poles: ") else msg) from None
        sets.append(p)
    return tuple(sets)


def _bounds(t: Table, name: str, default: tuple[float, float], **rng) -> tuple[float, float]:
    lo, hi = t.numbers(name, list(default), length=2, **rng)
    if lo > hi:
        raise t.error(name, f"value [{lo:g}, {hi:g}] not allowed: need [low, high] with low <= high")
    return (float(lo), float(hi))


def _values(t: Table, name: str, default: tuple[float, ...], **rng) -> tuple[float, ...]:
    v = t.numbers(name, list(default), min_length=1, max_length=1000, **rng)
    if len(set(v)) != len(v):
        raise t.error(name, f"values must be distinct, got {list(v)}")
    return tuple(float(x) for x in v)


def read_study(t: Table, base: Path) -> StudySection:
    """Read and validate ``[study]`` (defaults for an empty table)."""
    from auvcli.trim import MAX_SPEED, MIN_SPEED

    d = StudySection()
    mode = t.string("mode", d.mode, choices=MODES)
    mc = t.integer("mc_samples", d.mc_samples, ge=0, le=MAX_MC_SAMPLES)
    mc_seed = t.integer("mc_seed", d.mc_seed, ge=0, le=2**63 - 1)
    speed_rng = {"ge": MIN_SPEED, "le": MAX_SPEED}
    g = t.table("grid")
    pole_sets = _pole_sets(g, d.pole_sets)
    eta = _values(g, "eta", d.eta, gt=0.0, le=10.0)
    phi = _values(g, "phi", d.phi, gt=0.0, le=10.0)
    speeds = _values(g, "speeds_mps", d.speeds, **speed_rng)
    g.finish()
    r = t.table("random")
    points = r.integer("points", d.points, ge=1, le=MAX_POINTS)
    seed = r.integer("seed", d.seed, ge=0, le=2**63 - 1)
    p2 = _bounds(r, "pole2", d.pole2_bounds, ge=-100.0, lt=0.0)
    p3 = _bounds(r, "pole3", d.pole3_bounds, ge=-100.0, lt=0.0)
    eb = _bounds(r, "eta", d.eta_bounds, gt=0.0, le=10.0)
    fb = _bounds(r, "phi", d.phi_bounds, gt=0.0, le=10.0)
    sb = _bounds(r, "speed_mps", d.speed_bounds, **speed_rng)
    r.finish()
    out = StudySection(mode, pole_sets, eta, phi, speeds, points, seed, p2, p3, eb, fb, sb, mc, mc_seed)
    if mode == "grid" and out.n_points > MAX_POINTS:
        raise t.error("grid", f"{out.n_points} points (poles x eta x phi x speeds_mps = {len(pole_sets)} x "
                              f"{len(eta)} x {len(phi)} x {len(speeds)}): at most {MAX_POINTS} allowed")
    t.finish()
    return out


def study_section(config) -> StudySection:
    """The ``[study]`` of a loaded config, refused when the config has none.

    The paper config has no ``[study]``; its defaults would be a one-point study, which is never
    what was meant (``auvcli study`` on the paper config used to run one point, exit 0).

    Parameters
    ----------
    config : Config

    Returns
    -------
    StudySection

    Raises
    ------
    ConfigError
        One line naming the config and ``study.toml``.
    """
    from auvcli.errors import ConfigError

    if "study" not in config.raw:
        hint = ("--config study.toml" if Path("study.toml").is_file()
                else "--config study.toml after `auvcli init` (configs/study.toml in a source checkout)")
        raise ConfigError(config.display_path, "study", f"no [study] section: name a design-study config, e.g. {hint}")
    return config.section("study")
