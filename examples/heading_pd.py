"""Your own controller: a heading PD with turn-rate feed-forward on the rudder (a user law for ``--laws``).

Fly it with any command that flies laws::

    auvcli simulate --speed 1.5 --laws examples/heading_pd.py:HeadingPD
    auvcli follow --laws smc,examples/heading_pd.py:HeadingPD

The law is the per-sample equations below and nothing else (README "Write your own controller";
:mod:`auvcli.control.user_laws`). The loop hands the law the reference psi_d itself (a course command
steps), so the law shapes its own: psi_f, which follows psi_d at the turn rate r_d = clip(wrap(psi_d -
psi_f) / dt, +-r_max) (psi_f = psi_d at the first sample; a 30 deg step becomes a 10.5 s turn at r_max =
0.05 rad/s). Per run and sample, with the yaw plane's error e_psi = psi - psi_d (wrapped to [-pi, pi)):

    delta_r = u_trim + kp wrap(psi - psi_f) + kd (r - r_d) + kff r_d

kp and kd track the shaped heading and its rate; kff r_d is the rudder of a steady turn at r_d, so the
turn is flown by the feed-forward and the PD corrects what it misses (the law is not given the vehicle's
model: kff is a parameter). From the linear sway-yaw model x_dot = A x + B delta_r of ``auvcli linearize
--vehicle NAME --speed U`` (states v, r), a steady turn (v_dot = r_dot = 0) at r needs

    kff = delta_r / r = -(a_rr - a_rv a_vr / a_vv) / (b_r - a_rv b_v / a_vv)

(a_rr = A[r, r], a_rv = A[r, v], a_vr = A[v, r], a_vv = A[v, v], b_r = B[r], b_v = B[v]): -2.99 rad per
rad/s for the NPS AUV II at 1.5 m/s (-a_rr / b_r = -4.5 leaves out the sway it turns with, and overshoots
3 deg), -1.26 for the REMUS 100 at 1.5 m/s (a_rv = 0 there); set ``parameters["kff"]`` for your vehicle
and speed. A positive rudder turns the NPS AUV II to port (negative r_dot), so kp and kd are positive.
The memory keeps psi_f in m[0] and "started" in m[1].

Only indexing and NumPy functions on scalars (no ``if`` on values: np.minimum / np.maximum, abs, np.sign,
math.copysign, np.remainder): numba compiles it on one run's scalars and the NumPy loop runs it on every
run at once. (np.where, a dict or a list allocate: numba cannot fly them in the compiled loop, so such a law
flies the NumPy loop, with one notice.)
"""

import math

import numpy as np


class HeadingPD:
    """Heading PD on a rate-limited heading, with turn-rate feed-forward (module docstring)."""

    plane = "yaw"
    parameters = {"kp": 0.6, "kd": 6.0, "kff": -3.0, "r_max": 0.05}
    memory = 2

    @staticmethod
    def law(t, dt, x, e, ref, u_trim, p, m):
        """delta_r = u_trim + kp wrap(psi - psi_f) + kd (r - r_d) + kff r_d, rad (module docstring)."""
        psi_f = m[1] * m[0] + (1.0 - m[1]) * ref  # the shaped heading of the last sample (psi_d at the first)
        gap = np.remainder(ref - psi_f + math.pi, 2.0 * math.pi) - math.pi
        r_d = np.minimum(np.maximum(gap / dt, -p[3]), p[3])  # toward psi_d, at most r_max
        m[0] = psi_f + r_d * dt
        m[1] = 1.0
        e_f = np.remainder(e[2] + gap - r_d * dt + math.pi, 2.0 * math.pi) - math.pi  # psi - psi_f, wrapped
        return u_trim + p[0] * e_f + p[1] * (x[5] - r_d) + p[2] * r_d
