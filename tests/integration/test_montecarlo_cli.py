"""``auvcli montecarlo`` end to end: report folder, byte-identical --json for one seed, bad input."""

from __future__ import annotations

import json

import pandas as pd
import pytest

from auvcli.resources import configs_dir


@pytest.fixture(scope="module")
def short_config(tmp_path_factory):
    """A config with a short manoeuvre (10 deg step at 1 s, 15 s) so the test runs in seconds."""
    vehicle = (configs_dir() / "vehicles" / "nps_auv_ii.toml").as_posix()
    p = tmp_path_factory.mktemp("mc") / "short.toml"
    p.write_text(f"""[vehicle]
file = "{vehicle}"
water_density_kg_m3 = 1000.0

[simulation]
duration_s = 15.0
dt_s = 0.05

[[simulation.course]]
time_s = 1.0
heading_deg = 10.0

[simulation.disturbance]
kind = "sinusoid"
sway_force_N = 4.0
yaw_moment_Nm = 10.0

[montecarlo]
samples = 20
""")
    return p


def test_json_is_byte_identical_for_one_seed(cli, short_config, tmp_path):
    """analytic: same config + seed -> the same text (results only: no time, date or path)."""
    a = cli("montecarlo", "--config", str(short_config), "--samples", "20", "--seed", "3",
            "--out", str(tmp_path / "a"), "--json")
    b = cli("montecarlo", "--config", str(short_config), "--samples", "20", "--seed", "3",
            "--out", str(tmp_path / "b"), "--json")
    assert a.code == 0 and b.code == 0, a.stderr + b.stderr
    assert a.stdout == b.stdout, "two runs with one seed printed different JSON"
    data = json.loads(a.stdout)
    assert data["samples"] == 20 and data["seed"] == 3
    assert 0.0 <= data["success_rate"] <= 1.0
    assert set(data["laws"]) == {"sign", "tanh", "linear"}
    assert str(tmp_path) not in a.stdout, "the JSON must not hold paths"
    c = cli("montecarlo", "--config", str(short_config), "--samples", "20", "--seed", "4",
            "--out", str(tmp_path / "c"), "--json")
    assert c.stdout != a.stdout, "another seed must give other numbers"


def test_report_folder(cli, short_config, tmp_path, broken_links_of):
    """regression: the report files exist; the CSV has one row per sample and law; text on stdout."""
    out = tmp_path / "rep"
    res = cli("montecarlo", "--config", str(short_config), "--samples", "20", "--switching", "sign",
              "--out", str(out))
    assert res.code == 0, res.stderr
    assert "sign" in res.stdout and "success" in res.stdout
    for f in ("results.csv", "worst.csv", "summary.json", "histograms.png", "failures.png", "provenance.json",
              "index.html"):
        assert (out / f).exists(), f"missing {f}"
    df = pd.read_csv(out / "results.csv")
    assert len(df) == 60 and sorted(df.law.unique()) == ["linear", "sign", "tanh"]
    from auvcli.guards import TABLE_ROW_BYTES

    per_row = (out / "results.csv").stat().st_size / len(df)  # regression: measured 1.55-1.6 kB (115 columns)
    assert 0.8 * TABLE_ROW_BYTES <= per_row <= TABLE_ROW_BYTES, per_row  # the guard's estimate: honest, not low
    summary = json.loads((out / "summary.json").read_text())
    assert summary["switching"] == "sign" and summary["success_rate"] == summary["laws"]["sign"]["success_rate"]
    page = (out / "index.html").read_text()
    assert "histograms.png" in page and "Worst samples (sign)" in page
    assert broken_links_of(out) == []  # analytic: every href/src of the page resolves (issue 22 row 2)
    prov = json.loads((out / "provenance.json").read_text())
    assert prov["seed"] == 1 and "date" not in prov, "provenance.json: deterministic part only (issue 7)"


@pytest.mark.parametrize("args, needle", [
    (["--samples", "0"], "--samples"),
    (["--speed", "-1"], "--speed"),
    (["--switching", "linear"], "--switching"),
    (["--seed", "-1"], "--seed"),
    (["--threads", "99"], "threads"),
    (["--ideal-sensors"], "--ideal-sensors: allowed only with --autopilot coupled"),  # was silently ignored
    (["--autopilot", "coupled", "--switching", "sign"], "--switching: not allowed with --autopilot coupled"),
    # trial #13: the coupled report has no figures (these were silently ignored)
    (["--autopilot", "coupled", "--format", "svg", "--dpi", "300"], "--format, --dpi: not allowed with --autopilot "
                                                                    "coupled"),
    (["--autopilot", "coupled", "--self-contained"], "--self-contained: not allowed with --autopilot coupled"),
    (["--autopilot", "coupled", "--threads", "0"], "--threads: value 0 not allowed"),  # coupled honours --threads
])
def test_bad_input_exit_2(cli, one_line_error, short_config, tmp_path, args, needle):
    """Bad options: one-line usage error, exit 2, nothing written."""
    out = tmp_path / "bad"
    res = cli("montecarlo", "--config", str(short_config), "--out", str(out), *args)
    one_line_error(res, 2, needle)
    assert not out.exists()


def test_threads_checked_before_any_work(cli, one_line_error, short_config, tmp_path):
    """--threads 0: refused up front, named as the option (regression, trial #16: "chunk 0: --threads: ..." came
    from inside the first chunk of work)."""
    out = tmp_path / "bad"
    res = cli("montecarlo", "--config", str(short_config), "--out", str(out), "--threads", "0")
    one_line_error(res, 2, "--threads: value 0 not allowed")
    assert res.stderr.startswith("auvcli: error: --threads:"), res.stderr
    assert not out.exists()


def test_pdf_only_page_links_the_pdfs(cli, short_config, tmp_path, pdf_figures_checked):
    # issue 22 (new-user trial): --format pdf --self-contained gave <img src="data:application/octet-stream;...">
    out = tmp_path / "mc"
    res = cli("montecarlo", "--config", str(short_config), "--samples", "20", "--out", str(out), "--format", "pdf",
              "--self-contained")
    assert res.code == 0, res.stderr
    pdf_figures_checked(out, ["histograms", "failures"], self_contained=True)


def test_api_refuses_options_the_chosen_monte_carlo_does_not_use():
    """auvcli.montecarlo: the CLI's check (named without --), before any work (regression: silently ignored)."""
    import auvcli
    from auvcli.errors import UsageError

    with pytest.raises(UsageError, match="^ideal_sensors: allowed only with autopilot coupled"):
        auvcli.montecarlo(samples=2, ideal_sensors=True)
    with pytest.raises(UsageError, match="^switching: not allowed with autopilot coupled"):
        auvcli.montecarlo(samples=2, autopilot="coupled", switching="sign")
