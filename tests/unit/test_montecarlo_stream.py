"""The streamed Monte Carlo (auvcli.montecarlo.stream): results.csv written chunk by chunk is the
in-memory table's bytes for any chunk size, the summary and the worst samples are the same, the
worst samples' factors redrawn from their streams equal the drawn ones, and a chunk's packed
models are released after it."""

from __future__ import annotations

import functools

import numpy as np
import pytest

from auvcli.config.scenario import load_config
from auvcli.config.sections.design import design_spec
from auvcli.config.sections.montecarlo import MonteCarloSection
from auvcli.config.sections.simulation import SimulationSection
from auvcli.distributed import Executor
from auvcli.montecarlo import chunks as C
from auvcli.montecarlo.run import LAWS, SUMMARY_KEYS, run_montecarlo
from auvcli.montecarlo.sampling import draw, draw_factors
from auvcli.montecarlo.stream import ResultsTable, SampleIndex, reduce_streamed
from auvcli.output.serialize import csv_text
from auvcli.simulate import CourseProfile, DisturbanceProfile
from auvcli.simulate.blocks import plant

# A very short manoeuvre (8 s at dt 0.1 s, 10 deg step at 1 s), as in test_distributed.py.
TINY = SimulationSection(duration=8.0, dt=0.1, course=CourseProfile.from_degrees([(1.0, 10.0)]),
                         disturbance=DisturbanceProfile("sinusoid", 4.0, 10.0, period_s=20.0))


@pytest.fixture(scope="module")
def reference():
    cfg = load_config(None)
    spec = MonteCarloSection(samples=40, seed=3)
    return cfg, spec, run_montecarlo(cfg.vehicle.load(), design_spec(cfg), spec, TINY)


def _streamed(cfg, spec, path, chunk_size):
    table = ResultsTable(path)
    return C.run_montecarlo_chunked(cfg.vehicle.load(), design_spec(cfg), spec, TINY,
                                    executor=Executor(chunk_size),
                                    reduce=functools.partial(reduce_streamed, table=table))


@pytest.mark.parametrize("chunk_size", [1, 13, 40])
def test_streamed_table_and_summary_equal_in_memory(reference, tmp_path, chunk_size):
    # analytic: a CSV row's text depends only on its row, rows are joined in (law, sample) order
    # -> the same bytes as the whole table written at once; the summary reads the same arrays.
    cfg, spec, ref = reference
    got = _streamed(cfg, spec, tmp_path / "results.csv", chunk_size)
    assert (tmp_path / "results.csv").read_text(encoding="utf-8") == csv_text(ref.to_pandas())
    assert sorted(p.name for p in tmp_path.iterdir()) == ["results.csv"]  # the part files are gone
    assert got.summary() == ref.summary()
    assert got.worst(count=20).equals(ref.worst(count=20))
    assert got.by_current_speed() == ref.by_current_speed()
    for law in LAWS:
        np.testing.assert_array_equal(got.success[law], ref.success[law])
        assert set(got.metrics[law]) == set(SUMMARY_KEYS)  # only the summary's columns are kept
    with pytest.raises(ValueError, match="streamed"):
        got.to_pandas()


def test_redrawn_factor_rows_equal_the_draw(params):
    # analytic: sample i's factors depend only on (seed, i): any indices, any order, equal the rows of a draw.
    spec = MonteCarloSection(samples=50, seed=11, distribution="normal")
    whole = draw(params, spec)
    idx = np.array([49, 0, 17, 17, 3])
    assert draw_factors(spec, idx).equals(whole.factor_rows(idx))
    assert SampleIndex(spec, whole.current_speed_mps, spec.seed).factor_rows(idx).equals(whole.factor_rows(idx))


def test_chunk_releases_its_packed_models(reference):
    # analytic: after a chunk, the plant's remembered packed models (the chunk's) are gone.
    cfg, spec, _ = reference
    p = C.make_plan(cfg.vehicle.load(), design_spec(cfg), spec, TINY, backend="numba")
    C.run_chunk((0, 5), p)
    assert plant._PACKED == []


def test_results_table_refuses_other_columns(tmp_path):
    # analytic: a chunk with other columns than the first would make a table that does not parse.
    import pandas as pd

    t = ResultsTable(tmp_path / "r.csv")
    t.add({"a": pd.DataFrame({"x": [1.0]})})
    with pytest.raises(ValueError, match="differ"):
        t.add({"a": pd.DataFrame({"y": [1.0]})})


@pytest.mark.slow
def test_coupled_streamed_equals_in_memory(tmp_path):
    # analytic: the coupled Monte Carlo's streamed rows (chunks of 2 of 5 samples: sign, tanh, ismc) are the
    # in-memory table's bytes; its summary, read from the kept columns, is the in-memory summary.
    import math

    from auvcli.autopilot.montecarlo import run_coupled_montecarlo
    from auvcli.autopilot.spec import ManoeuvreSpec
    from auvcli.config.sections.dive import dive_design_spec

    cfg = load_config(None)
    args = (cfg.vehicle.load(), design_spec(cfg), lambda u: dive_design_spec(cfg, u),
            MonteCarloSection(samples=5, seed=5),
            ManoeuvreSpec(duration=12.0, depth_steps=((2.0, 16.0),), course_steps=((2.0, math.radians(30.0)),),
                          switching=("tanh", "ismc"), law_tuning=cfg.section("design").tuning))
    ref = run_coupled_montecarlo(*args)
    table = ResultsTable(tmp_path / "results.csv")
    got = run_coupled_montecarlo(*args, executor=Executor(chunk_size=2),
                                 reduce=functools.partial(reduce_streamed, table=table))
    assert (tmp_path / "results.csv").read_text(encoding="utf-8") == csv_text(ref.to_pandas())
    assert got.summary() == ref.summary() and len(got.summary()["laws"]) == 3
    with pytest.raises(ValueError, match="streamed"):
        got.to_pandas()


def _edge_table():
    import pandas as pd

    f = np.array([0.1, -0.0, np.nan, np.inf, -np.inf, 1e-300, 123456789012345.0, 2.0 / 3.0])
    return pd.DataFrame({"sample": np.arange(8), "law": ["sign", "tanh", "nan", "linear", "my_law", "x", "y", "z"],
                         "success": [True, False] * 4, "metric": f, "all_nan": np.full(8, np.nan),
                         "reversals": np.arange(8, dtype=np.int32) - 3})


def test_table_text_is_csv_text(monkeypatch):
    # analytic: table_text writes csv_text's cell rule directly (float_format % x, NaN empty, ints, True/False,
    # strings as they are): the same header and rows, on finite, signed-zero, NaN, infinite and tiny floats.
    from auvcli.montecarlo import stream
    from auvcli.montecarlo.stream import table_text

    df = _edge_table()
    with monkeypatch.context() as mp:  # this table takes the fast path (pandas is not asked)
        mp.setattr(stream, "csv_text", None)
        table_text(df)
    head, body = table_text(df)
    assert head + "\n" + body == csv_text(df)
    head, body = table_text(df, "%.3e")
    assert head + "\n" + body == csv_text(df, float_format="%.3e")
    head, body = table_text(df.iloc[:0])
    assert head + "\n" + body == csv_text(df.iloc[:0])


@pytest.mark.parametrize("change", ["quoted string", "missing string", "float32", "quoted column"])
def test_table_text_leaves_other_tables_to_pandas(change):
    # analytic: a cell or column name the csv module would quote, a missing string or another dtype goes
    # through csv_text itself: still the same bytes.
    from auvcli.montecarlo.stream import table_text

    df = _edge_table()
    if change == "quoted string":
        df["law"] = ["a,b", 'say "x"', "line\nbreak", "", "e", "f", "g", "h"]
    elif change == "missing string":
        df["law"] = ["a", None, "c", "d", "e", "f", "g", "h"]
    elif change == "float32":
        df["metric"] = df["metric"].astype(np.float32)
    else:
        df = df.rename(columns={"metric": "a,b"})
    head, body = table_text(df)
    assert head + "\n" + body == csv_text(df)
