"""A follow run is the same bytes alone, in a batch and in any order (the project's reproducibility rule).

Found by a new-user trial: ``follow --laws sta`` with sensors gave seed 1 different metrics with
``--seeds 1``, ``1,2``, ``2,1``, ``0:4``. The cause was upstream of the loop: the trim solved all
missions' speeds in one least-squares problem (its trust region couples them: ~1e-21 in v, w) and the
linearisation multiplied the batch by the mass matrix in one BLAS call (summation order by batch size:
~1e-16 in A, b), so every law's gains differed in the last bits with the batch; the super-twisting law
on noisy measurements amplifies such bits to visible metric changes (the others kept them in the last
digits). Now each mission's trim and linear model are a function of its own speed alone.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from auvcli.mission.metrics import time_sum
from auvcli.mission.run import _designs, follow_loops, run_follow
from auvcli.mission.spec import AutopilotSpec, CurrentSpec, GaussMarkovSpec, GuidanceSpec, MissionSpec
from auvcli.simulate.blocks.sensors import DEFAULTS, SensorsSpec
from auvcli.simulate.loop import run

#: The mission flown alone and in the batches (its current seed).
SEED = 7
#: Batches holding it: alone, in the middle of three, last of three in another order.
BATCHES = ((SEED,), (3, SEED, 11), (11, 3, SEED))


def _mission(seed: int, duration: float = 60.0) -> MissionSpec:
    ap = AutopilotSpec(dt=0.1, record_every=0.1)
    cur = CurrentSpec("gauss-markov", GaussMarkovSpec(0.15, 300.0, 0.002, 0.1, 0.2),
                      GaussMarkovSpec(math.radians(60), 600.0, 0.005, 0.5, 1.5), GaussMarkovSpec(0.0), seed=seed)
    return MissionSpec(waypoints=((0., 0., 10.), (150., 0., 12.), (150., 150., 10.)), acceptance_radius=10.0,
                       speed=1.5, duration_limit=duration, guidance=GuidanceSpec("alos", 20.0, 20.0, 1e-3, 1e-3),
                       transient=0.0, current=cur, autopilot=ap)


def _bytes(tree) -> dict:
    """Every array of a nested dict of outputs, by its dotted key path."""
    out = {}
    for k, v in tree.items():
        if isinstance(v, dict):
            out.update({f"{k}.{kk}": vv for kk, vv in _bytes(v).items()})
        else:
            out[k] = np.asarray(v)
    return out


def _column(a: np.ndarray, j: int) -> bytes:
    """Run j's part of a loop output (time first, then the batch; the time axis alone: all of it)."""
    return (a if a.ndim == 1 else np.ascontiguousarray(a[:, j])).tobytes()


def test_a_runs_time_sum_is_the_same_bytes_alone_and_in_a_batch():
    # regression (bitwise): run 1's sum over time alone (B = 1) and in a batch of 3 (a.sum(0) differs in the last
    # bits: pairwise alone, row after row in the batch); analytic: it is the sum (math.fsum, 1e-12 relative)
    a = np.random.default_rng(1).normal(size=(20001, 3, 2))
    alone = time_sum(a[:, 1:2])
    assert alone.tobytes() == time_sum(a)[1:2].tobytes() == time_sum(a[:, ::-1])[1:2].tobytes()
    assert all(abs(alone[0, f] - math.fsum(a[:, 1, f])) < 1e-12 * np.abs(a[:, 1, f]).sum() for f in range(2))


def test_the_trim_and_the_designs_of_a_speed_are_the_same_bytes_in_any_batch(params):
    # regression (bitwise): the trim point, the linear model and every law's gains of a 1.5 m/s mission are the
    # same bytes alone and in a batch of 3 (before: the joint trim and the batched linearisation differed)
    ap = _mission(SEED).autopilot
    rec = []
    for B in (1, 3):
        _cm, tp, yaw, dep, hp, pp, sliding, _ = _designs(params, np.full(B, 1.5), ap, ("smc", "sta"), DEFAULTS)
        for j in range(B):
            rec.append((tp.state[j].tobytes(), tp.inputs[j].tobytes(), yaw.law.K[j].tobytes(),
                        dep.law.S[j].tobytes(), np.asarray(hp.K)[j].tobytes(), repr(sliding["sta"][0].extras(j)),
                        repr(sliding["sta"][1].extras(j))))
    assert all(r == rec[0] for r in rec)


@pytest.mark.slow
@pytest.mark.parametrize("sensors", [DEFAULTS, SensorsSpec(filter=False)], ids=["filtered", "raw"])
@pytest.mark.parametrize("compiled", [True, False], ids=["compiled", "numpy-loop"])
def test_a_sta_run_is_the_same_bytes_alone_in_a_batch_and_in_another_order(params, sensors, compiled):
    # regression (bitwise): the loop outputs (full-rate probe, recorder) of the mission with seed 7 under the
    # super-twisting law, with the sensors (filtered and raw), on the compiled and the NumPy loop
    seen = []
    for batch in BATCHES:
        fl = follow_loops(params, [_mission(s) for s in batch], laws=("sta",), sensors=sensors)
        res = run(fl.loops["sta"], fl.x0, dt=fl.dt, n_steps=fl.n_steps, compiled=compiled)
        assert (res.backend == "numba-compiled-loop") == compiled
        j = batch.index(SEED)
        out = _bytes(res.outputs)
        seen.append((fl.x0[j].tobytes(), {k: _column(v, j) for k, v in out.items()}, res.x[j].tobytes()))
    for other in seen[1:]:
        assert other[0] == seen[0][0]
        assert other[2] == seen[0][2]
        for k, v in seen[0][1].items():
            assert other[1][k] == v, k


def test_the_follow_metrics_and_trace_of_a_sta_run_do_not_depend_on_the_batch(params):
    # regression (bitwise): run_follow's metrics and decimated trace of the seed-7 mission (sta, sensors), alone
    # and in two batches; the trace up to the alone run's end (a batch keeps its trace to its last finish)
    got = []
    for batch in BATCHES:
        r = run_follow(params, [_mission(s) for s in batch], laws=("sta",), sensors=DEFAULTS)
        j = batch.index(SEED)
        m = r.metrics
        vals = [np.asarray(getattr(m, f))[j].tobytes() for f in ("cross_track_rms", "cross_track_max",
                                                                   "vertical_track_rms", "vertical_track_max",
                                                                   "fin_total_variation", "fin_energy",
                                                                   "finish_time", "leg_times")]
        got.append((vals, r.state[:, j], r.act[:, j]))
    n = len(got[0][1])
    for vals, state, act in got[1:]:
        assert vals == got[0][0]
        assert state[:n].tobytes() == got[0][1].tobytes() and act[:n].tobytes() == got[0][2].tobytes()


@pytest.mark.slow
def test_a_sta_run_is_the_same_bytes_in_another_lane_group_and_on_threads(params):
    # regression (bitwise): the compiled loop's lanes, lane groups and thread chunks; the seed-7 mission alone,
    # then last of 9 (the second group of LANES = 8, lane 0) on 1 and 2 threads, then in the middle of 5 on 3
    from auvcli.simulate.compiled import LANES, run_compiled

    assert LANES == 8  # the batch of 9 below puts the mission in the second lane group
    seen = []
    for batch, threads in (((SEED,), 1), ((*range(20, 28), SEED), 1), ((*range(20, 28), SEED), 2),
                           ((3, 11, SEED, 12, 13), 3)):
        fl = follow_loops(params, [_mission(s) for s in batch], laws=("sta",), sensors=DEFAULTS)
        res = run_compiled(fl.loops["sta"], fl.x0, dt=fl.dt, n_steps=fl.n_steps, threads=threads)
        j = batch.index(SEED)
        seen.append({k: _column(v, j) for k, v in _bytes(res.outputs).items()})
    for other in seen[1:]:
        for k, v in seen[0].items():
            assert other[k] == v, k
