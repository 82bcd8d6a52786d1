"""``auvcli sweep`` end to end: outputs, --json on stdout only, bad grids exit 2."""

from __future__ import annotations

import json

import pandas as pd
import pytest


def _fast_config(folder):
    """configs/sweep.toml with a shorter gain-scheduling manoeuvre (same structure, ~3x cheaper)."""
    from auvcli.resources import configs_dir

    text = (configs_dir() / "sweep.toml").read_text()
    vehicle = (configs_dir() / "vehicles" / "nps_auv_ii.toml").as_posix()
    for a, b in [('file = "vehicles/nps_auv_ii.toml"', f'file = "{vehicle}"'),
                 ("duration_s = 300.0", "duration_s = 80.0"),
                 ("ramp_start_s = 60.0", "ramp_start_s = 10.0"), ("ramp_duration_s = 30.0", "ramp_duration_s = 20.0"),
                 ("course_times_s = [0.0, 150.0]", "course_times_s = [0.0, 40.0]")]:
        assert a in text, a
        text = text.replace(a, b)
    p = folder / "fast.toml"
    p.write_text(text)
    return p


@pytest.fixture(scope="module")
def fast_config(tmp_path_factory):
    return _fast_config(tmp_path_factory.mktemp("cfg"))


@pytest.fixture(scope="module")
def two_runs(tmp_path_factory, fast_config, cli_runner, unrendered_save):
    """The same sweep run twice (in-process) into two folders: (results, folders). The first run
    draws the figures; the second writes placeholders for them (its CSV and JSON files are what
    the byte-identity test compares)."""
    run_cli = cli_runner
    root = tmp_path_factory.mktemp("two")
    outs = [root / "a", root / "b"]
    args = ("sweep", "--config", str(fast_config), "--speeds", "0.75,1.5,1.9", "--json", "--out")
    results = [run_cli(*args, str(outs[0]))]
    with pytest.MonkeyPatch.context() as mp:
        from auvcli.report import sweep_figures

        mp.setattr(sweep_figures, "figure_files", unrendered_save)
        results.append(run_cli(*args, str(outs[1])))
    return results, outs


def test_every_link_of_the_page_resolves(two_runs, broken_links_of):
    # analytic: every href/src is a file of the folder, an anchor of the page or a header link (issue 22 row 2)
    results, outs = two_runs
    assert results[0].code == 0, results[0].stderr
    assert broken_links_of(outs[0]) == []


def test_sweep_writes_csv_and_json(two_runs):
    """regression: a 3-speed sweep writes sweep.csv (one row per speed) and clean JSON on stdout."""
    (res, _), (out, _) = two_runs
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
    assert ("1.9 m/s" in page or "1.9&nbsp;m/s" in page) and "propeller would need" in page, \
        "the infeasible speed and reason must be on the page"
    # issue 22 row 11: the table's pole columns are the model's open-loop poles, and say so
    assert "open-loop pole 2, Re" in page and "open-loop pole 3, Re" in page and ">pole 2 <" not in page


@pytest.mark.parametrize("grid", ["2.0:0.5", "0.5:2.0:0", "0.5:2.0:-0.1", "abc", "0:1", "0.5:1:2:3"])
def test_bad_grids_exit_2(cli, one_line_error, tmp_path, grid):
    """Bad --speeds: one-line usage error, exit 2, nothing written."""
    out = tmp_path / "sw"
    res = cli("sweep", "--speeds", grid, "--out", str(out))
    one_line_error(res, 2, "speeds")
    assert not out.exists()


def test_refuses_foreign_folder(cli, one_line_error, tmp_path):
    """analytic (issue 7 contract): a non-empty folder auvcli did not write is refused without --force."""
    out = tmp_path / "mine"
    out.mkdir()
    (out / "keep.txt").write_text("x")
    res = cli("sweep", "--speeds", "0.75,1.5", "--out", str(out))
    one_line_error(res, 2, "--force")
    assert (out / "keep.txt").read_text() == "x"


# --------------------------------------------------------------------------- reproducibility


def test_two_runs_give_byte_identical_files(two_runs):
    """analytic (issue 7): the same inputs give the same bytes in every CSV and JSON file, including
    provenance.json (config, versions, git revision, seed); only the marker file may differ."""
    results, outs = two_runs
    assert all(r.code == 0 for r in results), [r.stderr for r in results]
    files = sorted(p.name for p in outs[0].iterdir() if p.suffix in (".csv", ".json") and not p.name.startswith("."))
    assert {"sweep.csv", "sweep.json", "provenance.json", "schedule.json", "schedule_trace.csv"} <= set(files), files
    for f in files:
        assert (outs[0] / f).read_bytes() == (outs[1] / f).read_bytes(), f"{f} differs between identical runs"
    prov = json.loads((outs[0] / "provenance.json").read_text())
    assert list(prov) == ["config", "versions", "git", "seed", "extra"], list(prov)
    assert prov["extra"]["speeds_mps"] == [0.75, 1.5, 1.9]
    text = (outs[0] / "provenance.json").read_text()
    assert '"date"' not in text and '"hostname"' not in text, "volatile fields belong in the marker"
    marker = json.loads((outs[1] / ".auvcli-output.json").read_text())
    assert marker["run"]["date"] and str(outs[1]) in marker["run"]["command"], marker
    assert "git revision" in (outs[0] / "index.html").read_text(), "the page shows the git revision"


def test_sweep_json_rounds_degrees(two_runs):
    """analytic: degrees in sweep.json are rounded to 1e-9 (30, not 29.999999999999996)."""
    s = json.loads((two_runs[1][0] / "sweep.json").read_text())
    assert s["manoeuvre"]["course_deg"] == [30.0], s["manoeuvre"]["course_deg"]
    assert s["feasibility"]["course_tolerance_deg"] == 0.5


# --------------------------------------------------------------------------- interruption and errors


def _siblings(tmp_path):
    return sorted(p.name for p in tmp_path.iterdir() if p.name.startswith("."))


def test_ctrl_c_in_the_middle_leaves_nothing(cli, one_line_error, tmp_path, monkeypatch, fast_config):
    """Ctrl-C after sweep.csv was written (in the schedule stage): exit 130, one line, no target
    folder and no hidden temporary sibling."""
    import importlib

    seen = []

    def interrupted(*a, **k):
        seen.append(sorted(p.name for p in tmp_path.glob(".sw.tmp-*/*")))
        raise KeyboardInterrupt

    monkeypatch.setattr(importlib.import_module("auvcli.sweep.schedule"), "fly_schedule", interrupted)
    out = tmp_path / "sw"
    res = cli("sweep", "--config", str(fast_config), "--speeds", "0.75,1.5", "--out", str(out))
    assert seen and "sweep.csv" in seen[0], f"the interrupt should come after sweep.csv was written: {seen}"
    one_line_error(res, 130, "interrupted")
    assert not out.exists() and _siblings(tmp_path) == [], _siblings(tmp_path)


def test_error_after_progress_started_is_one_line(cli, one_line_error, tmp_path, monkeypatch):
    """An error raised once the progress bar is running still gives exactly one stderr line."""
    from auvcli.errors import InfeasibleError
    from auvcli.sweep import run

    def boom(*a, on_stage=None, **k):
        on_stage("trim")
        raise InfeasibleError("no trim (test)")

    monkeypatch.setattr(run, "run_sweep", boom)
    out = tmp_path / "sw"
    res = cli("sweep", "--speeds", "0.75,1.5", "--out", str(out))
    one_line_error(res, 3, "no trim (test)")
    assert not out.exists() and _siblings(tmp_path) == []


@pytest.mark.parametrize("sig", ["SIGINT", "SIGTERM"])
def test_signal_to_a_running_sweep_subprocess(tmp_path, sig):
    """A real signal to the `auvcli` console script running a sweep, once its temporary folder
    exists: exit 130, one line on stderr, no target folder, no hidden temporary sibling (SIGTERM
    is handled like Ctrl-C)."""
    import os
    import signal
    import subprocess
    import sys
    import time
    from pathlib import Path

    script = Path(sys.executable).with_name("auvcli")
    # `python -m auvcli` would also do, but CPython 3.11 then sometimes ends a handled Ctrl-C by
    # re-raising SIGINT (exit -2; a shell shows 130 either way) when the interrupt lands inside an
    # exec() of a string (e.g. a dataclass being created during a lazy import).
    cmd = [str(script)] if script.exists() else [sys.executable, "-m", "auvcli"]
    ok = (130,) if script.exists() else (130, -2)
    out = tmp_path / "sw"
    proc = subprocess.Popen([*cmd, "sweep", "--speeds", "0.5:2.0:0.01", "--out", str(out)],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                            env={**os.environ, "PYTHONUNBUFFERED": "1"},
                            # a CI job started with Ctrl-C ignored must not pass that on to the child
                            preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL))
    try:
        deadline = time.monotonic() + 60
        while not _siblings(tmp_path) and proc.poll() is None and time.monotonic() < deadline:
            time.sleep(0.02)
        assert proc.poll() is None, f"the sweep ended before the signal: {proc.returncode}, {proc.stderr.read()!r}"
        assert _siblings(tmp_path), "no temporary folder appeared"
        time.sleep(0.3)
        proc.send_signal(getattr(signal, sig))
        _, err = proc.communicate(timeout=60)
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait()
    assert proc.returncode in ok, f"{sig}: exit {proc.returncode}, stderr {err!r}"
    assert err.count("\n") == 1 and "interrupted" in err and "Traceback" not in err, err
    assert not out.exists() and _siblings(tmp_path) == [], _siblings(tmp_path)


# --------------------------------------------------------------------------- validation before work


@pytest.fixture
def no_work(monkeypatch):
    """Fail the test if the sweep stage is reached (the check must come first)."""
    from auvcli.sweep import run

    def forbidden(*a, **k):
        raise AssertionError("run_sweep was called: the input should have been refused before any work")

    monkeypatch.setattr(run, "run_sweep", forbidden)


def _cfg(tmp_path, text):
    from auvcli.resources import configs_dir

    p = tmp_path / "bad.toml"
    vehicle = (configs_dir() / "vehicles" / "nps_auv_ii.toml").as_posix()
    p.write_text(f'[vehicle]\nfile = "{vehicle}"\n' + text)
    return p


@pytest.mark.parametrize("text, needles", [
    ('[design]\nmodel = "printed-eq10"\n', ["design.model", "printed-eq10", "0.75 m/s"]),
    ("[sweep.schedule]\nend_speed_mps = 2.5\n", ["sweep.schedule.end_speed_mps", "2.5", "1500 rpm"]),
    ("[sweep.schedule]\nstart_speed_mps = 0.01\n", ["sweep.schedule.start_speed_mps", "0.01", "[0.05, 10]"]),
    ("[sweep.schedule]\nfixed_design_speed_mps = 1.95\n", ["sweep.schedule.fixed_design_speed_mps", "rpm"]),
    ('[sweep]\nspeeds = "0.5:12:0.5"\n', ["sweep.speeds", "10.5", "[0.05, 10]"]),
])
def test_config_refused_before_work(cli, one_line_error, tmp_path, no_work, text, needles):
    """Inputs that depend on the vehicle or another section: exit 2 naming file and key, before the sweep."""
    cfg = _cfg(tmp_path, text)
    out = tmp_path / "sw"
    res = cli("sweep", "--config", str(cfg), "--out", str(out))
    one_line_error(res, 2, str(cfg), *needles)
    assert not out.exists()


@pytest.mark.parametrize("grid, bad", [("0.5,12", "12"), ("0.01:0.5", "0.01"), ("9.5:10.5:0.5", "10.5")])
def test_speeds_outside_trim_range_exit_2(cli, one_line_error, tmp_path, no_work, grid, bad):
    """analytic: trim's model range is [MIN_SPEED, MAX_SPEED] = [0.05, 10] m/s; a grid speed outside -> exit 2."""
    out = tmp_path / "sw"
    res = cli("sweep", "--speeds", grid, "--out", str(out))
    one_line_error(res, 2, "--speeds", bad, "[0.05, 10]")
    assert not out.exists()


def test_one_speed_skips_the_schedule_with_a_note(cli, tmp_path, fast_config, unrendered_figures):
    """A one-speed sweep writes its outputs and says why there is no gain schedule (no exit 2)."""
    out = tmp_path / "one"
    res = cli("sweep", "--speeds", "0.75", "--out", str(out), "--json", "--config", str(fast_config))
    assert res.code == 0, res.stderr
    data = json.loads(res.stdout)
    assert "gain scheduling skipped" in data["schedule"]["skipped"], data["schedule"]
    assert json.loads((out / "schedule.json").read_text()) == data["schedule"]
    assert not (out / "schedule.png").exists()
    assert "gain scheduling skipped" in (out / "index.html").read_text()


def test_large_gains_keep_the_table_aligned_and_one_speed_is_singular(cli, tmp_path, fast_config, unrendered_figures):
    """Poles 100x faster than the paper's give gains of ~1e5 (regression: K_v 183786.6691 at 0.75 m/s): every
    cell stays inside its column on stdout and is at most 10 characters on the page; one speed is "1 speed"."""
    import re

    cfg = tmp_path / "big.toml"
    text = fast_config.read_text()
    assert "poles = [0.0, -0.41, -0.42]" in text
    cfg.write_text(text.replace("poles = [0.0, -0.41, -0.42]", "poles = [0.0, -40.0, -42.0]"))
    out = tmp_path / "big"
    res = cli("sweep", "--speeds", "0.75", "--out", str(out), "--config", str(cfg))
    assert res.code == 0, res.stderr
    lines = res.stdout.splitlines()
    assert lines[0].startswith("NPS AUV II: sweep over 1 speed (") and "speeds" not in lines[0], lines[0]
    head, row = lines[1], lines[2]
    # regression: right-aligned; each header names its unit (new-user finding: the gains had none)
    ends = [m.end() for m in re.finditer(r"u0 m/s|K_v s/m|K_r s|gain rad|settle s|\S+", head[:head.index("feasible")])]
    for e in ends:  # each column's last character, and a space after it
        assert row[e - 1] != " " and row[e] == " ", (e, head, row)
    assert len(ends) == 6 and row[ends[-1]:].startswith("  NO: "), (head, row)
    page = (out / "index.html").read_text()
    assert "<p>1 speed from" in page
    cells = re.findall(r"<td>(-?[0-9][^<]*)</td>", page[page.index("<th>u0"):])
    assert cells and max(map(len, cells)) <= 10, cells


def test_all_infeasible_grid_skips_the_schedule(cli, tmp_path, fast_config, unrendered_figures):
    """analytic: 1.9 and 2.0 m/s are beyond the 1500 rpm propeller limit: both flagged, no schedule."""
    out = tmp_path / "hi"
    res = cli("sweep", "--speeds", "1.9:2.0", "--out", str(out), "--config", str(fast_config))
    assert res.code == 0, res.stderr
    assert "gain scheduling skipped" in res.stdout
    df = pd.read_csv(out / "sweep.csv")
    assert (~df.feasible).all() and df.reason.str.contains("propeller").all(), df.reason.tolist()
