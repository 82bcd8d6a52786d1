"""Scale-out without a cluster: per-sample random streams, run_chunks in-process, the chunked
Monte Carlo equal to run_montecarlo for any chunk size, executor option errors."""

from __future__ import annotations

import subprocess
import sys

import numpy as np
import pytest

from auvcli.config.scenario import load_config
from auvcli.config.sections.design import design_spec
from auvcli.config.sections.montecarlo import MonteCarloSection
from auvcli.config.sections.simulation import SimulationSection
from auvcli.distributed import Executor, check_executor, chunk_ranges, run_chunks
from auvcli.errors import AuvcliError, ConfigError, UsageError
from auvcli.montecarlo.chunks import run_montecarlo_chunked
from auvcli.montecarlo.run import LAWS, run_montecarlo
from auvcli.montecarlo.sampling import KEY_DOMAIN, draw, philox_words, quantities
from auvcli.simulate import CourseProfile, DisturbanceProfile

# A very short manoeuvre (8 s at dt 0.1 s, 10 deg step at 1 s): the split tests fly 100 samples x 3 laws x 4.
TINY = SimulationSection(duration=8.0, dt=0.1, course=CourseProfile.from_degrees([(1.0, 10.0)]),
                         disturbance=DisturbanceProfile("sinusoid", 4.0, 10.0, period_s=20.0))


def test_philox_words_equal_numpy_philox():
    # analytic: the vectorised Philox4x64-10 is numpy's Philox with key (seed, KEY_DOMAIN), counter (0, i, 0, 0).
    idx = np.array([0, 1, 7, 99_999, 2**40])
    for seed in (0, 5, 2**63 + 12345):
        w = philox_words(seed, idx, 11)
        for row, i in enumerate(idx):
            ref = np.random.Philox(key=seed + (KEY_DOMAIN << 64), counter=[0, int(i), 0, 0]).random_raw(11)
            np.testing.assert_array_equal(w[row], ref, err_msg=f"seed {seed} sample {i}")


@pytest.mark.parametrize("dist", ["uniform", "normal"])
def test_sample_draws_do_not_depend_on_n_or_start(params, dist):
    # analytic: sample i's draws come from its own stream, so any slice of a draw is the draw of that slice.
    spec = MonteCarloSection(distribution=dist)
    whole = draw(params, spec, n=60, seed=9)
    for start, n in ((0, 7), (13, 20), (59, 1)):
        part = draw(params, spec, n=n, seed=9, start=start)
        assert whole.factors.iloc[start:start + n].reset_index(drop=True).equals(part.factors), (start, n)
        np.testing.assert_array_equal(whole.current_ned[start:start + n], part.current_ned)
        np.testing.assert_array_equal(np.asarray(whole.params.derivatives["Nr"])[start:start + n],
                                      part.params.derivatives["Nr"])
    # and different samples get different draws (no stream reused)
    assert whole.factors["Nr"].nunique() == 60


def test_normal_draws_look_normal(params):
    # analytic: xi = ndtri(u) is standard normal: mean ~ 0 (+-4 sigma/sqrt(n)), std ~ 1 (+-5 %) over 4000 draws.
    spec = MonteCarloSection(distribution="normal")
    f = draw(params, spec, n=4000, seed=1).factors["Nr"].to_numpy()
    xi = (f - 1.0) / spec.spread_of("yaw")
    assert abs(xi.mean()) < 4 / np.sqrt(4000) and abs(xi.std() - 1.0) < 0.05, (xi.mean(), xi.std())


def test_every_quantity_has_its_own_word(params):
    # analytic: one stream word per random quantity, in a fixed order; the factor table has one column each.
    names = quantities()
    assert len(set(names)) == len(names)
    assert len(draw(params, MonteCarloSection(), n=3).factors.columns) == len(names)


def _square(chunk, shared):
    return [shared * x * x for x in range(*chunk)]


def _fails(chunk, shared):
    if chunk[0] == 4:
        raise ConfigError("mc.toml", "montecarlo.samples", "bad on purpose")
    return chunk


def test_run_chunks_in_process_order_and_progress():
    # analytic: results in chunk order; progress reaches the total weight.
    seen = []
    out = list(run_chunks(_square, [(0, 3), (3, 5), (5, 6)], shared=2, weights=[3, 2, 1],
                          progress=lambda d, t: seen.append((d, t))))
    assert out == [[0, 2, 8], [18, 32], [50]]
    assert seen == [(3.0, 6.0), (5.0, 6.0), (6.0, 6.0)]


def test_run_chunks_carries_auvcli_errors():
    # analytic: an auvcli error in a chunk keeps its exit status and names the chunk.
    with pytest.raises(AuvcliError) as ei:
        list(run_chunks(_fails, [(0, 4), (4, 8)]))
    assert ei.value.exit_code == 2 and "chunk 1" in str(ei.value) and "bad on purpose" in str(ei.value)


def test_chunk_ranges_cover_once():
    # analytic: consecutive, non-overlapping, covering 0 .. n-1.
    r = chunk_ranges(100, 7)
    assert r[0] == (0, 7) and r[-1] == (98, 100) and len(r) == 15
    assert all(a[1] == b[0] for a, b in zip(r, r[1:], strict=False))
    assert chunk_ranges(5, 1000) == [(0, 5)]


@pytest.fixture(scope="module")
def mc_reference():
    cfg = load_config(None)
    spec = MonteCarloSection(samples=100, seed=4)
    return cfg, spec, run_montecarlo(cfg.vehicle.load(), design_spec(cfg), spec, TINY)


@pytest.mark.parametrize("chunk_size", [7, 13, 50, 1000])
def test_chunked_montecarlo_equals_one_batch(mc_reference, chunk_size):
    # analytic: per-sample streams + independent runs -> byte-identical table and summary for any chunk size.
    cfg, spec, ref = mc_reference
    got = run_montecarlo_chunked(cfg.vehicle.load(), design_spec(cfg), spec, TINY, executor=Executor(chunk_size))
    assert got.to_pandas().to_csv() == ref.to_pandas().to_csv()
    assert got.summary() == ref.summary()
    assert got.worst().equals(ref.worst())
    for law in LAWS:
        np.testing.assert_array_equal(got.success[law], ref.success[law])


@pytest.mark.parametrize("workers, scheduler, timeout, needle", [
    (0, None, 5.0, "--workers"),
    (2, "tcp://127.0.0.1:1", 5.0, "not both"),
    (None, "tcp://a b", 5.0, "--scheduler"),
    (None, None, 0.0, "--timeout-s"),
    (None, None, float("nan"), "--timeout-s"),
])
def test_bad_executor_options(workers, scheduler, timeout, needle):
    with pytest.raises(UsageError) as ei:
        check_executor(workers, scheduler, timeout)
    assert needle in str(ei.value) and "\n" not in str(ei.value)


def test_workers_without_dask_says_install(monkeypatch):
    # analytic: with distributed unimportable, --workers names the extra to install.
    monkeypatch.setitem(sys.modules, "distributed", None)
    with pytest.raises(UsageError) as ei:
        check_executor(2, None, 5.0)
    assert "auvcli[dask]" in str(ei.value)


def test_cli_help_does_not_import_dask():
    # analytic: the default path never imports Dask (it is optional).
    code = ("import sys; from auvcli.cli import load_commands; load_commands(); import auvcli.montecarlo.chunks; "
            "print(any(m.split('.')[0] in ('dask', 'distributed') for m in sys.modules))")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "False", out


@pytest.mark.parametrize("args, needle", [
    (("--workers", "0"), "--workers"),
    (("--workers", "2", "--scheduler", "tcp://127.0.0.1:1"), "not both"),
    (("--chunk-size", "0"), "--chunk-size"),
    (("--timeout-s", "-1"), "--timeout-s"),
])
def test_cli_bad_executor_values_exit_2(cli, one_line_error, tmp_path, args, needle):
    out = tmp_path / "mc"
    res = cli("montecarlo", "--samples", "2", "--out", str(out), *args)
    one_line_error(res, 2, needle)
    assert not out.exists()
