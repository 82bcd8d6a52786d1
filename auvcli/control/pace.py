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
(k of them) and omega_asked that of the k fastest non-zero requested poles. :func:`paced` scales
the requested poles by s (the same shape, a faster time scale); the design spec's eta (1/s) and
the integral pole scale with them, so the boundary layer eta / lambda and the reaching time
relative to the poles stay as asked. s = 1 (the NPS AUV II's planes on the example mission, and
the REMUS 100's yaw plane, whose slow sway mode -0.05 1/s keeps its mean below the asked poles)
leaves every value untouched, bit for bit.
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


def paced(values: Sequence[complex], s: float) -> tuple:
    """``values`` times ``s`` (poles, 1/s); the same tuple when s == 1 (bit for bit)."""
    return tuple(values) if s == 1.0 else tuple(v * s for v in values)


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

    red = lm.dive_reduced()
    s = {"yaw": pace_factor(lm.yaw().A, ap.yaw_poles), "depth": pace_factor(red.A, ap.depth_poles),
         "heading_pid": pace_factor(lm.yaw().A, ap.heading_pid_poles),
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
