"""A block from outside the package flies compiled (issue 23 item 2): examples/custom_controller.py.

The example's heading PD with a rudder rate limit is defined in that file only; the fused loop is
written from the block list, so it flies in the compiled loop with no fallback notice.
"""

from __future__ import annotations

import dataclasses
import importlib.util
import math
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from auvcli.simulate.blocks.observe import Recorder
from auvcli.simulate.loop import run
from auvcli.vehicle.plant import numba_available

pytestmark = pytest.mark.skipif(not numba_available(), reason="numba not installed")

EXAMPLE = Path(__file__).resolve().parents[2] / "examples" / "custom_controller.py"


@pytest.fixture(scope="module")
def example():
    spec = importlib.util.spec_from_file_location("custom_controller", EXAMPLE)
    mod = importlib.util.module_from_spec(spec)
    sys.modules[spec.name] = mod
    spec.loader.exec_module(mod)
    return mod


def test_the_example_runs_compiled_without_a_fallback_notice(tmp_path):
    """The script prints its metrics and the compiled backend; no NumPy-loop notice on stderr; the
    heading reaches the 30 deg course command (published: the paper's course change, configs/paper.toml;
    tolerance 0.5 deg after 200 s, the settling band is 2 deg)."""
    env = {**os.environ, "NUMBA_CACHE_DIR": os.environ.get("NUMBA_CACHE_DIR", str(tmp_path / "cache"))}
    r = subprocess.run([sys.executable, str(EXAMPLE)], capture_output=True, text=True, env=env, cwd=tmp_path,
                       timeout=600)
    assert r.returncode == 0, r.stderr[-2000:]
    assert "backend: numba-compiled-loop" in r.stdout
    assert "NumPy loop" not in r.stderr and "no compiled form" not in r.stderr, r.stderr
    final = float(r.stdout.split("final heading:")[1].split()[0])
    assert abs(final - 30.0) < 0.5, r.stdout
    assert "settling_time_s" in r.stdout and "rudder_reversals" in r.stdout


def test_compiled_and_numpy_loops_fly_the_same_block(example):
    """Both loops fly the block's kernel (the NumPy loop through the adapter; the plant's derivative is
    NumPy's there, numba's in the fused loop: the same operations, libm vs NumPy may differ by an ulp):
    states within 1e-9 rad or m/s."""
    loop, x0, dt, n = example.build()
    n = 600
    fast = run(loop, x0, dt=dt, n_steps=n)
    ref = run(loop, x0, dt=dt, n_steps=n, compiled=False)
    assert fast.backend == "numba-compiled-loop" and ref.backend != "numba-compiled-loop"
    np.testing.assert_allclose(fast.x, ref.x, rtol=0, atol=1e-9)


def test_the_rudder_command_moves_at_most_rate_dt_per_sample(example):
    """Rate limit (analytic): |u_k - u_{k-1}| <= rate dt for every sample, with equality while the
    30 deg course step drives the PD (the first samples after 5 s)."""
    loop, x0, dt, n = example.build(rate_deg_s=5.0)
    loop = dataclasses.replace(loop, observers=(*loop.observers, Recorder(1)))
    n = 400
    res = run(loop, x0, dt=dt, n_steps=n)
    assert res.backend == "numba-compiled-loop"
    cmd = res.outputs["trace"]["cmd"][:, 0, 0]
    step = math.radians(5.0) * dt
    du = np.diff(cmd)
    assert np.all(np.abs(du) <= step * (1 + 1e-12))
    k5 = int(round(5.0 / dt))  # the course step at t = 5 s
    np.testing.assert_allclose(np.abs(du[k5:k5 + 5]), step, rtol=1e-12)


@dataclasses.dataclass(frozen=True)
class PlainHeadingPD:
    """A user's plain-NumPy block (no kernel): the example's heading PD with its rate limit, written with
    NumPy on all runs at once (the equations of ``heading_pd_step``)."""

    kp: np.ndarray
    kd: np.ndarray
    rate: np.ndarray
    u_trim: np.ndarray
    name: str = "heading"
    slot: int = 0

    @property
    def slots(self) -> tuple[int, ...]:
        return (self.slot,)

    def start(self, ctx, x0):
        return {"last": np.broadcast_to(self.u_trim, (ctx.B,)).astype(float), "step": self.rate * ctx.dt}

    def command(self, t, x, refs, st, cmd, signals):
        e = np.remainder(x[:, 11] - refs["psi_d"] + math.pi, 2.0 * math.pi) - math.pi
        u = self.u_trim + self.kp * e + self.kd * x[:, 5]
        u = st["last"] + np.clip(u - st["last"], -st["step"], st["step"])
        st["last"] = u
        cmd[:, self.slot] = u
        signals[self.name + ".error"] = e
        signals[self.name + ".sigma"] = x[:, 5] + self.kp / self.kd * e


def test_a_plain_numpy_block_among_shipped_blocks_flies_the_numpy_loop(example, capsys):
    """A user's block without a kernel, among shipped blocks (course reference, actuator, tracking metrics,
    recorder: their kernels, run by the NumPy loop through the adapter): the whole loop flies NumPy with one
    notice naming the block, and gives the result of the equivalent kernel block flown compiled (analytic:
    the same operations; only libm vs NumPy's remainder may differ by an ulp; states within 1e-9). The
    metrics read the plain block's signals, the recorder keeps them."""
    from auvcli.simulate import compiled

    loop, x0, dt, _n = example.build()
    n = 600
    loop = dataclasses.replace(loop, observers=(*loop.observers, Recorder(10)))
    pd = loop.channels[0]
    plain = dataclasses.replace(loop, channels=(PlainHeadingPD(pd.kp, pd.kd, pd.rate, pd.u_trim),))
    fast = run(loop, x0, dt=dt, n_steps=n)
    capsys.readouterr()
    compiled._NOTICES.clear()
    ref = run(plain, x0, dt=dt, n_steps=n)
    err = capsys.readouterr().err
    assert fast.backend == "numba-compiled-loop" and ref.backend != "numba-compiled-loop"
    assert err.count("no compiled form") == 1 and "PlainHeadingPD" in err, err
    np.testing.assert_allclose(ref.x, fast.x, rtol=0, atol=1e-9)
    a, b = ref.outputs["trace"], fast.outputs["trace"]
    for key in ("x", "cmd", "act", "psi_d", "heading.error", "heading.sigma"):
        np.testing.assert_allclose(a[key], b[key], rtol=0, atol=1e-9, err_msg=key)
    j = int(np.searchsorted(a["t"], 5.0))  # the first kept sample at or after the 30 deg course step at 5 s
    jump = a["heading.error"][j, 0] - a["heading.error"][j - 1, 0]
    assert abs(jump + math.radians(30.0)) < math.radians(0.5), jump  # analytic: -30 deg, less 10 samples of turn
    for key, val in fast.outputs["metrics"].items():
        np.testing.assert_allclose(ref.outputs["metrics"][key], val, rtol=1e-9, atol=1e-9, err_msg=key)
