"""The closed-loop engine's blocks: custom blocks fly without engine changes, the actuator's
rate limit and lag, the state-indexed sliding-mode channel on another subsystem."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from auvcli.simulate.blocks import (
    Actuator,
    ConstantReference,
    FixedGains,
    Recorder,
    SixDofPlant,
    SlidingModeChannel,
)
from auvcli.simulate.loop import ClosedLoop, LoopContext, rk4_step, run

# --- blocks defined here, not in the package: the engine must fly them unchanged ---------------


@dataclasses.dataclass(frozen=True)
class SineRudderOffset:
    """Reference block: a rudder offset A sin(w t), and it counts its calls (in its state)."""

    amp: float
    omega: float
    provides: tuple = ("rudder_offset",)

    def start(self, ctx, x0):
        return {"times": []}

    def reference(self, t, x, state, refs):
        state["times"].append(t)
        refs["rudder_offset"] = np.full(len(x), self.amp * math.sin(self.omega * t))


@dataclasses.dataclass(frozen=True)
class ConstantRudder:
    """Controller channel: rudder = trim + a constant + the reference offset."""

    trim: np.ndarray
    delta: float
    name: str = "const"
    slots: tuple = (0,)

    def start(self, ctx, x0):
        return None

    def command(self, t, x, refs, state, cmd, signals):
        cmd[:, 0] = self.trim + self.delta + refs["rudder_offset"]
        signals["const.psi"] = x[:, 11].copy()


@dataclasses.dataclass(frozen=True)
class FinalHeading:
    """Observer: the heading at the last sample."""

    name: str = "custom"

    def start(self, ctx):
        return {}

    def observe(self, view, state):
        state["psi"] = view.signals["const.psi"]

    def finish(self, state):
        return {"final_psi": state["psi"]}


def test_custom_reference_and_controller_fly_through_the_engine(params, model, trim_paper):
    """analytic: an open-loop rudder schedule through the engine is plain RK4 of the plant with
    that input held over each step, so the engine equals a hand-written RK4 loop to the last bit
    (tolerance 0); the reference block is called once per sample at t_k = k dt."""
    tp = trim_paper
    B, dt, n = len(tp), 0.05, 200
    ref = SineRudderOffset(math.radians(3.0), 0.5)
    ch = ConstantRudder(tp.inputs[:, 0], math.radians(5.0))
    loop = ClosedLoop(SixDofPlant(model, backend="numpy"), (ref,), (ch,), Actuator.ideal(B),
                      (FinalHeading(), Recorder()), tp.inputs.copy(), ("a", "b"))
    res = run(loop, tp.state, dt=dt, n_steps=n)
    # the same by hand
    x = tp.state.copy()
    xs = np.empty_like(x)
    for k in range(n):
        u = tp.inputs.copy()
        u[:, 0] = tp.inputs[:, 0] + math.radians(5.0) + math.radians(3.0) * math.sin(0.5 * k * dt)
        rk4_step(lambda xx, uu, _t: model.derivative(xx, uu), x, xs, u, u, u, k * dt, dt, 0.5 * dt)
    assert np.array_equal(res.x, x), f"engine vs hand RK4: {np.abs(res.x - x).max():.3e}"
    assert np.array_equal(res.outputs["custom"]["final_psi"], x[:, 11])
    turned = np.degrees(np.abs(x[:, 11]))
    assert (turned > 3.0).all(), f"a 5 deg rudder for 10 s must turn the vehicle, turned {turned} deg"
    rec = res.outputs["trace"]
    assert np.allclose(rec["rudder_offset"][:, 0], math.radians(3.0) * np.sin(0.5 * rec["t"]), rtol=0, atol=1e-15)


def test_reference_called_once_per_sample(params, model, trim_paper):
    """analytic: n steps have n + 1 samples t_k = k dt; a reference is evaluated once each."""
    tp = trim_paper
    ref = SineRudderOffset(0.0, 1.0)
    loop = ClosedLoop(SixDofPlant(model, backend="numpy"), (ref,), (ConstantRudder(tp.inputs[:, 0], 0.0),),
                      Actuator.ideal(2), (), tp.inputs.copy(), ("a", "b"))
    calls = []

    @dataclasses.dataclass(frozen=True)
    class Spy(SineRudderOffset):
        def reference(self, t, x, state, refs):
            calls.append(t)
            super().reference(t, x, state, refs)

    run(dataclasses.replace(loop, references=(Spy(0.0, 1.0),)), tp.state, dt=0.1, n_steps=7)
    assert calls == [k * 0.1 for k in range(8)]


# --- actuator ------------------------------------------------------------------------------


def _ctx(B, dt):
    return LoopContext(B, dt, 10, ("u",), None)


def _actuator(act, ctx, u0):
    """The actuator as the NumPy loop runs it (its kernel through the adapter), and its state (B, 3)."""
    from auvcli.simulate.adapter import Adapted, Board

    blk = Adapted(act, "actuator", Board.alone(ctx, u_hold=u0))
    blk.start(ctx, u0)
    return blk


def test_rate_limit_without_lag_ramps_at_the_rate():
    """analytic: a rate limit r alone moves the actual position towards a held command at exactly
    r: a(s) = a_k + clip(c - a_k, -r s, r s) at the RK4 stage times; a 0.3 rad step at r = 1 rad/s
    is reached after 0.3 s = 6 steps of 0.05 s and never overshoots."""
    act = Actuator.ideal(1).with_slot(0, rate=1.0)
    act = _actuator(act, _ctx(1, 0.05), np.zeros((1, 3)))
    st = None
    cmd = np.array([[0.3, 0.0, 0.0]])
    seen = []
    for _ in range(8):
        u0, uh, u1, _sat = act.stages(cmd, st)
        assert abs(uh[0, 0] - min(u0[0, 0] + 0.025, 0.3)) < 1e-15
        seen.append(u1[0, 0])
        act.advance(st, u1)
    expect = np.minimum(0.05 * np.arange(1, 9), 0.3)
    assert np.allclose(seen, expect, rtol=0, atol=1e-15), f"positions {seen} vs {expect}"
    assert max(seen) <= 0.3


def test_rate_limit_with_lag_is_the_exact_solution():
    """analytic/numeric: with both, a_dot = clip((c - a) / tau, -r, r). The closed form (ramp until
    |c - a| = r tau, then the exponential) matches a fine explicit integration (1e5 Euler steps
    per RK4 step, error O(1e-6)) at every stage time, for a large step (rate-limited phase) and a
    small one (pure lag)."""
    tau, r, h = 0.1, 0.5, 0.05
    act = Actuator.ideal(2).with_slot(0, rate=r, tau=tau)
    act = _actuator(act, _ctx(2, h), np.zeros((2, 3)))
    st = None
    cmd = np.array([[0.4, 0, 0], [0.01, 0, 0]])
    a = np.zeros(2)
    for _ in range(6):
        u0, uh, u1, _ = act.stages(cmd, st)
        m = 100000
        ds = h / m
        traj = [a.copy()]
        for _i in range(m):
            a = a + ds * np.clip((cmd[:, 0] - a) / tau, -r, r)
            traj.append(a.copy())
        assert np.abs(uh[:, 0] - traj[m // 2]).max() < 1e-6
        assert np.abs(u1[:, 0] - traj[m]).max() < 1e-6
        act.advance(st, u1)
    assert act.k.data[2][0, 0] < 0.4 - r * tau * 0.5, "the large step is still rate-limited after 0.3 s"


def test_lag_without_rate_limit_is_bit_identical_to_the_formula():
    """analytic: without a rate limit the lag is c + (a_k - c) exp(-s / tau), exactly; slots
    without lag pass the clipped command through; saturation flags the clipped slot."""
    act = Actuator.ideal(1).with_slot(0, tau=0.2, lower=-0.1, upper=0.1)
    act = _actuator(act, _ctx(1, 0.05), np.array([[0.02, 0.0, 0.0]]))
    u0, uh, u1, sat = act.stages(np.array([[0.5, -0.3, 7.0]]), None)
    assert u0[0, 0] == 0.02 and uh[0, 0] == 0.1 + (0.02 - 0.1) * math.exp(-0.025 / 0.2)
    assert u1[0, 0] == 0.1 + (0.02 - 0.1) * math.exp(-0.05 / 0.2)
    assert list(u1[0, 1:]) == [-0.3, 7.0] and sat.tolist() == [[True, False, False]]


def test_rate_limit_in_the_closed_loop(params, model, trim_paper, yaw_numeric):
    """A rate limit on the rudder in a closed-loop yaw run: the applied rudder never moves faster
    than r (|a_k+1 - a_k| <= r dt, analytic), and the limit changes the run (it binds)."""
    from _yaw import loop_of, yaw_runs

    from auvcli.control import smc
    from auvcli.paper.published import paper_design_spec
    from auvcli.simulate import CourseProfile

    law = smc.design(yaw_numeric, paper_design_spec())
    batch = yaw_runs(params, trim_paper, law, ["sign", "tanh"], course=CourseProfile.from_degrees([(1.0, 30.0)]))
    cl, x0 = loop_of(batch, model=model, trace_every=1, backend="numpy")
    r = math.radians(2.0)
    limited = dataclasses.replace(cl, actuator=cl.actuator.with_slot(0, rate=r))
    free = run(cl, x0, dt=0.05, n_steps=400).outputs["trace"]
    lim = run(limited, x0, dt=0.05, n_steps=400).outputs["trace"]
    step = np.abs(np.diff(lim["act"][:, :, 0], axis=0)).max()
    assert step <= r * 0.05 * (1 + 1e-12), f"rudder moved {step:.3e} rad in a step, limit {r * 0.05:.3e}"
    assert np.abs(np.diff(free["act"][:, :, 0], axis=0)).max() > 2 * r * 0.05, "without the limit it is faster"


# --- the sliding-mode channel indexes the state by name -----------------------------------


def test_channel_on_another_subsystem_indexes_states_by_name(params, model, trim_paper, linear_full):
    """The same sliding-mode channel class on the diving plane: states (q, theta, z) by name on the
    stern plane, e = (q, theta - theta_trim, z - z_d), designed like the yaw law (Ackermann with a
    pole at 0, on the numeric linearisation's (q, theta, z) block at 0.75 m/s). A 1 m depth
    command is flown on the 6-DOF model: the error signal is z - z_d at t = 0 (analytic), the
    rudder stays at trim (no channel on it), and the depth settles within 0.1 m of 1 m
    (regression bound; measured 1.0000073 m after 150 s)."""
    from auvcli.control import smc
    from auvcli.control.spec import DesignSpec, EtaRule

    lm = linear_full.subsystem(("q", "theta", "z"), ("stern_plane",))
    lm = dataclasses.replace(lm, A=lm.A[:1], B=lm.B[:1], speed=lm.speed[:1])
    law = smc.design(lm, DesignSpec((0.0, -0.3, -0.4), EtaRule("constant", 0.01), 0.05, plane="dive-reduced"))
    assert law.states == ("q", "theta", "z")
    x0 = trim_paper.state[:1]
    u0 = trim_paper.inputs[:1]
    trim = np.array([[0.0, x0[0, 10], 0.0]])
    gains = FixedGains(law.K, law.S, law.switching_gain, law.phi, u0[:, 1].copy(), trim)
    ch = SlidingModeChannel(law.states, gains, np.array([0]), np.zeros(1), law.eta, slot=1, name="depth")
    act = Actuator.ideal(1).with_slot(1, lower=-0.4, upper=0.4)
    loop = ClosedLoop(SixDofPlant(model, backend="numpy"), (ConstantReference("z_d", np.array([1.0])),), (ch,), act,
                      (Recorder(every=10),), u0.copy(), ("dive",))
    res = run(loop, x0, dt=0.05, n_steps=3000)
    tr = res.outputs["trace"]
    assert tr["depth.error"][0, 0] == x0[0, 8] - 1.0, "error of the tracked state z is z - z_d"
    assert (tr["act"][:, 0, 0] == u0[0, 0]).all(), "no channel on the rudder: held at trim"
    assert abs(res.x[0, 8] - 1.0) < 0.1, f"depth after 150 s: {res.x[0, 8]:.3f} m"


def test_unknown_state_name_is_reported(model, trim_paper):
    gains = FixedGains(np.zeros((2, 1)), np.zeros((2, 1)), np.zeros(2), np.ones(2), np.zeros(2), np.zeros((2, 1)))
    ch = SlidingModeChannel(("depth",), gains, np.zeros(2, np.int64), np.zeros(2), np.ones(2))
    loop = ClosedLoop(SixDofPlant(model, backend="numpy"), (), (ch,), Actuator.ideal(2), (),
                      trim_paper.inputs.copy(), ("a", "b"))
    with pytest.raises(KeyError, match="depth"):
        run(loop, trim_paper.state, dt=0.1, n_steps=1)


def test_state_feedback_with_integrator_is_the_linear_mode(params, model, trim_paper, yaw_numeric):
    """analytic: state_feedback(K, k_i) is the engine's ``linear`` switching mode with the same
    K and k_i (g sat(.) = 0 either way), so fly(switching="linear", ki) flies the same
    trajectory bit for bit, here with a current and the water-referenced sway."""
    from _yaw import fly, loop_of, yaw_runs

    from auvcli.control import smc
    from auvcli.paper.published import paper_design_spec
    from auvcli.simulate import CourseProfile
    from auvcli.simulate.blocks import state_feedback

    law = smc.design(yaw_numeric, paper_design_spec())
    batch = yaw_runs(params, trim_paper, law, ["linear", "linear"], course=CourseProfile.from_degrees([(1.0, 10.0)]),
                        current_ned=(0.05, 0.1, 0.0), ki=0.03)
    ref = fly(batch, duration=15.0, dt=0.05, model=model, trace=True, backend="numpy")
    cl, x0 = loop_of(batch, model=model, trace_every=1, backend="numpy")
    trim = np.stack([trim_paper.state[:, 1], np.zeros(2), np.zeros(2)], -1)
    ch = state_feedback(("v", "r", "psi"), law.K, trim_paper.inputs[:, 0], trim, 0.03, water_relative=True)
    res = run(dataclasses.replace(cl, channels=(ch,)), x0, dt=0.05, n_steps=300)
    assert np.array_equal(res.outputs["trace"]["x"], ref.trace.state)
    assert np.degrees(np.abs(ref.trace.heading_error).max()) > 5.0, "the step must be flown"
