"""A plane's requested closed loop is never slower than the vehicle's own modes: the pace factor.

Pole placement puts the closed-loop poles where they are asked for. When the poles asked for are
slower than the plane's own open-loop modes, the gain has to *remove* the vehicle's own stiffness
and damping (positive feedback: the REMUS 100's pitch mode, omega_n = 0.90 rad/s at 1.5 m/s from
its hydrostatic restoring z_G W, against the example mission's depth poles -0.3, -0.35 1/s chosen
for the 5.3 m NPS AUV II, whose pitch modes are -0.09 and -0.71 1/s). Then the pitch-angle gain
K_theta changes sign: the linear part of the sliding-mode law no longer holds the reference pitch
(the pitch feed-forward's restoring moment is left to the switching term, whose fin authority
g = eta / |S^T b| is 8x smaller on the REMUS 100's more effective stern plane), and the pitch PID's
static response theta / theta_d is negative until its integrator catches up, so the depth loop
around it diverges.

:func:`pace_factor` measures this on the plane's own linearisation:

    s = max(1, omega_open / omega_asked),

omega_open the geometric mean of the magnitudes of the plane's non-zero open-loop eigenvalues
(k of them) and omega_asked that of the k fastest non-zero requested poles. The plane's modes are
those the laws act on (:func:`acted_on`): a passenger's mode (:mod:`auvcli.control.passenger`, the
REMUS 100's sway, -0.0006 1/s at 1.5 m/s) is left where it is by every design, so it is no stiffness
the gain could remove and does not count (counted, it pulled the REMUS 100's yaw mean to
(1.0 * 0.0006)^(1/2) = 0.024 1/s, s = 1, and the heading laws removed 58 % of its yaw damping
a_rr = -1.0 1/s to place -0.42). :func:`paced` scales the requested poles by s (the same shape, a
faster time scale); the design spec's eta (1/s) and the integral pole scale with them, so the
boundary layer eta / lambda and the reaching time relative to the poles stay as asked. s = 1 (the
NPS AUV II's planes on the example mission) leaves every value untouched, bit for bit; the REMUS 100's
yaw plane (r, psi) gets s = |a_rr| / 0.42 = 2.38 (sliding modes) and |a_rr| / 0.5 = 2.0 (heading PID).
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

#: Eigenvalues below this magnitude (1/s) are integrators of the plane (psi, z), not modes.
ZERO_MODE = 1e-9


def pace_factor(A: np.ndarray, poles: Sequence[complex]) -> float:
    """s = max(1, omega_open / omega_asked) over the operating points of a plane model.

    Parameters
    ----------
    A : ndarray, (N, n, n)
        The plane's open-loop state matrices (one per operating point).
    poles : sequence of complex
        The requested closed-loop poles (zeros and any extra integrator pole allowed).

    Returns
    -------
    float
        The largest factor over the N operating points (>= 1; exactly 1.0 when no point is slower).
    """
    asked = np.sort(np.abs(np.asarray(poles, complex)))[::-1]
    asked = asked[asked > ZERO_MODE]
    s = 1.0
    for Ai in np.asarray(A, float).reshape(-1, *np.shape(A)[-2:]):
        ev = np.abs(np.linalg.eigvals(Ai))
        ev = ev[ev > ZERO_MODE]
        k = min(len(ev), len(asked))
        if k == 0:
            continue
        ratio = float(np.exp(np.mean(np.log(ev)) - np.mean(np.log(asked[:k]))))
        s = max(s, ratio)
    return s


def acted_on(plane) -> np.ndarray:
    """The plane's A on the states the laws act on: without its passengers (:mod:`auvcli.control.passenger`),
    whose modes every design leaves as they are (the REMUS 100's sway: its yaw plane counts r alone).

    Parameters
    ----------
    plane : LinearModel
        A plane model (its tracked state psi or z).

    Returns
    -------
    ndarray, (N, n_F, n_F)
    """
    from auvcli.control import passenger

    A = np.asarray(plane.A, float)
    cut = passenger.split(A, passenger.tracked_of(plane.states))
    return A if cut is None else A[:, list(cut.feed)][:, :, list(cut.feed)]


def paced(values: Sequence[complex], s: float) -> tuple:
    """``values`` times ``s`` (poles, 1/s); the same tuple when s == 1 (bit for bit)."""
    return tuple(values) if s == 1.0 else tuple(v * s for v in values)


def pace_spec(spec, plane) -> tuple:
    """A sliding-mode design spec with its poles and eta paced on the plane model it is designed on.

    Parameters
    ----------
    spec : DesignSpec
        The asked design (:class:`auvcli.control.spec.DesignSpec`).
    plane : LinearModel
        The plane model at the design's speeds (the largest factor over them counts).

    Returns
    -------
    tuple
        ``(spec, s)``: ``spec`` itself when s == 1 (bit for bit), else the poles times s and the eta rule's
        reference times s (the boundary layer eta / lambda as asked).
    """
    import dataclasses

    s = pace_factor(acted_on(plane), spec.poles)
    if s == 1.0:
        return spec, s
    eta = dataclasses.replace(spec.eta, ref=spec.eta.ref * s)
    return dataclasses.replace(spec, poles=paced(spec.poles, s), eta=eta), s


def pace_autopilot(ap, lm) -> tuple:
    """The follow autopilot's spec with each plane's poles paced on the vehicle's own linearisation.

    Parameters
    ----------
    ap : AutopilotSpec
        ``[mission.autopilot]`` (:class:`auvcli.mission.spec.AutopilotSpec`).
    lm : LinearModel
        The full linear model at the missions' cruise trims.

    Returns
    -------
    tuple
        ``(ap, factors)``: the spec with the paced poles, eta and integral poles (``ap`` itself when
        every factor is 1), and the factor of each design, ``{"yaw", "depth", "heading_pid", "pitch_pid"}``.
    """
    import dataclasses

    red, yaw = lm.dive_reduced(), acted_on(lm.yaw())
    s = {"yaw": pace_factor(yaw, ap.yaw_poles), "depth": pace_factor(acted_on(red), ap.depth_poles),
         "heading_pid": pace_factor(yaw, ap.heading_pid_poles),
         "pitch_pid": pace_factor(red.subsystem(("q", "theta"), red.inputs).A, ap.pitch_pid_poles)}
    if all(v == 1.0 for v in s.values()):
        return ap, s
    ch = {"heading_pid_poles": paced(ap.heading_pid_poles, s["heading_pid"]),
          "pitch_pid_poles": paced(ap.pitch_pid_poles, s["pitch_pid"])}
    for plane in ("yaw", "depth"):
        k, tune = s[plane], getattr(ap, f"{plane}_laws")
        ch[f"{plane}_poles"] = paced(getattr(ap, f"{plane}_poles"), k)
        ch[f"{plane}_eta"] = getattr(ap, f"{plane}_eta") * k if k != 1.0 else getattr(ap, f"{plane}_eta")
        ch[f"{plane}_laws"] = tune if k == 1.0 else dataclasses.replace(tune, integral_pole=tune.integral_pole * k)
    return dataclasses.replace(ap, **ch), s
