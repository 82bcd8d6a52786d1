"""Write your own block: a heading PD controller with a rudder rate limit, flown compiled.

The block is defined here only. It has its data (gains per run), its state (the last rudder
command of each run) and its per-sample equations once, in a numba kernel, which both loops run:
the fused compiled loop is written from the block list, and the NumPy loop
(``run(..., compiled=False)``) runs the kernel over the rows; nothing in auvcli knows this class.
Flown on the 6-DOF model for the paper's course change (configs/paper.toml [simulation]: 30 deg at
5 s, disturbance), it prints the tracking metrics and the backend.

Run: ``python examples/custom_controller.py``
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np

import auvcli
from auvcli.simulate.blocks import Actuator, CourseReference, SixDofPlant, TrackingMetrics
from auvcli.simulate.kernel import Kernel, block_kernel, rows
from auvcli.simulate.loop import ClosedLoop, run
from auvcli.simulate.scenario import course_batch, disturbance_batch
from auvcli.vehicle.dynamics import compile_model

TWO_PI = 2.0 * math.pi


@block_kernel
def heading_pd_step(gains, last, slots, i, t, S, ln, V, io, CW):
    """u = u_trim + kp e + kd r, moved at most rate * dt from the last command; e = psi - psi_d wrapped.

    gains (B, 5): kp, kd, rate * dt, u_trim, kp / kd; last (B,): last command; slots: reference,
    rudder slot, error and sigma signal slots.
    """
    e = np.remainder(S[ln, 11] - V[slots[0]] + math.pi, TWO_PI) - math.pi
    r = S[ln, 5]
    u = gains[i, 3] + gains[i, 0] * e + gains[i, 1] * r
    du = u - last[i]
    if du > gains[i, 2]:
        u = last[i] + gains[i, 2]
    elif du < -gains[i, 2]:
        u = last[i] - gains[i, 2]
    last[i] = u
    io[0, slots[1]] = u
    V[slots[2]] = e
    V[slots[3]] = r + gains[i, 4] * e  # the PD's "surface": r + (kp/kd) e


@dataclasses.dataclass(frozen=True)
class HeadingPD:
    """Heading PD on the rudder with a rate limit on the command (a controller channel block).

    Attributes
    ----------
    kp, kd : ndarray, (B,)
        Gains on the heading error (rad/rad) and the yaw rate (rad per rad/s).
    rate : ndarray, (B,)
        Rudder command rate limit, rad/s.
    u_trim : ndarray, (B,)
        Trim rudder, rad (also the first "last command").
    name : str
        Signals ``<name>.error`` and ``<name>.sigma``.
    """

    kp: np.ndarray
    kd: np.ndarray
    rate: np.ndarray
    u_trim: np.ndarray
    name: str = "heading"
    slot: int = 0

    @property
    def slots(self) -> tuple[int, ...]:
        """Input slots commanded."""
        return (self.slot,)

    def _gains(self, B: int, dt: float) -> np.ndarray:
        kp, kd = rows(self.kp, B), rows(self.kd, B)
        return np.stack([kp, kd, rows(self.rate, B) * dt, rows(self.u_trim, B), kp / kd], -1)

    def kernel(self, kctx) -> Kernel:
        """The compiled form: fields (gains, last command, slots) and :func:`heading_pd_step`."""
        slots = np.array([kctx.read_ref("psi_d"), self.slot, kctx.write_signal(f"{self.name}.error"),
                          kctx.write_signal(f"{self.name}.sigma")], np.int64)
        return Kernel((self._gains(kctx.B, kctx.dt), rows(self.u_trim, kctx.B).copy(), slots), heading_pd_step)


def build(speed: float = 0.75, kp: float = 0.6, kd: float = 6.0, rate_deg_s: float = 5.0):
    """The closed loop of the paper's course change with :class:`HeadingPD`, its x0, dt and steps."""
    cfg = auvcli.load_config()
    sim = cfg.section("simulation")
    params = auvcli.load_vehicle(cfg)
    tp = auvcli.trim(speed, cfg)
    x0 = tp.state.copy()
    x0[:, 11] = sim.initial_heading
    course = course_batch([sim.course], np.array([sim.initial_heading]))
    model = compile_model(params)
    u_trim = tp.inputs[:, 0].copy()
    pd = HeadingPD(np.array([kp]), np.array([kd]), np.array([math.radians(rate_deg_s)]), u_trim)
    B = 1
    lim = math.radians(22.5)
    act = Actuator.ideal(B).with_slot(0, lower=np.full(B, -lim), upper=np.full(B, lim))
    metrics = TrackingMetrics(course.last_change, course.last_step, np.full(B, math.radians(2.0)),
                              np.full(B, 0.01), np.ones(B), channel="heading", slot=0)
    loop = ClosedLoop(SixDofPlant(model, None, disturbance_batch([sim.disturbance])), (CourseReference(course),),
                      (pd,), act, (metrics,), tp.inputs.copy(), ("heading PD",))
    return loop, x0, sim.dt, int(round(sim.duration / sim.dt))


def main() -> None:
    """Fly it and print the metrics and the backend."""
    loop, x0, dt, n = build()
    res = run(loop, x0, dt=dt, n_steps=n)
    met = res.outputs["metrics"]
    print(f"backend: {res.backend}")
    for key in ("heading_error_final_deg", "settling_time_s", "overshoot_deg", "rudder_total_variation_rad",
                "rudder_reversals", "control_energy", "saturation_fraction"):
        if key in met:
            print(f"{key}: {float(np.asarray(met[key])[0]):.6g}")
    print(f"final heading: {math.degrees(res.x[0, 11]):.3f} deg")


if __name__ == "__main__":
    main()
