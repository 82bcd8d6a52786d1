"""Soak (issue 10): 200 back-to-back ``simulate`` calls through the Python API in one process.

Bounded memory growth and no leaked file handles, asserted on growth bounds that a leak
would break (no timing). Each call records a trace and writes it as an MCAP log, so a leak
of either (result objects, a log file handle per call) shows up.
"""

from __future__ import annotations

import dataclasses
import gc
import os
import time
from pathlib import Path

import pytest

N_CALLS = 200
WARMUP = 20


def _rss() -> float:
    """Resident set size of this process, bytes (Linux /proc)."""
    with open("/proc/self/statm") as fh:
        return int(fh.read().split()[1]) * os.sysconf("SC_PAGE_SIZE")


def _open_fds() -> int:
    """Open file handles of this process: the least of a few reads (another thread of the test
    process, e.g. pytest-xdist's channel, may hold one for a moment; a leak stays)."""
    counts = []
    for _ in range(5):
        counts.append(len(os.listdir("/proc/self/fd")))
        time.sleep(0.01)
    return min(counts)


@pytest.mark.slow
@pytest.mark.skipif(not Path("/proc/self/fd").is_dir(), reason="needs /proc to count file handles")
def test_200_simulate_calls_bounded_memory_no_fd_leak(tmp_path):
    from _yaw import fly, yaw_runs

    from auvcli.config.scenario import load_config
    from auvcli.logs.mcap_log import write_run
    from auvcli.simulate import pipeline as pl

    cfg = load_config(None)
    sim = dataclasses.replace(cfg.section("simulation"), duration=2.0)  # 40 RK4 steps a call
    params = cfg.vehicle.load()
    from auvcli.config.sections.design import design_spec
    from auvcli.control.design_stage import design_at_speeds

    des = design_at_speeds(params, [0.75], design_spec(cfg))
    tp, law = des.trim, des.law
    batch = yaw_runs(params, tp, law, ["tanh"], index=[0], course=sim.course, disturbance=sim.disturbance,
                           current_ned=sim.current_ned, initial_heading=sim.initial_heading)
    model = pl.compile_model(params)
    out = tmp_path / "run.mcap"

    def one_call() -> float:
        res = fly(batch, duration=sim.duration, dt=sim.dt, rudder_saturation=sim.rudder_saturation,
                  actuator_lag=sim.actuator_lag, settling_band=sim.settling_band, reaching_band=sim.reaching_band,
                  sway_reference=sim.sway_reference, trace=True, model=model)
        write_run(out, res, 0, force=True)
        return float(res.metrics["heading_error_final_deg"][0])

    def ours() -> int:
        """Live GC-tracked instances of auvcli's own classes (results, traces, specs, logs)."""
        return sum(1 for o in gc.get_objects() if str(getattr(type(o), "__module__", "")).startswith("auvcli"))

    first = [one_call() for _ in range(WARMUP)]
    gc.collect()
    fds0, ours0, rss0 = _open_fds(), ours(), _rss()
    last = None
    growth = []  # tracked objects gained over each of three equal segments of calls
    per_segment = (N_CALLS - WARMUP) // 3
    for _ in range(3):
        before = len(gc.get_objects())
        for _ in range(per_segment):
            last = one_call()
        gc.collect()
        growth.append(len(gc.get_objects()) - before)
    rss = _rss()
    # analytic bounds: a result (SimResult, trace, metrics dict, log payload) kept per call adds one
    # instance of our classes a call (>= 180 over the loop) and >= 10 tracked objects a call
    # (>= 600 in every segment of 60 calls). Library caches keyed by weak references (numba's,
    # NumPy's) churn and settle at a plateau of a few hundred objects somewhere in the first calls of
    # a busy test process (CI saw +231 over 180 calls, and +317 over 90 calls after the first 90), so
    # the count is bounded in the quietest segment: a leak grows every segment, a plateau only one.
    grown = ours() - ours0
    assert grown <= 5, f"{grown} more live auvcli objects after {N_CALLS - WARMUP} calls"
    assert min(growth) < 300, f"live objects grew by {growth} over three segments of {per_segment} calls"
    assert rss - rss0 < 30e6, f"resident memory grew by {(rss - rss0) / 1e6:.1f} MB"
    fds = _open_fds()
    # analytic: a handle leaked per call would add 180; 2 of slack for handles of other threads
    assert fds <= fds0 + 2, f"file handles leaked: {fds0} before, {fds} after"
    # regression: same inputs, same numbers on every call
    assert last == first[0] and len(set(first)) == 1, (first[:3], last)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["run.mcap"], "no temporary files left behind"
