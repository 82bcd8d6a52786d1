"""Your own controller: a heading PD with turn-rate feed-forward on the rudder (a user law for ``--laws``).

Fly it with any command that flies laws::

    auvcli simulate --speed 1.5 --laws examples/heading_pd.py:HeadingPD
    auvcli follow --laws smc,examples/heading_pd.py:HeadingPD

The law is the per-sample equations below and nothing else (README "Write your own controller";
:mod:`auvcli.control.user_laws`). Per run and sample, with the yaw plane's errors e = (v - v_trim
relative to the water, r, psi - psi_d wrapped to [-pi, pi)) and the commanded turn rate r_d (the
reference's change over one sample, wrapped, limited to +-r_max; 0 at the first sample):

    delta_r = u_trim + kp e_psi + kd (r - r_d) + kff r_d

kff r_d is the steady rudder of a turn at r_d (the yaw model's -a_rr / b_r of r_dot = a_rr r + b_r delta_r:
about -4.5 rad per rad/s at 1.5 m/s). A positive rudder turns the NPS AUV II to port (negative r_dot),
so the signs of kp and kd are positive. The memory keeps the last reference m[0] and "started" m[1].

Only indexing and NumPy functions (no ``if`` on values): numba compiles it on one run's scalars and
the NumPy loop runs it on every run at once.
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
