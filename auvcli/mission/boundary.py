"""The boundary layer phi of a sliding-mode plane, chosen by a stated rule (``follow``'s autopilots).

Inside the boundary layer |sigma| < phi the law u = u_eq + g tanh(sigma / phi), g = -eta / (S^T b), is
linear: on the design model sigma_dot = -(eta / phi) sigma, so the boundary layer is one more closed-loop
pole, at -eta / phi, beside the n - 1 poles of the sliding surface (Slotine & Li 1991, *Applied
Nonlinear Control*, sec. 7.2, the "balance condition": the boundary layer's bandwidth eta / phi equal
to the surface's lambda). A faster layer is a high-gain loop: with the sensors' noise, the
navigation filter's lag and the fin lag it turns noise into fin motion (measured on the example
mission at phi = 0.01: rudder total variation 374 rad against the PID's 16). The rule:

    phi = max(phi_spec,  eta / lambda,  c sigma_noise)

- ``eta / lambda``: the balance condition with lambda the slowest surface pole's magnitude (the
  smallest |Re p| over the design poles but the one at 0, the sigma direction; for ``ismc`` the
  integral pole is one of them): the layer is no faster than the slowest sliding dynamics it
  serves. It also keeps eta / phi below a third of the loop's unmodelled lag bandwidth
  1 / (tau_filter + tau_fin) (Slotine & Li's lambda <= lambda_A / 3), printed as a check.
- ``c sigma_noise``: the noise floor, sigma_noise = (sum_j S_j^2 var_j)^(1/2) with var_j the variance
  of the measured (filtered) error e_j (:func:`measured_variances`), c = :data:`NOISE_FACTOR`: the
  noise stays in the linear part of tanh (|sigma_noise| / phi <= 1 / c), so it does not switch.
- ``phi_spec``: the configured value (``<plane>_phi``), a lower bound.

``reproduce-paper`` and ``design`` keep the paper's phi (the rule is ``follow``'s, selectable with
``[mission.autopilot] boundary_layer = "fixed"``).
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Sequence

import numpy as np

#: c of the noise floor c sigma_noise (3 sigma of the noise inside the linear part of tanh).
NOISE_FACTOR = 3.0
#: Rules of ``[mission.autopilot] boundary_layer``.
RULES = ("balance", "fixed")


def slowest_pole(poles: Sequence) -> float:
    """lambda = the smallest |Re p| over the poles but those at 0 (1/s; inf when there is none).

    Parameters
    ----------
    poles : sequence of complex or float
    """
    mags = [abs(complex(p).real) for p in poles if abs(complex(p)) > 1e-12]
    return min(mags) if mags else math.inf


def _lowpass(a: float) -> float:
    """var(y) / var(x) of y_k = y_{k-1} + a (x_k - y_{k-1}) on white x: a / (2 - a)."""
    return a / (2.0 - a)


def _complementary(a: float, meas_var: float, rate_var_step: float) -> float:
    """Variance of the complementary filter's error: e_k = (1 - a) (e_{k-1} + w_k) + a n_k with var n =
    ``meas_var`` and var w = ``rate_var_step`` (the rate's noise integrated over one sample):
    ((1 - a)^2 var w + a^2 var n) / (a (2 - a))."""
    return ((1.0 - a) ** 2 * rate_var_step + a * a * meas_var) / (a * (2.0 - a))


def measured_variances(sensors, dt: float) -> dict[str, float]:
    """Variance of each measured error the planes read (``r``, ``q``, ``psi``, ``theta``, ``z``, and ``v``:
    the water-relative sway), after the navigation filter when ``sensors.filter`` (white noise per sample
    at each sensor's own rate: the filter's coefficient taken per sensor sample; biases excluded: they are
    constant and do not switch the law). Zero without sensors.

    Parameters
    ----------
    sensors : SensorsSpec or None
    dt : float
        Loop step, s.

    Returns
    -------
    dict
        State name -> variance (SI squared).
    """
    names = ("v", "r", "psi", "q", "theta", "z")
    if sensors is None or not sensors.enabled:
        return dict.fromkeys(names, 0.0)
    from auvcli.simulate.blocks.nav_filter import coefficient

    s = sensors
    gyro, att, depth = s.rate_noise ** 2, s.attitude_noise ** 2, s.depth_noise ** 2
    water = s.dvl_water_noise ** 2  # the water-relative sway is the water track's (bottom - (bottom - water))
    if not s.filter:
        return {"v": water, "r": gyro, "q": gyro, "psi": att, "theta": att, "z": depth}
    h_ahrs = max(dt, 1.0 / s.ahrs_rate)
    h_dvl = max(dt, 1.0 / s.dvl_rate)
    h_depth = max(dt, 1.0 / s.depth_rate)
    rate = gyro * _lowpass(coefficient(s.filter_rate_tau, h_ahrs))
    a_att = coefficient(s.filter_attitude_tau, h_ahrs)
    angle = _complementary(a_att, att, (h_ahrs * s.rate_noise) ** 2) if a_att < 1 else att
    a_pos = coefficient(s.filter_position_tau, h_depth)
    zvar = _complementary(a_pos, depth, (h_depth * s.dvl_noise) ** 2) if a_pos < 1 else depth
    v = (s.dvl_noise ** 2 * _lowpass(coefficient(s.filter_velocity_tau, h_dvl))
         + (s.dvl_noise ** 2 + water) * _lowpass(coefficient(s.filter_current_tau, h_dvl)))
    return {"v": v, "r": rate, "q": rate, "psi": angle, "theta": angle, "z": zvar}


@dataclasses.dataclass(frozen=True)
class BoundaryLayer:
    """The boundary layer of one plane and law, and the terms of its rule (module docstring).

    Attributes
    ----------
    phi : float
        The chosen phi (sigma units).
    rule : str
        ``balance`` or ``fixed``.
    phi_spec : float
        The configured lower bound.
    balance : float
        eta / lambda.
    lam : float
        lambda, 1/s.
    noise_sigma : float
        sigma_noise (sigma units).
    noise_floor : float
        c sigma_noise.
    lag_bandwidth : float
        1 / (tau_filter + tau_fin), 1/s (inf: no lag).
    eta : float
    """

    phi: float
    rule: str
    phi_spec: float
    balance: float
    lam: float
    noise_sigma: float
    noise_floor: float
    lag_bandwidth: float
    eta: float

    def record(self) -> dict:
        """JSON-ready dict of the rule's terms."""
        return {"phi": self.phi, "rule": self.rule, "phi_spec": self.phi_spec, "eta_over_lambda": self.balance,
                "lambda_per_s": self.lam, "noise_sigma": self.noise_sigma, "noise_floor": self.noise_floor,
                "noise_factor": NOISE_FACTOR, "layer_pole_per_s": self.eta / self.phi,
                "lag_bandwidth_per_s": self.lag_bandwidth if math.isfinite(self.lag_bandwidth) else None}

    def line(self, plane: str, law: str) -> str:
        """One printed line: the chosen phi and the terms of the rule."""
        lag = "" if not math.isfinite(self.lag_bandwidth) else (
            f"; layer pole {self.eta / self.phi:.3g} 1/s vs lag bandwidth / 3 = {self.lag_bandwidth / 3:.3g} 1/s")
        if self.phi == self.phi_spec and self.rule != "balance":  # the configured phi, the rule's terms for reference
            return (f"{law} {plane}: phi = {self.phi:.4g} ({self.rule}: the configured phi; the balance rule "
                    f"would give max({self.phi_spec:.4g}, eta / lambda = {self.balance:.4g}, "
                    f"{NOISE_FACTOR:g} sigma_noise = {self.noise_floor:.3g}){lag})")
        return (f"{law} {plane}: phi = {self.phi:.4g} ({self.rule}: max(phi_spec {self.phi_spec:.4g}, eta / lambda = "
                f"{self.eta:.4g} / {self.lam:.4g} = {self.balance:.4g}, {NOISE_FACTOR:g} sigma_noise = "
                f"{self.noise_floor:.3g}){lag})")


def design_lines(designs: dict) -> list[str]:
    """What ``follow`` prints of the boundary layers in a run's ``designs`` (law -> plane -> record with a
    ``boundary_layer`` entry, :meth:`BoundaryLayer.record`): one line per law and plane.

    Parameters
    ----------
    designs : dict
        :attr:`~auvcli.mission.result.FollowResult.designs`.
    """
    out = []
    for law, planes in designs.items():
        for plane, rec in planes.items() if isinstance(planes, dict) else ():
            bl = rec.get("boundary_layer") if isinstance(rec, dict) else None
            if bl is not None:
                own = [r for r in planes.values() if isinstance(r, dict) and "source" in r]  # a user's law
                name, where = (law, plane) if not own else (  # the shipped smc flies this plane beside it
                    "smc", f"{plane} (beside your {own[0]['plane']} law {own[0]['law']})")
                b = BoundaryLayer(bl["phi"], bl["rule"], bl["phi_spec"], bl["eta_over_lambda"], bl["lambda_per_s"],
                                  bl["noise_sigma"], bl["noise_floor"],
                                  math.inf if bl["lag_bandwidth_per_s"] is None else bl["lag_bandwidth_per_s"],
                                  bl["layer_pole_per_s"] * bl["phi"])
                out.append("boundary layer " + b.line(where, name))
    return out


def boundary_layer(rule: str, phi_spec: float, eta: float, poles: Sequence, S: np.ndarray, states: Sequence[str],
                   variances: dict[str, float], lag: float = 0.0) -> BoundaryLayer:
    """phi of one plane by ``rule`` (module docstring).

    Parameters
    ----------
    rule : str
        ``balance``: the rule; ``fixed``: phi = phi_spec.
    phi_spec : float
    eta : float
        Reaching-law gain (sigma units / s).
    poles : sequence
        The design poles of the law's surface (with the integral pole for ismc).
    S : ndarray, (n,)
        The surface on ``states``.
    states : sequence of str
        The plane's states (an ``int_*`` state has no measurement noise).
    variances : dict
        :func:`measured_variances`.
    lag : float
        tau_filter + tau_fin, s (the check's bandwidth; 0: none).
    """
    lam = slowest_pole(poles)
    bal = eta / lam if math.isfinite(lam) and lam > 0 else 0.0
    ns = math.sqrt(sum(float(S[j]) ** 2 * variances.get(s, 0.0) for j, s in enumerate(states)))
    floor = NOISE_FACTOR * ns
    phi = float(phi_spec) if rule == "fixed" else max(float(phi_spec), bal, floor)
    return BoundaryLayer(phi, rule, float(phi_spec), bal, lam, ns, floor, math.inf if lag <= 0 else 1.0 / lag,
                         float(eta))
