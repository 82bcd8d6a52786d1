"""Scale-out of sweep and study without a cluster: same bytes for any chunk size (in-process),
study rows for infeasible points, the Pareto front, Ctrl-C, bad [study] and executor values."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from auvcli.config.scenario import load_config
from auvcli.config.sections.design import design_spec
from auvcli.distributed import Executor
from auvcli.output.serialize import json_safe
from auvcli.resources import configs_dir

VEHICLE = (configs_dir() / "vehicles" / "nps_auv_ii.toml").as_posix()

# A tiny study: 2 pole sets x 1 eta x 1 phi x 2 speeds (2.5 m/s needs more than the propeller limit); the
# 1.0 m/s points settle in 20 s (in 8 s they do not).
STUDY = f"""[vehicle]
file = "{VEHICLE}"

[design]
delta_f_bound = 0.002

[simulation]
duration_s = 20.0
dt_s = 0.1

[[simulation.course]]
time_s = 1.0
heading_deg = 5.0

[study]
mc_samples = 3
mc_seed = 4

[study.grid]
poles = [[0.0, -0.41, -0.42], [0.0, -0.8, -0.9]]
eta = [0.004]
phi = [0.02]
speeds_mps = [1.0, 2.5]
"""

# A tiny sweep: 10 s manoeuvre, short gain-scheduling run.
SWEEP = f"""[vehicle]
file = "{VEHICLE}"

[design]
poles = [0.0, -0.41, -0.42]
eta_rule = "proportional"
eta_ref = 0.002
eta_ref_speed_mps = 0.75

[simulation]
duration_s = 10.0
dt_s = 0.1

[[simulation.course]]
time_s = 1.0
heading_deg = 10.0

[sweep.schedule]
start_speed_mps = 0.75
end_speed_mps = 1.5
ramp_start_s = 2.0
ramp_duration_s = 4.0
duration_s = 12.0
dt_s = 0.1
course_times_s = [0.0, 6.0]
course_deg = [10.0, -10.0]
"""


@pytest.fixture(scope="module")
def study_cfg(tmp_path_factory):
    p = tmp_path_factory.mktemp("study") / "study.toml"
    p.write_text(STUDY)
    return p


@pytest.fixture(scope="module")
def study_ref(study_cfg):
    from auvcli.study.run import run_study

    cfg = load_config(study_cfg)
    args = (cfg.vehicle.load(), cfg.section("study"), design_spec(cfg), cfg.section("simulation"),
            cfg.section("montecarlo"))
    return args, run_study(*args)


def test_study_same_bytes_for_any_chunk_size(study_ref):
    # analytic: chunks are pure (per-sample streams, runs do not interact), reduced in point order.
    from auvcli.study.run import run_study

    args, ref = study_ref
    for k in (1, 3):
        got = run_study(*args, executor=Executor(k))
        assert got.to_pandas().to_csv() == ref.to_pandas().to_csv(), k
        assert json_safe(got.summary()) == json_safe(ref.summary()), k


def test_study_infeasible_points_are_rows_with_a_reason(study_ref):
    # analytic: 2.5 m/s needs more than the 1500 rpm propeller limit -> no trim; such rows are off the front.
    _, ref = study_ref
    t = ref.table
    assert len(t) == 4
    bad = t[t["speed_mps"] == 2.5]
    assert not bad["feasible"].any() and bad["reason"].str.contains("no trim").all(), bad["reason"].tolist()
    assert not bad["on_front"].any() and bad["settling_time_s"].isna().all()
    good = t[t["speed_mps"] == 1.0]
    assert good["feasible"].all() and (good["reason"] == "").all()
    assert np.isfinite(good["rudder_total_variation_rad"]).all() and good["mc_success_rate"].between(0, 1).all()


def test_study_points_that_do_not_settle_are_infeasible(cli, study_cfg, tmp_path):
    # issue 22 row 11: "feasible" counted points whose nominal run never settles. Regression: in 8 s the
    # 1.0 m/s points are still outside the 0.5 deg band, so no point is feasible (main said 2).
    import json

    cfg = tmp_path / "short.toml"
    cfg.write_text(study_cfg.read_text().replace("duration_s = 20.0", "duration_s = 8.0"))
    res = cli("study", "--config", str(cfg), "--out", str(tmp_path / "st"), "--json")
    assert res.code == 0, res.stderr
    s = json.loads(res.stdout)
    assert s["n_points"] == 4 and s["n_feasible"] == 0 and s["n_front"] == 0, s
    assert s["infeasible"]["nominal run not settled (|heading error| outside the 0.5 deg band at the end)"] == 2, s
    res = cli("study", "--config", str(cfg), "--out", str(tmp_path / "st"))
    assert res.code == 0, res.stderr
    assert "4 points, 0 feasible (designed, flown and settled)" in res.stdout, res.stdout


def test_study_of_one_point_says_point(cli, study_cfg, tmp_path):
    # issue 22 row 11: "1 points"; a one-point grid with one Monte Carlo sample
    cfg = tmp_path / "one.toml"
    text = study_cfg.read_text().replace("poles = [[0.0, -0.41, -0.42], [0.0, -0.8, -0.9]]",
                                         "poles = [[0.0, -0.8, -0.9]]").replace("speeds_mps = [1.0, 2.5]",
                                                                                "speeds_mps = [1.0]")
    cfg.write_text(text.replace("mc_samples = 3", "mc_samples = 1"))
    out = tmp_path / "st"
    res = cli("study", "--config", str(cfg), "--out", str(out))
    assert res.code == 0, res.stderr
    assert "design study (grid): 1 point, " in res.stdout and "Monte Carlo 1 sample per point" in res.stdout, res.stdout
    assert "1 points" not in (out / "index.html").read_text() and "1 design point," in (out / "index.html").read_text()


def test_study_figure_options(cli, study_cfg, tmp_path, figure_options_checked):
    # issue 22 row 7: the same --format / --dpi / --self-contained as the other reports
    out = tmp_path / "st"
    res = cli("study", "--config", str(study_cfg), "--out", str(out), "--format", "png,svg", "--dpi", "60",
              "--self-contained")
    assert res.code == 0, res.stderr
    figure_options_checked(out, ["pareto"], {"pareto": 9.5})
    res = cli("study", "--config", str(study_cfg), "--out", str(tmp_path / "x"), "--dpi", "5")
    assert res.code == 2 and "--dpi" in res.stderr and not (tmp_path / "x").exists(), res.stderr


def test_study_front_is_not_dominated(study_ref):
    # analytic: no feasible row is at least as good in every objective and better in one than a front row.
    _, ref = study_ref
    t = ref.table[ref.table["feasible"]]
    X = np.stack([t["settling_time_s"], t["rudder_total_variation_rad"], -t["mc_success_rate"]], 1)
    X = np.where(np.isnan(X), np.inf, X)
    for i in np.flatnonzero(t["on_front"].to_numpy()):
        dom = np.all(X <= X[i], 1) & np.any(X < X[i], 1)
        assert not dom.any(), (i, t.iloc[np.flatnonzero(dom)])
    assert ref.summary()["n_front"] == int(ref.table["on_front"].sum())


def test_api_study_is_the_library_study(study_ref, study_cfg):
    # regression: auvcli.study calls run_study with the config's sections, as the CLI does
    import pandas as pd

    import auvcli

    pd.testing.assert_frame_equal(auvcli.study(study_cfg).to_pandas(), study_ref[1].to_pandas())


def test_random_points_do_not_depend_on_their_count():
    # analytic: point i of a random search comes from its own stream.
    from auvcli.study.spec import StudySection

    a = StudySection(mode="random", points=9, seed=3).points_table()
    b = StudySection(mode="random", points=4, seed=3).points_table()
    assert a.iloc[:4].reset_index(drop=True).equals(b)
    assert (a["pole1"] == 0).all() and a["pole2"].between(-1.0, -0.2).all()


def test_study_cli_writes_outputs(cli, study_cfg, tmp_path, broken_links_of):
    # analytic: every listed file is written; --json on stdout carries the same counts as study.json.
    import json

    out = tmp_path / "st"
    res = cli("study", "--config", str(study_cfg), "--out", str(out), "--json")
    assert res.code == 0, res.stderr
    for f in ("study.csv", "pareto.csv", "study.json", "pareto.png", "provenance.json", "index.html"):
        assert (out / f).is_file(), f
    s = json.loads(res.stdout)
    assert s["n_points"] == 4 and s["n_feasible"] == 2
    assert json.loads((out / "study.json").read_text())["n_front"] == s["n_front"]
    assert 'aria-current="page">Design study' in (out / "index.html").read_text()
    assert broken_links_of(out) == []  # analytic: every href/src of the page resolves (issue 22 row 2)


def test_ctrl_c_from_progress_leaves_nothing(cli, one_line_error, study_cfg, tmp_path, monkeypatch):
    # analytic: a KeyboardInterrupt while the chunks report progress -> exit 130, no folder, no temp sibling.
    import auvcli.distributed as dist

    real = dist.run_chunks

    def interrupted(fn, chunks, *, progress=None, **kw):
        def boom(done, total):
            raise KeyboardInterrupt

        return real(fn, chunks, progress=boom, **kw)

    monkeypatch.setattr(dist, "run_chunks", interrupted)  # the one executor every study maps through
    out = tmp_path / "st"
    res = cli("study", "--config", str(study_cfg), "--out", str(out), "--chunk-size", "1")
    one_line_error(res, 130, "interrupted")
    assert not out.exists() and sorted(p.name for p in tmp_path.iterdir()) == [], list(tmp_path.iterdir())


@pytest.mark.parametrize("section, key", [
    ('[study]\nmode = "lattice"', "study.mode"),
    ("[study]\nmc_samples = -1", "study.mc_samples"),
    ("[study.grid]\npoles = [[0.0, 0.3, -0.4]]", "study.grid.poles[0]"),
    ("[study.grid]\npoles = [[0.0, -0.4]]", "study.grid.poles[0]"),
    ("[study.grid]\neta = [0.0]", "study.grid.eta[0]"),
    ("[study.grid]\nspeeds_mps = [20.0]", "study.grid.speeds_mps[0]"),
    ("[study.random]\nphi = [0.5, 0.1]", "study.random.phi"),
    ("[study.random]\npoints = 0", "study.random.points"),
    ("[study]\ncolour = 1", "study.colour"),
])
def test_bad_study_values_exit_2(cli, one_line_error, tmp_path, section, key):
    # analytic: a bad [study] value is refused at load: exit 2, one line naming the file and the key.
    p = tmp_path / "bad.toml"
    p.write_text(f'[vehicle]\nfile = "{VEHICLE}"\n\n{section}\n')
    res = cli("study", "--config", str(p), "--out", str(tmp_path / "o"))
    one_line_error(res, 2, str(p), key)
    assert not (tmp_path / "o").exists()


@pytest.mark.parametrize("cmd", ["study", "sweep"])
@pytest.mark.parametrize("opts, needle", [
    (("--workers", "0"), "--workers"),
    (("--workers", "2", "--scheduler", "tcp://127.0.0.1:1"), "not both"),
    (("--scheduler", "tcp://a b"), "--scheduler"),
    (("--timeout-s", "0"), "--timeout-s"),
    (("--timeout-s", "nan"), "--timeout-s"),
    (("--chunk-size", "0"), "--chunk-size"),
])
def test_bad_executor_values_exit_2(cli, one_line_error, tmp_path, cmd, opts, needle):
    # analytic: executor options are checked before any work or output: exit 2, one line naming the option.
    res = cli(cmd, *opts, "--out", str(tmp_path / "o"))
    one_line_error(res, 2, needle)
    assert not (tmp_path / "o").exists()


def test_sweep_cli_same_files_for_any_chunk_size(cli, tmp_path, unrendered_figures):
    # analytic: the chunks of speeds are flown independently and reduced in speed order ->
    # sweep.csv, sweep.json, schedule.json byte-identical to the one-batch run.
    cfgp = tmp_path / "sweep.toml"
    cfgp.write_text(SWEEP)
    runs = {}
    for k in (None, 2):
        out = tmp_path / f"s{k}"
        res = cli("sweep", "--config", str(cfgp), "--speeds", "0.75,1.0,1.5", "--out", str(out),
                  *(() if k is None else ("--chunk-size", str(k))))
        assert res.code == 0, res.stderr
        runs[k] = out
    for name in ("sweep.csv", "sweep.json", "schedule.json"):
        ref = (runs[None] / name).read_bytes()
        assert (runs[2] / name).read_bytes() == ref, name


def test_sweep_plan_and_chunks_equal_one_batch(params):
    # analytic: run_sweep(chunk_size=2) equals sweep_chunk over the whole grid reduced once.
    from auvcli.sweep.run import SweepResult, plan_sweep, reduce_sweep, run_sweep, sweep_chunk

    cfg = load_config(None)
    man = dataclasses.replace(cfg.section("simulation"), duration=6.0, dt=0.1)
    sp = np.array([0.75, 1.2, 1.5])
    spec = design_spec(cfg)
    plan = plan_sweep(params, sp, spec, man)
    whole = reduce_sweep(plan, [sweep_chunk((0, 3), plan)], spec, cfg.section("sweep"))
    split = run_sweep(params, sp, spec, man, cfg.section("sweep"), executor=Executor(2))
    assert isinstance(split, SweepResult)
    assert whole.to_pandas().to_csv() == split.to_pandas().to_csv()


@pytest.mark.parametrize("self_contained", [False, True])
def test_study_pdf_only_page_links_the_pdf(cli, study_cfg, tmp_path, pdf_figures_checked, self_contained):
    # issue 22 (new-user trial): --format pdf gave <img src="pareto.pdf"> (data:application/octet-stream inlined)
    out = tmp_path / "st"
    res = cli("study", "--config", str(study_cfg), "--out", str(out), "--format", "pdf",
              *(["--self-contained"] if self_contained else []))
    assert res.code == 0, res.stderr
    pdf_figures_checked(out, ["pareto"], self_contained)
