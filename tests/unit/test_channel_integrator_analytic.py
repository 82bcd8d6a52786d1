"""The controller channel's linear feedback and integrator against their own equations (issue 23 item 7).

:func:`auvcli.simulate.blocks.control.state_feedback` (the linear baseline of the Monte Carlo, the
PID autopilot of ``follow``) commands, at each sample k,

    u_k = u_trim - K e_k - k_i z_k,   z_0 = 0,   z_{k+1} = z_k + e_k dt   (forward Euler on the samples)

with e = (v - v_trim, r, wrap(psi - psi_d)) and z integrating the tracked (heading) error. Flown in a
closed loop on the 6-DOF plant through :func:`auvcli.simulate.loop.run` on the NumPy loop and on the
compiled loop, the recorded command must equal this sum built from the recorded states and errors
(*analytic*, 1e-12: the same sums in a different order). A sign error of the integrator, or an
integrator that starts from e_k instead of z_k (one sample early), fails it on the path that has it
or on both.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from auvcli.simulate.blocks import Actuator, ConstantReference, Recorder, SixDofPlant, state_feedback
from auvcli.simulate.loop import ClosedLoop, run
from auvcli.trim import trim

DT, N_STEPS = 0.1, 300
K = np.array([[0.0, 2.0, 0.4], [0.5, 1.5, 0.2]])  # per run: gains on v - v_trim, r, heading error
KI = np.array([0.01, 0.03])
PSI_D = np.radians([5.0, -8.0])


@pytest.mark.slow
@pytest.mark.parametrize("compiled", [False, True], ids=["numpy-loop", "compiled-loop"])
def test_command_is_trim_minus_feedback_minus_the_integrated_error(params, model, compiled):
    """Analytic (module docstring), every sample of two runs with different gains and headings."""
    tp = trim(params, np.full(2, 1.5), model=model)
    v_trim = tp.state[:, 1]
    trim_e = np.stack([v_trim, np.zeros(2), np.zeros(2)], -1)
    ch = state_feedback(("v", "r", "psi"), K, tp.inputs[:, 0], trim_e, KI)
    plant = SixDofPlant(model, backend="numba" if compiled else "numpy")
    loop = ClosedLoop(plant, (ConstantReference("psi_d", PSI_D),), (ch,), Actuator.ideal(2), (Recorder(1),),
                      np.array(tp.inputs, float), ("a", "b"))
    res = run(loop, np.array(tp.state, float), dt=DT, n_steps=N_STEPS, compiled=compiled)
    assert ("compiled" in res.backend) == compiled, res.backend
    tr = res.outputs["trace"]
    x = tr["x"]
    e_psi = np.remainder(x[:, :, 11] - PSI_D + math.pi, 2 * math.pi) - math.pi
    np.testing.assert_allclose(tr["yaw.error"], e_psi, rtol=0, atol=1e-14)
    e = np.stack([x[:, :, 1] - v_trim, x[:, :, 5], e_psi], -1)  # (n, B, 3)
    z = np.concatenate([np.zeros((1, 2)), np.cumsum(e_psi[:-1] * DT, axis=0)])  # z_k = sum_{j<k} e_j dt
    want = tp.inputs[:, 0] - np.einsum("nbi,bi->nb", e, K) - KI * z
    np.testing.assert_allclose(tr["cmd"][:, :, 0], want, rtol=0, atol=1e-12)
    assert np.abs(KI * z).max() > 1e-3, "the integrator acts (the test would be vacuous)"
