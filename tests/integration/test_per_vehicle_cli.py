"""Several vehicles in one command (``--vehicle nps_auv_ii,remus100``, auvcli/cli/per_vehicle.py), in-process.

Each vehicle is flown as alone into ``--out/<vehicle>`` and the vehicles are reported side by side
(``follow``: the laws' metrics; ``sweep``: the feasible speed range).
"""

from __future__ import annotations

import json
from pathlib import Path


def test_follow_two_vehicles_side_by_side(cli, tmp_path: Path):
    out = tmp_path / "f"
    r = cli("follow", "--vehicle", "nps_auv_ii,remus100", "--laws", "smc,pid", "--out", str(out), "--json")
    assert r.code == 0, r.stderr
    rec = json.loads(r.stdout)
    assert rec["vehicle"] == ["nps_auv_ii", "remus100"]
    assert list(rec["vehicles"]) == ["nps_auv_ii", "remus100"]
    # analytic: one side-by-side row per vehicle and law, in order
    assert [(row["vehicle"], row["law"]) for row in rec["side_by_side"]] == [
        ("NPS AUV II", "smc"), ("NPS AUV II", "pid"), ("REMUS 100", "smc"), ("REMUS 100", "pid")]
    # regression (example mission, default sensors, this branch): every run finishes
    assert all(row["finished"] == "1/1" for row in rec["side_by_side"]), rec["side_by_side"]
    assert (out / "nps_auv_ii" / "index.html").is_file() and (out / "remus100" / "index.html").is_file()


def test_follow_two_vehicles_text_table(cli, tmp_path: Path):
    r = cli("follow", "--vehicle", "nps_auv_ii,remus100", "--laws", "smc", "--ideal-sensors",
            "--out", str(tmp_path / "f"))
    assert r.code == 0, r.stderr
    tail = r.stdout.splitlines()[-4:]
    assert tail[0].startswith("vehicle · law") and tail[1].startswith("NPS AUV II · SMC")
    assert tail[2].startswith("REMUS 100 · SMC")
    assert tail[3].startswith(f"wrote {tmp_path / 'f'}/index.html")  # the page with both vehicles


def test_sweep_two_vehicles_feasible_range(cli, tmp_path: Path):
    r = cli("sweep", "--vehicle", "nps_auv_ii,remus100", "--speeds", "1.0,1.5", "--out", str(tmp_path / "s"),
            "--json")
    assert r.code == 0, r.stderr
    rows = json.loads(r.stdout)["side_by_side"]
    assert [row["vehicle"] for row in rows] == ["NPS AUV II", "REMUS 100"]
    # regression (paper config's yaw manoeuvre): the NPS AUV II is feasible at both speeds
    assert rows[0]["feasible_min_mps"] == 1.0 and rows[0]["feasible_max_mps"] == 1.5
    assert rows[1]["speeds"] == 2


def test_repeated_or_empty_vehicle_is_refused(cli, tmp_path: Path):
    for bad in ("remus100,remus100", "remus100,"):
        r = cli("follow", "--vehicle", bad, "--out", str(tmp_path / "x"))
        # analytic: one line, exit 2 (usage), nothing written
        assert r.code == 2 and r.stderr.count("\n") == 1 and "--vehicle" in r.stderr, r.stderr
        assert not (tmp_path / "x").exists()
