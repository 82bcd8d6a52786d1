"""`auvcli autopilot`, `auvcli montecarlo --autopilot coupled` and the diving-plane columns of the sweep."""

from __future__ import annotations

import json
import re

import numpy as np
import pandas as pd
import pytest

from auvcli.config.scenario import load_config
from auvcli.resources import configs_dir

VEHICLE = (configs_dir() / "vehicles" / "nps_auv_ii.toml").as_posix()
SMALL = f"""[vehicle]
file = "{VEHICLE}"
water_density_kg_m3 = 1000.0

[autopilot]
speeds_mps = [1.5]
duration_s = 200.0
switching = "tanh"
study_currents_ned_mps = [[0.0, 0.0, 0.02]]
feasibility_speeds_mps = [0.6, 1.5]
"""


def test_shipped_autopilot_config_loads():
    cfg = load_config(configs_dir() / "autopilot.toml")
    assert cfg.section("autopilot").switching == ("sign", "tanh")
    assert cfg.section("design").dive.poles == (0.0, -0.15, -0.2, -0.3)


def test_autopilot_command_writes_the_report(cli, tmp_path, broken_links_of):
    cfgp = tmp_path / "small.toml"
    cfgp.write_text(SMALL, encoding="utf-8")
    out = tmp_path / "autopilot"
    res = cli("autopilot", "--config", str(cfgp), "--out", str(out), "--json")
    assert res.code == 0, res.stderr
    s = json.loads(res.stdout)
    assert s["checks_passed"] is True and s["feasible_speed_range_mps"] == [1.5, 1.5]
    assert s["feasibility_sensors"] == "ideal"  # analytic: the scan judges the design on the true signals
    for f in ("index.html", "runs.csv", "design.csv", "feasibility.csv", "checks.csv", "summary.json",
              "combined_1p5mps.png", "coupling.png", "current.png", "feasibility.png", "provenance.json"):
        assert (out / f).is_file(), f
    html = (out / "index.html").read_text(encoding="utf-8")
    assert "beyond the paper" in html and "<h2>Cross-coupling</h2>" in html
    assert broken_links_of(out) == []  # analytic: every href/src of the page resolves (issue 22 row 2)
    # what was flown (the default [sensors], the vehicle file's fins: 0.1 s, 30 deg/s) in the JSON, the
    # provenance and on the page (regression: none of them said)
    assert s["loop"]["sensors"]["heading_bias_deg"] == 1.0 and s["loop"]["navigation_filter"] is not None
    assert s["loop"]["fins"] == {"time_constant_s": 0.1, "rate_limit_deg_s": 30.0}
    assert json.loads((out / "provenance.json").read_text())["extra"]["loop"] == s["loop"]
    assert "measured signals" in html and "fins: lag 0.1 s, rate limit 30°/s" in html
    runs = pd.read_csv(out / "runs.csv")
    assert set(runs["variant"]) == {"combined", "turn", "turn, depth off", "depth change", "depth change, yaw off",
                                    "combined, current 1"}
    again = tmp_path / "again"
    assert cli("autopilot", "--config", str(cfgp), "--out", str(again)).code == 0
    for f in ("runs.csv", "design.csv", "feasibility.csv", "checks.csv", "summary.json"):
        assert (out / f).read_bytes() == (again / f).read_bytes(), f"{f}: same config -> same bytes"
    # regression: the Python API calls the same library functions: its summary is the CLI's --json
    import auvcli
    from auvcli.cli.app import dumps
    from auvcli.output.serialize import json_safe

    api = auvcli.autopilot(cfgp)
    cli_rec = {k: v for k, v in s.items() if k not in ("vehicle", "vehicle_title")}  # the CLI's JSON ends with them
    assert s["vehicle"] == "nps_auv_ii"
    assert json.loads(dumps(json_safe(api.summary()))) == cli_rec and api.checks.all_passed
    assert list(api.to_pandas()["variant"]) == list(runs["variant"])


def test_autopilot_figure_options(cli, tmp_path, figure_options_checked):
    # issue 22 row 7: the same --format / --dpi / --self-contained as the other reports
    cfgp = tmp_path / "small.toml"
    cfgp.write_text(SMALL, encoding="utf-8")
    out = tmp_path / "autopilot"
    res = cli("autopilot", "--config", str(cfgp), "--out", str(out), "--format", "png,svg", "--dpi", "60",
              "--self-contained")
    assert res.code == 0, res.stderr
    figure_options_checked(out, ["combined_1p5mps", "coupling", "current", "feasibility"],
                           {"combined_1p5mps": 8.0, "feasibility": 8.0})
    res = cli("autopilot", "--config", str(cfgp), "--out", str(tmp_path / "x"), "--format", "gif")
    assert res.code == 2 and "--format" in res.stderr and not (tmp_path / "x").exists(), res.stderr


def test_autopilot_pdf_only_page_links_the_pdfs(cli, tmp_path, pdf_figures_checked):
    # issue 22 (new-user trial): --format pdf alone gave <img src="x.pdf">, which no browser shows
    cfgp = tmp_path / "small.toml"
    cfgp.write_text(SMALL, encoding="utf-8")
    out = tmp_path / "autopilot"
    res = cli("autopilot", "--config", str(cfgp), "--out", str(out), "--format", "pdf")
    assert res.code == 0, res.stderr
    pdf_figures_checked(out, ["combined_1p5mps", "coupling", "current", "feasibility"])


@pytest.mark.slow
def test_autopilot_half_turn_short_of_the_command_has_no_overshoot(cli, tmp_path):
    # issue 22 T22: 10 deg -> -170 deg; in 200 s the vehicle is still ~120 deg short (main said 179.99 deg)
    cfgp = tmp_path / "half_turn.toml"
    cfgp.write_text(SMALL.replace('switching = "tanh"', 'switching = ["sign", "tanh"]')
                    + "initial_heading_deg = 10.0\n[[autopilot.course]]\ntime_s = 5.0\nheading_deg = -170.0\n",
                    encoding="utf-8")
    res = cli("autopilot", "--config", str(cfgp), "--out", str(tmp_path / "ap"), "--json")
    assert res.code == 1 and "check failed" in res.stderr, res.stderr  # the heading is not reached: a failed check
    runs = json.loads(res.stdout)["runs"]
    for law in ("sign", "tanh"):
        r = runs[f"1.5 m/s {law} combined"]
        assert abs(r["heading_error_final_deg"]) > 90.0, r  # regression: far short of the command
        assert r["heading_overshoot_deg"] == 0.0, r  # analytic (definition): never reached, never passed


def test_autopilot_bad_depth_exit_2(cli, one_line_error, tmp_path):
    cfgp = tmp_path / "bad.toml"
    cfgp.write_text(SMALL + "max_depth_m = 30.0\n[[autopilot.depth]]\ntime_s = 5.0\ndepth_m = 45.0\n",
                    encoding="utf-8")
    out = tmp_path / "x"
    one_line_error(cli("autopilot", "--config", str(cfgp), "--out", str(out)), 2, "autopilot.depth[0].depth_m",
                   "30")
    assert not out.exists()


@pytest.mark.slow
def test_montecarlo_coupled(cli, tmp_path, broken_links_of):
    out = tmp_path / "mc"
    # the true signals (--ideal-sensors): with the default sensors the paper's depth law, which has no
    # integral action, holds a pitch-bias offset beyond the 0.1 m band in some samples (issue 24, item 3)
    res = cli("montecarlo", "--autopilot", "coupled", "--samples", "3", "--out", str(out), "--json", "--ideal-sensors")
    assert res.code == 0, res.stderr
    s = json.loads(res.stdout)
    assert s["autopilot"] == "coupled" and s["samples"] == 3
    # --ideal-sensors is recorded as flown: sensors and filter null (JSON, provenance, page), the fins as flown
    assert s["loop"]["sensors"] is None and s["loop"]["navigation_filter"] is None
    assert s["loop"]["fins"] == {"time_constant_s": 0.1, "rate_limit_deg_s": 30.0}
    assert json.loads((out / "provenance.json").read_text())["extra"]["loop"] == s["loop"]
    assert "ideal signals" in (out / "index.html").read_text(encoding="utf-8")
    assert broken_links_of(out) == []  # analytic: every href/src of the page resolves (issue 22 row 2)
    df = pd.read_csv(out / "results.csv")
    assert len(df) == 6 and set(df["law"]) == {"sign", "tanh"}
    for k in ("heading_success", "depth_success", "heading_rudder_total_variation_rad",
              "stern_plane_total_variation_rad", "stern_plane_reversals", "depth_error_final_m"):
        assert k in df.columns, k
    t = df[df["law"] == "tanh"]
    assert t["depth_success"].all() and t["heading_success"].all()  # regression: nominal-ish samples settle
    sg = df[df["law"] == "sign"]
    assert (sg["stern_plane_total_variation_rad"].to_numpy() > 50 * t["stern_plane_total_variation_rad"].to_numpy()
            ).all()  # the sign law chatters on the stern plane too
    # regression: the API's coupled Monte Carlo is the same library call (its summary is the CLI's --json)
    import auvcli
    from auvcli.cli.app import dumps
    from auvcli.output.serialize import json_safe

    api = auvcli.montecarlo(samples=3, autopilot="coupled", ideal_sensors=True)
    assert s["vehicle"] == "nps_auv_ii"  # the CLI's JSON ends with the vehicle's name
    assert json.loads(dumps(json_safe(api.summary()))) == {k: v for k, v in s.items()
                                                           if k not in ("vehicle", "vehicle_title")}


def test_montecarlo_bad_autopilot_exit_2(cli, one_line_error, tmp_path):
    one_line_error(cli("montecarlo", "--autopilot", "both", "--samples", "2", "--out", str(tmp_path / "m")), 2,
                   "--autopilot", "coupled")


def test_sweep_dive_columns_are_additive(params):
    """run_sweep with a depth design: the yaw columns are identical to the run without it (byte for byte
    in the CSV); the diving-plane columns come last; 0.5 m/s is infeasible for the depth design
    (regression: the descent glide needs the stern plane beyond 20 deg), 1.0 m/s feasible."""
    from auvcli.config.sections.dive import dive_design_spec
    from auvcli.output.serialize import csv_text
    from auvcli.sweep.run import run_sweep

    cfg = load_config(None)
    from auvcli.config.sections.design import design_spec

    sp = np.array([0.5, 1.0, 1.95])
    args = (params, sp, design_spec(cfg), cfg.section("simulation"), cfg.section("sweep"))
    a = run_sweep(*args).to_pandas()
    b = run_sweep(*args, dive=lambda u: dive_design_spec(cfg, u)).to_pandas()
    assert list(b.columns[:len(a.columns)]) == list(a.columns)
    assert csv_text(b[a.columns]) == csv_text(a)
    extra = list(b.columns[len(a.columns):])
    assert extra[:4] == ["dive_K_w", "dive_K_q", "dive_K_theta", "dive_K_z"] and "dive_feasible" in extra
    assert b["dive_feasible"].tolist() == [False, True, False]
    assert "glide" in b["dive_reason"][0] and "trim" in b["dive_reason"][2]
    np.testing.assert_allclose(sorted(b.loc[1, [f"dive_cl_pole{k}_re" for k in range(1, 5)]]),
                               np.sort([0.0, -0.15, -0.2, -0.3]) / 0.75, atol=1e-9)  # analytic: placed x u0/0.75


def test_autopilot_speeds_equal_at_six_digits_exit_2(cli, one_line_error, tmp_path):
    # issue 22 (new-user trial): 0.75 and 0.7500000001 crashed with KeyError 'no single run'; runs,
    # JSON keys and figure files are named by f"{u:g}", so such speeds are refused at the config
    for key in ("speeds_mps", "feasibility_speeds_mps"):
        cfgp = tmp_path / f"{key}.toml"
        cfgp.write_text(SMALL.replace(f"{key} = [", f"{key} = [1.5000000001, "), encoding="utf-8")
        out = tmp_path / key
        one_line_error(cli("autopilot", "--config", str(cfgp), "--out", str(out)), 2, cfgp.name,
                       f"autopilot.{key}", "1.5000000001")
        assert not out.exists()


def test_autopilot_near_speeds_each_have_their_run_and_the_table_lines_up(cli, tmp_path):
    # issue 22 (new-user trial): 0.75 and 0.750001 (distinct at 6 digits, equal under np.isclose) crashed
    cfgp = tmp_path / "near.toml"
    cfgp.write_text(SMALL.replace("speeds_mps = [1.5]", "speeds_mps = [0.75, 0.750001]")
                    .replace("duration_s = 200.0", "duration_s = 20.0"), encoding="utf-8")
    res = cli("autopilot", "--config", str(cfgp), "--out", str(tmp_path / "ap"))
    assert res.code in (0, 1) and "Traceback" not in res.stderr and "KeyError" not in res.stderr, res.stderr
    lines = res.stdout.splitlines()
    head = next(i for i, ln in enumerate(lines) if ln.lstrip().startswith("speed"))
    table = lines[head:head + 3]
    assert [ln.split()[0] for ln in table[1:]] == ["0.75", "0.750001"]  # analytic: one row per speed flown
    # analytic: every row has the header's width and its columns end where the header's do
    ends = [[i + 1 for i in range(len(ln)) if ln[i] != " " and (i + 1 == len(ln) or ln[i + 1] == " ")]
            for ln in table]
    assert len({len(ln) for ln in table}) == 1 and ends[1][0] == ends[0][0] == ends[2][0], table


def test_autopilot_run_that_never_settles_prints_a_dash_not_nan(cli, tmp_path):
    # issue 22 (new-user trial): "0.3 tanh  nan  -6.66e+00"; 0.3 m/s for 20 s settles neither depth nor heading
    cfgp = tmp_path / "slow.toml"
    cfgp.write_text(SMALL.replace("speeds_mps = [1.5]", "speeds_mps = [0.3]")
                    .replace("duration_s = 200.0", "duration_s = 20.0"), encoding="utf-8")
    res = cli("autopilot", "--config", str(cfgp), "--out", str(tmp_path / "ap"))
    assert res.code == 1 and "Traceback" not in res.stderr, res.stderr  # the settling check fails
    lines = res.stdout.splitlines()
    head = next(i for i, ln in enumerate(lines) if ln.lstrip().startswith("speed"))
    table = lines[head:head + 2]
    assert "nan" not in res.stdout.lower(), table
    # analytic: the settle columns hold "-" and every column ends where the header's does
    ends = [[i + 1 for i in range(len(ln)) if ln[i] != " " and (i + 1 == len(ln) or ln[i + 1] == " ")]
            for ln in table]
    speed, _law, *num = [m.end() for m in re.finditer(r"speed|law|\w+ \w+ \w+", table[0])]  # law: left-aligned
    assert len(num) == 4 and ends[1][0] == speed and set(num) <= set(ends[1]), table
    cells = table[1].split()
    assert cells[0] == "0.3" and cells[2] == "-" and cells[4] == "-", table
