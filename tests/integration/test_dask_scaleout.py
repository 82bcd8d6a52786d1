"""Sweep and design study on the shared Dask LocalCluster of 2 processes: the same bytes as in-process."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

pytest.importorskip("distributed")

from auvcli.config.scenario import load_config  # noqa: E402
from auvcli.config.sections.design import design_spec  # noqa: E402
from auvcli.distributed import Executor  # noqa: E402
from auvcli.output.serialize import json_safe  # noqa: E402
from auvcli.study.spec import StudySection  # noqa: E402


@pytest.fixture(scope="module")
def inputs():
    cfg = load_config(None)
    man = dataclasses.replace(cfg.section("simulation"), duration=6.0, dt=0.1)
    return cfg, cfg.vehicle.load(), man


@pytest.mark.parametrize("chunk_size", [1, 3])
def test_sweep_on_cluster_equals_in_process(dask_client, inputs, chunk_size):
    # analytic: speeds flown in independent chunks, reduced in speed order -> byte-identical table and summary.
    from auvcli.sweep.run import run_sweep

    cfg, params, man = inputs
    sp = np.array([0.6, 0.75, 1.0, 1.5, 1.9])
    args = (params, sp, design_spec(cfg), man, cfg.section("sweep"))
    ref = run_sweep(*args)
    got = run_sweep(*args, executor=Executor(chunk_size, client=dask_client))
    assert got.to_pandas().to_csv() == ref.to_pandas().to_csv()
    assert json_safe(got.summary()) == json_safe(ref.summary())


@pytest.mark.parametrize("chunk_size", [1, 2])
def test_study_on_cluster_equals_in_process(dask_client, inputs, chunk_size):
    # analytic: per-sample streams and independent runs -> byte-identical study table and summary.
    from auvcli.study.run import run_study

    cfg, params, man = inputs
    study = StudySection(pole_sets=((0.0, -0.41, -0.42), (0.0, -0.8, -0.9)), eta=(0.004,), phi=(0.02,),
                         speeds=(1.0, 2.5), mc_samples=2, mc_seed=5)
    args = (params, study, design_spec(cfg), man, cfg.section("montecarlo"))
    ref = run_study(*args)
    got = run_study(*args, executor=Executor(chunk_size, client=dask_client))
    assert got.to_pandas().to_csv() == ref.to_pandas().to_csv()
    assert json_safe(got.summary()) == json_safe(ref.summary())
    # analytic: the 2.5 m/s points have no trim (propeller limit)
    assert got.table["reason"].str.startswith("no trim").sum() == 2
