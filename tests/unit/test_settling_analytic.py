"""Heading and depth settling times of the coupled autopilot against the linearised closed loop (issue 23 item 7).

A small step (so that the 6-DOF model and the tanh boundary layer are linear to ~1e-4) flown by the
autopilot's blocks (:func:`auvcli.autopilot.coupled_loop`: both sliding-mode channels, the 6-DOF
plant, :class:`TrackingMetrics` and :class:`DepthMetrics`) on the NumPy loop and on the compiled
loop, against the response written in closed form from the design data alone:

* the plant: the central-difference Jacobians (A, B) of the 6-DOF NumPy reference derivative at the
  trim (x, y dropped: no force depends on them);
* the law (eq. 28 of the paper, ``SlidingModeLaw``'s definition): u = u_trim - K e + g tanh(S e / phi),
  linear in the boundary layer: u = u_trim + (-K + (g / phi) S) e, with e = x - trim - reference;
* the command is computed at each sample and held over the step (zero-order hold), so the linear
  closed loop is exactly the sampled-data recursion xi_{k+1} = (Phi + Gamma G) xi_k (see
  :func:`_closed_form`); after a step Delta of the reference at t_c, xi_0 = -Delta e_j.

(The continuous-time response expm(A_cl t) is not the reference: the hold delays the feedback by
~dt/2, a 0.5 % departure at dt = 0.05 s, larger than the 1e-4 asserted here.)

The metrics define the settling time as the last *sample* with |e| > band (5 % of the step) plus one
step, minus t_c: computed on the closed-form samples it is the expected value, exactly; the simulation
departs from the closed form by less than 1e-4 of the step at every sample (asserted first: the tanh
cubic term (sigma/phi)^2/3 = 1.3e-4 of the switching part at the step, 6-DOF terms of second order),
so only a sample within that departure of the band could fall on the other side (then either
neighbour is accepted). Expected values: *analytic*; the plane's closed-loop poles: *published*
(the design poles of the config) and *analytic* (-eta/phi).
"""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
import scipy.linalg
import scipy.optimize

from auvcli.autopilot import coupled_loop, depth_metrics, heading_metrics, step_reference
from auvcli.autopilot.spec import LoopSetup
from auvcli.autopilot.study import design_autopilot
from auvcli.config.scenario import load_config
from auvcli.config.sections.design import design_spec
from auvcli.config.sections.dive import dive_design_spec
from auvcli.linearize import jacobians
from auvcli.simulate.loop import run
from auvcli.vehicle.dynamics import STATE_NAMES

SPEEDS = (0.75, 1.5)
DT, DURATION, T_C = 0.05, 90.0, 1.0
BAND = 0.05  # settling band, fraction of the step
SLOT = {"yaw": 0, "depth": 1}
KEEP = [i for i, n in enumerate(STATE_NAMES) if n not in ("x", "y")]


@pytest.fixture(scope="module")
def design(params):
    cfg = load_config(None)
    return design_autopilot(params, SPEEDS, design_spec(cfg), lambda u: dive_design_spec(cfg, u))


def _rows(law, idx):
    """Law rows ``idx`` (one per run)."""
    per_row = ("speed", "A", "b", "K", "Ac", "S", "S_dot_b", "eta", "phi", "switching_gain")
    return dataclasses.replace(law, **{f: getattr(law, f)[idx] for f in per_row})


def _linear_gain(law, i):
    """-K + (g / phi) S of law row i (the boundary-layer linearisation of eq. 28)."""
    return -law.K[i] + law.switching_gain[i] / law.phi[i] * law.S[i]


def test_plane_closed_loop_poles_are_the_design_poles_and_minus_eta_over_phi(design):
    """Published + analytic: on the design model, A + b (-K + (g/phi) S) has the placed poles but the zero
    one, which moves to -eta/phi: S^T (A - b K) = 0 and g S^T b = -eta give sigma_dot = -(eta/phi) sigma,
    and det(lambda I - A_c - (g/phi) b S^T) = det(lambda I - A_c) (1 - (g/phi) S^T b / lambda) (1e-9)."""
    for law in (design.yaw, design.dive):
        for i in range(len(SPEEDS)):
            Acl = law.A[i] + np.outer(law.b[i], _linear_gain(law, i))
            poles = design.yaw_spec.poles if law is design.yaw else design.dive_specs[i].poles
            want = np.sort(np.r_[[p for p in poles if p != 0], -law.eta[i] / law.phi[i]])
            np.testing.assert_allclose(np.sort(np.linalg.eigvals(Acl).real), want, atol=1e-9)


def _closed_form(params, model, design, i, plane, step, n):
    """Error samples e_k, k = 0 .. n, after a step at t_c, of the linearised sampled-data closed loop.

    The channels compute u_k at the sample and the command is held over the step (zero-order hold), so
    between samples xi_dot = A xi + B u_k exactly: xi_{k+1} = Phi xi_k + Gamma u_k with
    [[Phi, Gamma], [0, I]] = expm([[A, B], [0, 0]] dt) (the block-triangular exponential), and
    u_k = G xi_k: e_k = [(Phi + Gamma G)^k xi_0]_j, xi_0 = -Delta e_j."""
    tp = design.trim.select(np.array([i]))
    A, B = jacobians(model.derivative, tp.state[0], tp.inputs[0])
    assert np.all(A[:, [6, 7]] == 0.0), "no force depends on x, y"
    G = np.zeros((3, 12))
    for law, slot in ((design.yaw, 0), (design.dive, 1)):
        G[slot, [STATE_NAMES.index(s) for s in law.states]] = _linear_gain(law, i)
    A, B, G = A[np.ix_(KEEP, KEEP)], B[KEEP], G[:, KEEP]
    n_x, n_u = A.shape[0], B.shape[1]
    E = scipy.linalg.expm(np.block([[A, B], [np.zeros((n_u, n_x + n_u))]]) * DT)
    Phi, Gamma = E[:n_x, :n_x], E[:n_x, n_x:]
    F = Phi + Gamma @ G
    j = KEEP.index(STATE_NAMES.index("psi" if plane == "yaw" else "z"))
    xi = np.zeros(n_x)
    xi[j] = -step
    e = np.empty(n + 1)
    for k in range(n + 1):
        e[k] = xi[j]
        xi = F @ xi
    assert np.all(np.abs(np.linalg.eigvals(F)) < 1.0), "the sampled closed loop is stable"
    return e


RUNS = [(i, plane) for i in range(len(SPEEDS)) for plane in ("yaw", "depth")]


@pytest.fixture(scope="module")
def steps(design):
    """Step of each run: |sigma| / phi = 0.02 just after it (tanh(s) = s (1 - s^2/3): linear to 1.3e-4)."""
    out = []
    for i, plane in RUNS:
        law = design.yaw if plane == "yaw" else design.dive
        out.append(0.02 * law.phi[i] / abs(law.S[i, list(law.states).index("psi" if plane == "yaw" else "z")]))
    return np.array(out)


@pytest.fixture(scope="module")
def flights(params, model, design, steps):
    """The 4 runs (2 speeds x heading step / depth step) on both loops, with their trace."""
    B = len(RUNS)
    idx = np.array([i for i, _ in RUNS])
    tp = design.trim.select(idx)
    per_run = {plane: [[(T_C, s)] if p == plane else [] for s, (_, p) in zip(steps, RUNS, strict=True)]
               for plane in ("yaw", "depth")}
    course = step_reference("psi_d", 0.0, per_run["yaw"], B, angle=True)
    depth = step_reference("z_d", 0.0, per_run["depth"], B)
    yaw_law, dive_law = _rows(design.yaw, idx), _rows(design.dive, idx)
    obs = [dataclasses.replace(heading_metrics(course, yaw_law, B), settling_band=BAND * steps),
           dataclasses.replace(depth_metrics(depth, B), settling_band=BAND * steps)]
    out = {}
    for compiled in (False, True):
        loop, x0 = coupled_loop(params, tp, yaw_law, dive_law, references=[course, depth], model=model,
                                setup=LoopSetup(switching="tanh", trace_every=1), observers=obs)
        out[compiled] = run(loop, x0, dt=DT, n_steps=int(round(DURATION / DT)), compiled=compiled)
    return out


@pytest.mark.parametrize("compiled", [False, True], ids=["numpy-loop", "compiled-loop"])
def test_settling_times_are_those_of_the_linearised_closed_loop(params, model, design, steps, flights, compiled):
    """Analytic (module docstring): the simulated error follows the sampled closed form to 1e-4 of the
    step at every sample, and the metric's settling time is the closed form's last sample outside the band
    plus one step (exactly; either neighbour when a sample lies within that departure of the band);
    heading (TrackingMetrics) and depth (DepthMetrics) at 0.75 and 1.5 m/s."""
    res = flights[compiled]
    assert ("compiled" in res.backend) == compiled, res.backend  # the path asked for ran
    tr = res.outputs["trace"]
    after = tr["t"] >= T_C - 1e-9
    n = int(after.sum()) - 1
    for b, (i, plane) in enumerate(RUNS):
        e = _closed_form(params, model, design, i, plane, steps[b], n)
        sim = tr[f"{plane}.error"][after, b]
        dev = np.max(np.abs(sim - e))
        assert dev <= 1e-4 * steps[b], f"{plane} at {SPEEDS[i]} m/s: departs {dev / steps[b]:.2e} of the step"
        band = BAND * steps[b]
        out = np.flatnonzero(np.abs(e) > band)
        assert 5.0 / DT < out[-1] < n - 10, "a real transient that settles within the run"
        allowed = {(out[-1] + 1) * DT}
        for k in (out[-1], out[-1] + 1):  # a sample within the departure of the band may fall either side
            if abs(abs(e[k]) - band) <= dev:
                allowed |= {k * DT, (k + 1) * DT}
        key = "settling_time_s" if plane == "yaw" else "depth_settling_time_s"
        got = float(res.outputs["metrics" if plane == "yaw" else "depth_metrics"][key][b])
        print(f"{plane} {SPEEDS[i]} m/s: step {steps[b]:.3g}, closed form {sorted(allowed)} s, metric {got:.4f} s, "
              f"departure {dev / steps[b]:.1e}")
        assert any(abs(got - a) < 1e-9 for a in allowed), (plane, SPEEDS[i], got, sorted(allowed))
