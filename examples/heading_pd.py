"""Your own controller: a heading PD with turn-rate feed-forward on the rudder (a user law for ``--laws``).

Fly it with any command that flies laws::

    auvcli simulate --speed 1.5 --laws examples/heading_pd.py:HeadingPD
    auvcli follow --laws smc,examples/heading_pd.py:HeadingPD

The law is the per-sample equations below and nothing else (README "Write your own controller";
:mod:`auvcli.control.user_laws`). Per run and sample, with the yaw plane's errors e = (v - v_trim
relative to the water, r, psi - psi_d wrapped to [-pi, pi)) and the commanded turn rate r_d (the
reference's change over one sample, wrapped, limited to +-r_max; 0 at the first sample):

    delta_r = u_trim + kp e_psi + kd (r - r_d) + kff r_d

What the feed-forward does depends on the reference it is given. The law sees psi_d only (no reference
filter's rate), so r_d is the reference's own rate: on a course that changes smoothly (``follow``'s
line-of-sight guidance, a heading that ramps) kff r_d is the rudder of the turn the reference asks for and
kd damps r - r_d, the turn-rate error; on a course *step* (``simulate``, ``autopilot``, ``montecarlo``) the
reference jumps in one sample, so r_d = +-r_max for that one sample and 0 after: a one-sample kick, and the
law is then a heading PD (kp e_psi + kd r), which is what flies the turn.

kff is the steady rudder of a turn at r_d, -a_rr / b_r of the vehicle's linear yaw model r_dot = a_rr r +
b_r delta_r: -4.5 rad per rad/s is the NPS AUV II's at 1.5 m/s; for another vehicle or speed take
-A[r, r] / B[r, rudder] of ``auvcli linearize --vehicle NAME --speed U`` (the REMUS 100 at 1.5 m/s: about
-1.3) and set ``parameters["kff"]``. A positive rudder turns the NPS AUV II to port (negative r_dot), so the
signs of kp and kd are positive. The memory keeps the last reference m[0] and "started" m[1].

Only indexing and NumPy functions on scalars (no ``if`` on values: np.minimum / np.maximum, abs, np.sign,
math.copysign, np.remainder): numba compiles it on one run's scalars and the NumPy loop runs it on every
run at once. (np.where, a dict or a list allocate: numba cannot fly them in the compiled loop, so such a law
flies the NumPy loop, with one notice.)
"""

import math

import numpy as np


class HeadingPD:
    """Heading PD with turn-rate feed-forward (module docstring)."""

    plane = "yaw"
    parameters = {"kp": 0.6, "kd": 6.0, "kff": -4.5, "r_max": 0.05}
    memory = 2

    @staticmethod
    def law(t, dt, x, e, ref, u_trim, p, m):
        """delta_r = u_trim + kp e_psi + kd (r - r_d) + kff r_d, rad."""
        step = np.remainder(ref - m[0] + math.pi, 2.0 * math.pi) - math.pi
        r_d = np.minimum(np.maximum(m[1] * step / dt, -p[3]), p[3])
        m[0] = ref
        m[1] = 1.0
        return u_trim + p[0] * e[2] + p[1] * (x[5] - r_d) + p[2] * r_d
