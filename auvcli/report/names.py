"""One name (and one unit) per quantity, for figures, tables and the terminal.

Every axis label, legend entry and table header of the reports takes its words from
:data:`QUANTITIES`, so the same quantity is never called "course" in one figure and
"heading" in the next. :func:`label` gives the matplotlib form (mathtext allowed),
:func:`text` the plain-text form (terminal, CSV notes), :func:`html` the HTML form.

==========================  ==========================================  =====================
key                         name                                        unit
==========================  ==========================================  =====================
``t``                       time t                                      s
``psi``                     heading ψ                                   deg
``psi_d``                   commanded course ψ_d                        deg
``rudder``                  rudder angle δr                             deg
``speed``                   speed u0                                    m/s
``surge``                   surge speed u                               m/s
``sigma``                   sliding variable σ                          mixed units, Sᵀx
``eta``                     reaching rate η                             σ-units/s
``switching_gain``          switching gain g = -η/(Sᵀb)                 rad
...                         (see the table in the source)
==========================  ==========================================  =====================

σ = Sᵀx_err adds m/s (sway v), rad/s (yaw rate r) and rad (heading error), so it has no
single unit; η (the reaching rate, dσ/dt) is given in "σ-units per second".
"""

from __future__ import annotations

import dataclasses
import html as _html

__all__ = ["Quantity", "QUANTITIES", "label", "text", "html", "unit", "count", "LEGEND_FONTSIZE"]

#: Font size of every legend in the report figures, pt (never below 8).
LEGEND_FONTSIZE = 8.5


@dataclasses.dataclass(frozen=True)
class Quantity:
    """A named physical quantity.

    Attributes
    ----------
    name : str
        Words, e.g. ``"heading"``.
    symbol : str
        Plain-text (Unicode) symbol, e.g. ``"ψ"``; may be empty.
    math : str
        Matplotlib mathtext symbol, e.g. ``r"$\\psi$"``; empty: use ``symbol``.
    unit : str
        Unit, e.g. ``"deg"``; ``"-"`` for a pure number.
    """

    name: str
    symbol: str
    math: str
    unit: str


_Q = Quantity
#: The naming table: key -> quantity.
QUANTITIES: dict[str, Quantity] = {
    "t": _Q("time", "t", "", "s"),
    "psi": _Q("heading", "ψ", r"$\psi$", "deg"),
    "psi_d": _Q("commanded course", "ψ_d", r"$\psi_d$", "deg"),
    "heading_error": _Q("heading error", "ψ − ψ_d", r"$\psi - \psi_d$", "deg"),
    "heading_error_final": _Q("final heading error", "ψ − ψ_d", r"$\psi - \psi_d$", "deg"),
    "abs_heading_error_final": _Q("|final heading error|", "|ψ − ψ_d|", r"$|\psi - \psi_d|$", "deg"),
    "rudder": _Q("rudder angle", "δr", r"$\delta_r$", "deg"),
    "speed": _Q("speed", "u0", r"$u_0$", "m/s"),
    "surge": _Q("surge speed", "u", r"$u$", "m/s"),
    "current_speed": _Q("ocean current speed", "", "", "m/s"),
    "sigma": _Q("sliding variable", "σ", r"$\sigma$", "mixed units, Sᵀx"),
    "switching_function": _Q("switching function", "", "", "-"),
    "eta": _Q("reaching rate", "η", r"$\eta$", "σ-units/s"),
    "switching_gain": _Q("switching gain", "g = -η/(Sᵀb)", r"$g = -\eta/(S^\top b)$", "rad"),
    "K": _Q("state feedback", "K", r"$K$", "rad per unit of state"),
    "S": _Q("sliding-surface vector", "S", r"$S$", "unit vector, -"),
    "pole_re": _Q("real part of the pole", "Re p", r"$\mathrm{Re}\,p$", "1/s"),
    "pole_mismatch": _Q("numeric / analytic − 1", "", "", "%"),
    "settling_time": _Q("settling time", "", "", "s"),
    "reaching_time": _Q("reaching time", "", "", "s"),
    "reaching_bound": _Q("reaching-time bound", "|σ0|/η", r"$|\sigma_0|/\eta$", "s"),
    "overshoot": _Q("overshoot", "", "", "deg"),
    "saturation_fraction": _Q("rudder saturation", "", "", "fraction of the run"),
    "rudder_tv": _Q("rudder total variation", "Σ|Δδr|", r"$\Sigma|\Delta\delta_r|$", "rad"),
    "rudder_reversals": _Q("rudder-rate reversals", "", "", "count over the run"),
    "control_energy": _Q("control energy", "∫δr² dt", r"$\int \delta_r^2\,dt$", "rad² s"),
    "samples": _Q("samples", "", "", "count"),
    # Delta f = M^-1 (Y, N) in the yaw plane: m/s^2 (sway) and rad/s^2 (yaw); compared with eta in eq. 22
    "delta_f": _Q("equivalent yaw-plane disturbance", "‖Δf‖", r"$\|\Delta f\|$", "σ-units/s: m/s² and rad/s² mixed"),
}


def unit(key: str) -> str:
    """The unit of quantity ``key`` (``"-"`` for a pure number)."""
    return QUANTITIES[key].unit


def _join(name: str, sym: str, u: str | None) -> str:
    s = f"{name} {sym}".strip()
    return s if u is None else f"{s} ({u})"


def label(key: str, *, symbol: bool = True, with_unit: bool = True, suffix: str = "") -> str:
    """Matplotlib axis label of ``key``: ``"heading $\\psi$ (deg)"``.

    Parameters
    ----------
    key : str
        Key of :data:`QUANTITIES`.
    symbol : bool
        Include the symbol.
    with_unit : bool
        Append the unit in parentheses.
    suffix : str
        Words inserted after the symbol, before the unit (e.g. ``", settled runs only"``).
    """
    q = QUANTITIES[key]
    sym = (q.math or q.symbol) if symbol else ""
    return _join(q.name, sym, None) + suffix + (f" ({q.unit})" if with_unit else "")


def text(key: str, *, symbol: bool = True, with_unit: bool = True) -> str:
    """Plain-text label of ``key`` (terminal, CSV notes): ``"heading ψ (deg)"``; parameters as :func:`label`."""
    q = QUANTITIES[key]
    return _join(q.name, q.symbol if symbol else "", q.unit if with_unit else None)


def html(key: str, *, symbol: bool = True, with_unit: bool = True) -> str:
    """HTML label of ``key`` (escaped; the unit in parentheses does not wrap); parameters as :func:`label`."""
    q = QUANTITIES[key]
    base = _html.escape(_join(q.name, q.symbol if symbol else "", None))
    if not with_unit:
        return base
    return f"{base} <span class=\"num\">({_html.escape(q.unit)})</span>"


def count(n: int, noun: str, plural: str | None = None) -> str:
    """``n`` and the noun in the right number: ``count(1, "point")`` -> ``"1 point"``, ``count(3, "point")`` ->
    ``"3 points"``.

    Parameters
    ----------
    n : int
    noun : str
        Singular form.
    plural : str, optional
        Plural form (default ``noun + "s"``).
    """
    return f"{n} {noun if n == 1 else (plural or noun + 's')}"


def law_title(law: str) -> str:
    """A law's name in tables and legends: a shipped law in capitals (``SMC``), a user's law as its Name
    (``HeadingPD``; names differ from the shipped ones but for case, :mod:`auvcli.control.user_laws`)."""
    from auvcli.control.laws import LAWS

    return str(law).upper() if str(law) in LAWS else str(law)


def cell(x: float, width: int, fmt: str, missing: str = "-") -> str:
    """A number as a right-aligned plain-text table cell of ``width`` characters: ``fmt`` when it fits, else
    fewer significant digits (``637155.6058`` in a 9-wide ``.4f`` column -> ``6.372e+05``); ``missing`` for
    NaN (a run that never settled, a quantity not computed), so a column never holds ``nan``.

    Parameters
    ----------
    x : float
    width : int
        Column width, characters.
    fmt : str
        Preferred format spec, e.g. ``".4f"``.
    missing : str
        Text of a NaN.

    Returns
    -------
    str
    """
    x = float(x)
    if x != x:
        return f"{missing:>{width}}"
    s = format(x, fmt)
    for p in range(4, 0, -1):  # too wide: shorter, in significant digits
        if len(s) <= width:
            break
        s = format(x, f".{p}g")
    return f"{s:>{width}}"


def vehicle_fields(config) -> dict:
    """The fields naming the vehicle in a written JSON (as in the command's ``--json``): ``vehicle`` (the
    registered model) and ``vehicle_title`` (its file's ``[source] name``); none without a config."""
    v = getattr(config, "vehicle", None)
    return {} if v is None else {"vehicle": v.model, "vehicle_title": v.title}


def vehicle_title(config) -> str:
    """The vehicle's title (its file's ``[source] name``) of a loaded config or of a provenance record's
    ``config`` (:func:`auvcli.vehicle.models.title_of`); ``""`` without a config."""
    if isinstance(config, dict):
        from auvcli.vehicle.models import title_of

        return title_of(config)
    v = getattr(config, "vehicle", None)
    return "" if v is None else v.title
