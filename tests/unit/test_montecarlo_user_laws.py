"""A user's yaw law in the yaw Monte Carlo (issue 25 item 4: ``auvcli montecarlo --laws FILE.py:Name``).

The law flies after sign, tanh and linear on the same samples; with no spread, no current and no
initial heading error every sample is the nominal vehicle, so each of its runs equals ``simulate
--laws`` of that vehicle; the numbers do not depend on the chunking nor on a pickled plan (a Dask
worker's); a depth-plane law is refused in one line.
"""

from __future__ import annotations

import dataclasses
import json
import pickle
from pathlib import Path

import numpy as np
import pytest

from auvcli.control.user_laws import load
from auvcli.vehicle.plant import numba_available

pytestmark = pytest.mark.skipif(not numba_available(), reason="numba not installed")

ROOT = Path(__file__).resolve().parents[2]
SPEC = f"{ROOT / 'examples' / 'heading_pd.py'}:HeadingPD"


@pytest.fixture(scope="module")
def study():
    """The paper config's vehicle, yaw design spec, [montecarlo] and [simulation] sections."""
    import auvcli
    from auvcli.config.sections.design import design_spec

    cfg = auvcli.load_config()
    return cfg.vehicle.load(), design_spec(cfg, command="montecarlo"), cfg.section("montecarlo"), \
        cfg.section("simulation")


@pytest.mark.slow
def test_a_user_law_flies_after_the_three_laws(cli, tmp_path):
    """CLI: the law's rows, summary entry, text-table row and its compiled backend in the loop record."""
    out = tmp_path / "m"
    res = cli("montecarlo", "--samples", "3", "--laws", SPEC, "--out", str(out))
    assert res.code == 0, res.stderr
    assert any(line.startswith("HeadingPD ") for line in res.stdout.splitlines())
    summ = json.loads((out / "summary.json").read_text())
    assert list(summ["laws"]) == ["sign", "tanh", "linear", "HeadingPD"]
    assert summ["loop"]["user_laws"]["HeadingPD"]["backend"] == "numba-compiled-loop"
    rows = (out / "results.csv").read_text().splitlines()[1:]
    assert [r.split(",")[1] for r in rows] == [law for law in summ["laws"] for _ in range(3)]
    assert "HeadingPD" in (out / "index.html").read_text()


def test_without_laws_the_summary_has_no_loop_record(cli, tmp_path):
    """Regression: the study without --laws keeps main's summary keys (no ``loop``) and three laws."""
    res = cli("montecarlo", "--samples", "2", "--json", "--out", str(tmp_path / "m"))
    assert res.code == 0, res.stderr
    summ = json.loads(res.stdout)
    assert "loop" not in summ and list(summ["laws"]) == ["sign", "tanh", "linear"]


def test_each_run_equals_simulate_of_the_same_vehicle(study):
    """Analytic: no spread, no current, no initial heading error -> every sample is the nominal vehicle in
    the [simulation] manoeuvre, so the user law's (and tanh's) metrics equal one ``simulate --laws`` run
    (run_design_and_simulate with user_law) at the Monte Carlo speed, bit for bit (a run does not depend on
    its batch: the same arithmetic)."""
    from auvcli.montecarlo.chunks import run_montecarlo_chunked
    from auvcli.simulate.pipeline import run_design_and_simulate

    params, design, spec, sim = study
    spec = dataclasses.replace(spec, samples=3, current_speed_max=0.0, initial_heading_error=0.0,
                               spread=tuple((g, 0.0) for g, _ in spec.spread))
    law = load(SPEC)
    mc = run_montecarlo_chunked(params, design, spec, sim, users={"HeadingPD": law})
    one, _ = run_design_and_simulate(params, design, sim, [spec.speed], ["tanh"], user_law=law)
    ref, _ = run_design_and_simulate(params, design, sim, [spec.speed], ["tanh"])
    for name, direct in (("HeadingPD", one), ("tanh", ref)):
        assert mc.metrics[name].keys() == direct.metrics.keys()
        for k, v in direct.metrics.items():
            np.testing.assert_array_equal(mc.metrics[name][k], np.repeat(v[0], 3), err_msg=f"{name} {k}")
    assert not np.allclose(mc.metrics["HeadingPD"]["control_energy"], mc.metrics["tanh"]["control_energy"])


@pytest.mark.slow
def test_chunking_and_a_pickled_plan_give_the_same_bytes(cli, tmp_path, study):
    """Regression (invariance): results.csv and summary.json are the same bytes for --chunk-size 1, 2 and
    the default; a plan pickled with its user law (as sent to a Dask worker: the law by file and Name)
    flies a chunk to the same metrics."""
    from auvcli.montecarlo.chunks import make_plan, run_chunk

    cloudpickle = pytest.importorskip("cloudpickle")  # what Dask sends the plan with
    outs = []
    for size in (None, "1", "2"):
        out = tmp_path / f"m{size}"
        res = cli("montecarlo", "--samples", "5", "--laws", SPEC, "--out", str(out),
                  *(("--chunk-size", size) if size else ()))
        assert res.code == 0, res.stderr
        outs.append(((out / "results.csv").read_bytes(), (out / "summary.json").read_bytes()))
    assert outs[0] == outs[1] == outs[2]
    params, design, spec, sim = study
    plan = make_plan(params, design, dataclasses.replace(spec, samples=2), sim, users={"HeadingPD": load(SPEC)})
    a, b = run_chunk((0, 2), plan), run_chunk((0, 2), pickle.loads(cloudpickle.dumps(plan)))
    assert b.metrics.keys() == a.metrics.keys()
    for k, v in a.metrics["HeadingPD"].items():
        np.testing.assert_array_equal(v, b.metrics["HeadingPD"][k], err_msg=k)


def test_a_depth_plane_law_is_refused_in_one_line(cli, one_line_error, tmp_path):
    path = tmp_path / "dive.py"
    path.write_text("plane = 'depth'\n\ndef law(t, dt, x, e, ref, u_trim, p, m):\n    return u_trim + 0.5 * e[1]\n"
                    "\nlaw.plane = 'depth'\n")
    one_line_error(cli("montecarlo", "--samples", "2", "--laws", f"{path}:law", "--out", str(tmp_path / "m")), 2,
                   "--laws", "dive.py:law", "'depth'", "--autopilot coupled")
    assert not (tmp_path / "m").exists()


def test_a_user_law_named_as_a_shipped_one_is_refused(cli, one_line_error, tmp_path):
    path = tmp_path / "lin.py"
    path.write_text("def linear(t, dt, x, e, ref, u_trim, p, m):\n    return u_trim + 0.6 * e[2]\n")
    one_line_error(cli("montecarlo", "--samples", "2", "--laws", f"{path}:linear", "--out", str(tmp_path / "m")), 2,
                   "--laws", "linear", "taken")
