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
    """The kernel and the block's NumPy methods are the same equations (analytic: same operations;
    only libm vs NumPy's remainder/sin may differ by an ulp): states within 1e-9 rad or m/s."""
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
