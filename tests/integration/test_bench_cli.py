"""``auvcli bench`` end to end (tiny sizes: correctness of the report, never its speed)."""

from __future__ import annotations

import json

import pytest


def test_bench_json_keys(cli, tmp_path):
    """regression: the documented keys; ratio = best / loop (no timing is asserted)."""
    from auvcli.resources import configs_dir

    text = (configs_dir() / "paper.toml").read_text(encoding="utf-8")
    assert "duration_s = 200.0" in text
    cfg = tmp_path / "short.toml"  # a 10 s manoeuvre: the B = 1 ratio flies the whole [simulation] run
    cfg.write_text(text.replace("duration_s = 200.0", "duration_s = 10.0", 1), encoding="utf-8")
    res = cli("bench", "--batches", "1,8", "--steps", "3", "--repeat", "1", "--loop-vehicles", "2", "--json",
              "--config", str(cfg))
    assert res.code == 0, res.stderr
    data = json.loads(res.stdout)
    for k in ("best_steps_per_s", "ratio_vs_loop", "batches", "loop", "machine", "targets"):
        assert k in data, k
    assert [r["batch"] for r in data["batches"]] == [1, 8]
    best = max(r[f"{n}_steps_per_s"] for r in data["batches"] for n in data["backends"])
    assert data["best_steps_per_s"] == best
    assert data["ratio_vs_loop"] == pytest.approx(best / data["loop"]["steps_per_s"])
    rat = data["ratios"]
    assert set(rat["targets"]) <= set(rat["ratios"]) and set(rat["met"]) == set(rat["targets"])
    assert rat["one_full_steps"] == 200  # analytic: 10 s / 0.05 s
    t = rat["times_s"]
    # analytic: each side the best of both rounds that time it (the same number of runs each)
    assert rat["ratios"]["threads_2_vs_1"] == pytest.approx(
        min(t["batch_compiled_1_thread"], t["batch_compiled_1_thread_again"])
        / min(t["batch_compiled_2_threads"], t["batch_compiled_2_threads_again"]))


def test_bench_markdown(cli):
    """regression: the default output is a markdown table with the machine line."""
    res = cli("bench", "--batches", "2", "--steps", "2", "--repeat", "1", "--loop-vehicles", "1", "--no-ratios")
    assert res.code == 0, res.stderr
    assert res.stdout.startswith("| batch B |") and "Machine:" in res.stdout


@pytest.mark.parametrize("args, needle", [
    (["--batches", "0,4"], "--batches"), (["--batches", "a,b"], "--batches"), (["--steps", "0"], "--steps"),
    (["--repeat", "0"], "--repeat"), (["--batches", ""], "--batches: empty"),
    (["--batches", "1,,16"], "--batches"), (["--batches", "1,1"], "must not repeat"),
    (["--threads", "0"], "--threads"),
])
def test_bench_bad_input(cli, one_line_error, args, needle):
    one_line_error(cli("bench", *args), 2, needle)
