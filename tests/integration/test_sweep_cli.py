"""``auvcli sweep`` end to end: outputs, --json on stdout only, bad grids exit 2."""

from __future__ import annotations

import json

import pandas as pd
import pytest


def test_sweep_writes_csv_and_json(cli, tmp_path):
    """regression: a 3-speed sweep writes sweep.csv (one row per speed) and clean JSON on stdout."""
    out = tmp_path / "sw"
    res = cli("sweep", "--speeds", "0.75,1.5,1.9", "--out", str(out), "--json")
    assert res.code == 0, res.stderr
    data = json.loads(res.stdout)  # stdout holds only the JSON (progress goes to stderr)
    assert data["n_speeds"] == 3 and data["infeasible_speeds_mps"] == [1.9], data["infeasible_speeds_mps"]
    df = pd.read_csv(out / "sweep.csv")
    assert df.speed_mps.tolist() == [0.75, 1.5, 1.9]
    assert df.feasible.tolist() == [True, True, False]
    for f in ("provenance.json", "index.html", "gains.png", "poles.png", "metrics.png", "model.png",
              "schedule.png", "schedule.json"):
        assert (out / f).exists(), f"missing {f}"
    sched = data["schedule"]["runs"]
    assert [r["label"] for r in sched] == ["gain-scheduled", "fixed 0.75 m/s"], sched
    page = (out / "index.html").read_text()
    assert "1.9 m/s" in page and "propeller would need" in page, "the infeasible speed and reason must be on the page"


@pytest.mark.parametrize("grid", ["2.0:0.5", "0.5:2.0:0", "0.5:2.0:-0.1", "abc", "0:1", "0.5:1:2:3"])
def test_bad_grids_exit_2(cli, one_line_error, tmp_path, grid):
    """Bad --speeds: one-line usage error, exit 2, nothing written."""
    out = tmp_path / "sw"
    res = cli("sweep", "--speeds", grid, "--out", str(out))
    one_line_error(res, 2, "speeds")
    assert not out.exists()


def test_refuses_foreign_folder(cli, one_line_error, tmp_path):
    """A non-empty folder auvcli did not write is refused without --force."""
    out = tmp_path / "mine"
    out.mkdir()
    (out / "keep.txt").write_text("x")
    res = cli("sweep", "--speeds", "0.75,1.5", "--out", str(out))
    one_line_error(res, 2, "--force")
    assert (out / "keep.txt").read_text() == "x"
