"""The follow page's sliding-mode design text as flown (the pace and the boundary-layer rule may change
what the config asked for)."""

from __future__ import annotations


def flown_design(designs: dict, plane: str, poles, eta: float) -> str:
    """The smc plane's poles and eta as flown; when the pace (:mod:`auvcli.control.pace`) scaled them, the
    flown values and then the configured ones (a vehicle faster than the asked poles flies faster ones)."""
    rec = designs.get("smc", {}).get(plane) or {}
    flown_p, flown_eta = rec.get("poles", list(poles)), rec.get("eta", eta)
    text = f"poles {list(poles)}, &eta; {eta:g}"
    if list(flown_p) == list(poles) and flown_eta == eta:
        return text
    return (f"poles [{', '.join(f'{p:.3g}' for p in flown_p)}], &eta; {flown_eta:.3g} (paced to the vehicle's own "
            f"modes; configured {text})")


def flown_phi(designs: dict, plane: str, configured: float) -> str:
    """The smc plane's boundary layer as flown (the rule's phi, and the configured one when they differ)."""
    bl = (designs.get("smc", {}).get(plane) or {}).get("boundary_layer") or {}
    phi = bl.get("phi", configured)
    return f"{phi:.3g}" + (f" ({bl.get('rule')} rule; configured {configured:g})" if phi != configured else "")
