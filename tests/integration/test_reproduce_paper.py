"""`auvcli reproduce-paper` and `auvcli check` end to end (in-process CLI; one full report run).

Expected values: *published* (issue 4: >= 20 checks, no fail on the real model, exit 0) and
*regression* (the file list of the report; the JSON schema of checks.json).
"""

from __future__ import annotations

import json

import pytest

from auvcli.paper import published

REQUIRED = ("index.html", "checks.json", "findings.json", "summary.json", "provenance.json", "fig3.png",
            "fig4.png", "fig5.png", "chattering.png", "tables/checks.csv", "tables/eq6.csv", "tables/eq8.csv",
            "tables/eq9.csv", "tables/eq10.csv", "tables/eq23.csv", "tables/eq24.csv", "tables/eq25.csv",
            "tables/eq22.csv", "tables/eq28.csv", "tables/eq29.csv", "tables/chattering.csv", "tables/inputs.csv",
            "logs/fig4_u0.75_sign.mcap", "logs/fig4_u0.75_tanh.mcap", "logs/fig5_u1.5_sign.mcap",
            "logs/fig5_u1.5_tanh.mcap")


@pytest.fixture(scope="module")
def report_dir(tmp_path_factory, cli_runner):
    run_cli = cli_runner
    out = tmp_path_factory.mktemp("rp") / "paper"
    res = run_cli("reproduce-paper", "--out", str(out), "--json")
    return out, res


def test_reproduce_paper_writes_the_report_and_exits_0(report_dir):
    out, res = report_dir
    assert res.code == 0, f"exit {res.code}: {res.stderr}"
    missing = [f for f in REQUIRED if not (out / f).is_file() or (out / f).stat().st_size == 0]
    assert not missing, f"missing or empty report files: {missing}"
    summary = json.loads(res.stdout)
    assert summary["ok"] and summary["counts"]["fail"] == 0, summary


def test_every_link_of_the_page_resolves(report_dir, broken_links_of):
    # analytic: every href/src is a file of the folder, an anchor of the page or a header link (issue 22 row 2)
    out, res = report_dir
    assert res.code == 0, res.stderr
    assert broken_links_of(out) == []


def test_checks_json_entries(report_dir):
    """Issue 4: >= 20 entries, each with the required keys and a valid status; none fails."""
    out, _ = report_dir
    checks = json.loads((out / "checks.json").read_text())
    assert isinstance(checks, list) and len(checks) >= 20, len(checks)
    for c in checks:
        for k in ("id", "equation", "quantity", "published", "reproduced", "tolerance", "status"):
            assert k in c, f"{c.get('id')}: no {k!r}"
        assert c["status"] in ("pass", "fail", "published-inconsistency"), c
        assert c["equation"].startswith("(") and c["equation"].endswith(")"), c["equation"]
    assert not [c["id"] for c in checks if c["status"] == "fail"]
    ids = {c["id"] for c in checks}
    from auvcli.paper.checks.references import input_ids

    want = set(published.ids("eq"))  # every printed number (design inputs as config-vs-paper checks)
    assert want <= ids, sorted(want - ids)
    assert set(input_ids()) <= {c["id"] for c in checks if c["kind"] == "config-vs-paper"}


def test_index_html_has_tables_findings_figures_provenance(report_dir):
    out, _ = report_dir
    html = (out / "index.html").read_text()
    for needle in ("(24)", "(25)", "(28)", "published-inconsistency", "fig4.png", "fig5.png", "fig3.png",
                   "Assumed scenario", "git revision", "numpy", "F24", "F5"):
        assert needle in html, f"index.html lacks {needle!r}"
    assert "<link" not in html and "<script" not in html, "index.html must be self-contained (inline CSS only)"


def test_mcap_logs_read_back(report_dir):
    from auvcli.logs.mcap_log import read_run

    out, _ = report_dir
    run = read_run(out / "logs" / "fig4_u0.75_tanh.mcap")
    assert len(run["/control"]) > 100 and "rudder_actual" in run["/control"].columns
    # the Foxglove pose and transform topics, stamped from the documented default epoch (analytic:
    # 2026-01-01T00:00:00Z = 1767225600 s), not 1970
    assert {"/tf", "/vehicle/pose"} <= set(run.topics)
    assert run["/state"]["log_time_ns"].iloc[0] == 1_767_225_600 * 10**9


def test_plot_of_a_paper_log_shows_the_held_inputs_and_fin_limit(report_dir, cli, tmp_path):
    """trial #11: the paper's logs record what `plot` cannot read from their topics, as simulate's do: the stern
    plane and propeller held at trim (6-DOF runs) and the fin limit (rudder saturation on)."""
    import math

    from auvcli.logs.read import read_log
    from auvcli.report.run_figures import actuators

    out, _ = report_dir
    log = out / "logs" / "fig4_u0.75_sign.mcap"
    run = read_log(log)
    assert run.metadata["actuator_limits"] == {"fin_limit_rad": math.radians(20.0)}  # published: +-20 deg fins
    assert set(run.metadata["held_inputs"]) == {"stern_plane_actual", "propeller_actual"}
    assert run.metadata["held_inputs"]["propeller_actual"] > 0  # analytic: forward thrust holds u0 = 0.75 m/s
    fig = actuators(run)
    labels = [ln.get_label() for ax in fig.axes for ln in ax.get_lines()]
    assert len(fig.axes) == 3 and "fin limit ±20 deg" in labels  # rudder, stern plane, propeller; limit lines
    res = cli("plot", str(log), "--out", str(tmp_path / "p"))
    assert res.code == 0, res.stderr
    cols = (tmp_path / "p" / "fig4_u0.75_sign.csv").read_text().splitlines()[0].split(",")
    assert {"stern_plane_actual_rad", "propeller_actual_radps"} <= set(cols)


def test_check_json(cli):
    """`auvcli check --json`: the same checks, no files; >= 20, no fail (issue 4)."""
    res = cli("check", "--json")
    assert res.code == 0, res.stderr
    d = json.loads(res.stdout)
    assert d["n_checks"] >= 20 and d["counts"]["fail"] == 0


def test_check_text_table(cli):
    """Default: the summary and the failing rows only (none here); --verbose: every row (issue 16)."""
    res = cli("check", "--quick")
    assert res.code == 0, res.stderr
    lines = res.stdout.splitlines()
    assert lines[0].startswith("The paper's checks on the NPS AUV II (they apply to that vehicle only")  # issue 25
    assert "0 fail" in lines[1] and "No check fails." in res.stdout and len(lines) <= 5, res.stdout
    assert "eq24.Ac.v.v" in res.stdout  # named in the list of published inconsistencies
    assert "INCONSISTENT" not in res.stdout, "no per-row table by default"
    res = cli("check", "--quick", "--verbose")
    assert res.code == 0, res.stderr
    rows = [x for x in res.stdout.splitlines() if x.endswith(("pass", "FAIL", "INCONSISTENT"))]
    n = json.loads(cli("check", "--quick", "--json").stdout)["n_checks"]
    assert len(rows) == n and "eq24.Ac.v.v" in res.stdout and "INCONSISTENT" in res.stdout, res.stdout[-500:]
    # new-user finding: a positive margin shown against "> 0" read as a pass; the row shows the tolerance the
    # margin must exceed (analytic: sqrt(3) x 1e-4 x 0.002 / 2, the 4-decimal print precision of S)
    eta = next(x for x in rows if x.startswith("eq22.eta.0.75 "))
    assert "> 1.73e-07  INCONSISTENT" in eta, eta


def test_check_exits_1_on_a_failing_model(cli, tmp_path):
    """Sea water (rho = 1025) moves eqs. 10/28 out of tolerance: check exits 1 with a one-line error."""
    from auvcli.resources import configs_dir

    veh = configs_dir() / "vehicles" / "nps_auv_ii.toml"
    cfg = tmp_path / "sea.toml"
    cfg.write_text(f'[vehicle]\nfile = "{veh}"\nwater_density_kg_m3 = 1025.0\n')
    res = cli("check", "--config", str(cfg))
    assert res.code == 1, (res.code, res.stderr[-300:])
    assert "FAIL" in res.stdout
    assert res.stderr.count("\n") == 1 and "check(s) failed" in res.stderr, res.stderr


def test_checks_json_labels_comparisons(report_dir):
    """Regression of the schema: eq. 8 rows are analytic (published null) and internal, eq. 22 rows conditions,
    phi a config-vs-paper check; summary.json counts the kinds separately."""
    out, _ = report_dir
    checks = {c["id"]: c for c in json.loads((out / "checks.json").read_text())}
    assert {c["comparison"] for c in checks.values()} == {"published", "analytic", "condition"}
    eq8 = [c for i, c in checks.items() if i.startswith("eq8.")]
    assert eq8 and all(c["published"] is None and c["comparison"] == "analytic" and c["kind"] == "formula-vs-model"
                       and c["reference"] is not None for c in eq8), eq8[0]
    for i in ("eq22.eta.0.75", "eq22.eta.1.5", "eq22.model.0.75", "eq22.model.1.5"):
        c = checks[i]
        # the bound sits in reference, the margin in reproduced; no abs/rel error (no "rel err 50 %")
        assert c["comparison"] == "condition" and c["rel_error"] is None and c["abs_error"] is None, c
        assert abs(c["reproduced"] - (c["published"] - c["reference"])) < 1e-15, c
    assert checks["eq22.eta.1.5"]["status"] == "pass"
    assert checks["eq22.eta.0.75"]["status"] == "published-inconsistency"
    assert checks["eq22.model.0.75"]["status"] == "pass" and checks["eq22.model.0.75"]["kind"] == "model-vs-paper"
    assert checks["eq28.phi"]["kind"] == checks["eq29.phi"]["kind"] == "config-vs-paper"
    summary = json.loads((out / "summary.json").read_text())
    assert summary["inputs"] == ["eq28.phi", "eq29.phi"] and summary["n_checks"] == len(checks), summary
    by = summary["counts_by_kind"]
    assert sum(b["n"] for b in by.values()) == len(checks)
    assert summary["reproduction_passes"] == by["model-vs-paper"]["pass"] < summary["counts"]["pass"], summary
    html = (out / "index.html").read_text()
    for needle in ("formula only", "never counted as reproduction passes", "margin (reproduced)", "model-vs-paper",
                   "bound with disturbance", "simulation backend"):
        assert needle in html, f"index.html lacks {needle!r}"


def test_provenance_is_deterministic_and_in_the_logs(tmp_path):
    """Issue 7: provenance.json is byte-identical between two writes with the same inputs; date/command go to
    the marker; each MCAP log records the deterministic provenance with the simulation backend."""
    from auvcli.config.scenario import load_config
    from auvcli.logs.mcap_log import read_run
    from auvcli.output.ownership import MARKER
    from auvcli.paper.study import PAPER_RUNS, run_paper_study
    from auvcli.report.paper_report import write
    from auvcli.vehicle.plant import resolve_backend

    cfg = load_config(None)
    rep = run_paper_study(cfg.vehicle.load(), cfg.section("design").spec(), cfg.section("simulation"))
    a, b = tmp_path / "a", tmp_path / "b"
    write(rep, cfg, a, figures=False, command="auvcli reproduce-paper --out a")
    write(rep, cfg, b, figures=False, command="auvcli reproduce-paper --out b")
    for f in ("provenance.json", "checks.json", "summary.json", "logs/fig4_u0.75_tanh.mcap"):
        assert (a / f).read_bytes() == (b / f).read_bytes(), f"{f} differs between two runs"
    prov = json.loads((a / "provenance.json").read_text())
    assert "date" not in json.dumps(prov) and "hostname" not in prov, sorted(prov)
    assert {"config", "versions", "git"} <= set(prov), sorted(prov)
    backend = resolve_backend("auto", len(PAPER_RUNS))
    assert prov["extra"]["simulation_backend"] == backend, prov["extra"]
    marker = json.loads((a / MARKER).read_text())
    assert marker["run"]["command"] == ["auvcli reproduce-paper --out a"] and marker["run"]["date"], marker
    meta = read_run(a / "logs" / "fig5_u1.5_sign.mcap").metadata
    assert meta["provenance"]["extra"]["simulation_backend"] == backend, meta["provenance"]
    assert meta["config"]["sha256"] == prov["config"]["sha256"] and meta["provenance"]["git"] == prov["git"]


def _hrefs_ids(text):
    from html.parser import HTMLParser

    class P(HTMLParser):
        def __init__(self):
            super().__init__()
            self.href, self.ids, self.src = [], [], []

        def handle_starttag(self, tag, attrs):
            a = dict(attrs)
            if a.get("href"):
                self.href.append(a["href"])
            if a.get("id"):
                self.ids.append(a["id"])
            if tag == "img":
                self.src.append(a.get("src"))

    p = P()
    p.feed(text)
    return p


def test_page_anchors_links_and_computed_by(report_dir):
    """Issue 16: an anchor per check and finding, mentions linked, computed_by per check, every file linked,
    the shared header (all reports, autopilot included) and the git wording."""
    out, _ = report_dir
    page = (out / "index.html").read_text()
    p = _hrefs_ids(page)
    checks = json.loads((out / "checks.json").read_text())
    findings = json.loads((out / "findings.json").read_text())
    ids = set(p.ids)
    assert {f"check-{c['id']}" for c in checks} <= ids
    assert {f"finding-{f['id']}" for f in findings} <= ids
    # every internal link resolves to an anchor of the page
    internal = [h[1:] for h in p.href if h.startswith("#")]
    assert internal and not [h for h in internal if h not in ids]
    # "see finding F24" in an evidence text is a link (regression: F24 is mentioned in eq24/eq25 evidence)
    assert "#finding-F24" in p.href
    # computed_by names module:function that exists
    import importlib

    for c in checks:
        mod, fn = c["computed_by"].split(":")
        assert callable(getattr(importlib.import_module(mod), fn)), c["id"]
        assert f"<code>{c['computed_by']}</code>" in page
    on_disk = {q.relative_to(out).as_posix() for q in out.rglob("*") if q.is_file()}
    assert on_disk <= set(p.href), sorted(on_disk - set(p.href))
    for rep in ("sweep", "montecarlo", "autopilot", "mission"):
        assert f"../{rep}/index.html" in p.href
    assert "git revision None" not in page and ">None<" not in page


def test_page_byte_identical_and_formats(tmp_path, cli):
    """Same inputs -> byte-identical index.html (no date or host on it); --format/--dpi/--self-contained."""
    from auvcli.config.scenario import load_config
    from auvcli.config.sections.design import design_spec
    from auvcli.paper.study import run_paper_study
    from auvcli.report.paper_report import write

    cfg = load_config()
    rep = run_paper_study(cfg.vehicle.load(), design_spec(cfg), cfg.section("simulation"), simulate=False)
    a = write(rep, cfg, tmp_path / "a" / "paper", formats=("png", "svg"), dpi=72)
    write(rep, cfg, tmp_path / "b" / "paper", formats=("png", "svg"), dpi=72)
    assert "fig3.svg" in a and "fig3.png" in a
    for f in ("index.html", "checks.json", "fig3.png", "fig3.svg"):
        assert (tmp_path / "a" / "paper" / f).read_bytes() == (tmp_path / "b" / "paper" / f).read_bytes(), f
    write(rep, cfg, tmp_path / "c" / "paper", formats="svg", self_contained=True)
    p = _hrefs_ids((tmp_path / "c" / "paper" / "index.html").read_text())
    assert p.src and all(s.startswith("data:image/svg+xml;base64,") for s in p.src)
    assert not (tmp_path / "c" / "paper" / "fig3.png").exists()
    bad = cli("reproduce-paper", "--out", str(tmp_path / "d"), "--format", "png,gif")
    assert bad.code == 2 and bad.stderr.count("\n") == 1 and "gif" in bad.stderr and not (tmp_path / "d").exists()


def test_figures_written_equal_save_figure(report_dir, tmp_path):
    """Regression: the figures reproduce-paper writes (drawn to bytes, written into the folder being
    built) are byte for byte those save_figure writes for the same report."""
    from auvcli.config.scenario import load_config
    from auvcli.config.sections.design import design_spec
    from auvcli.paper.study import run_paper_study
    from auvcli.report import figures as F
    from auvcli.report.save import save_figure

    out, _ = report_dir
    cfg = load_config()
    rep = run_paper_study(cfg.vehicle.load(), design_spec(cfg), cfg.section("simulation"))
    figs = F.paper_figures(rep)
    assert sorted(figs) == ["chattering", "fig3", "fig4", "fig5"]
    for name, fig in figs.items():
        save_figure(fig, tmp_path, name, dpi=F.DPI)
        assert (tmp_path / f"{name}.png").read_bytes() == (out / f"{name}.png").read_bytes(), name


def test_write_fault_on_a_figure_exit_1(cli, one_line_error, tmp_path, monkeypatch):
    """A full disk while a figure is written: one line, exit 1, nothing left."""
    import errno

    from auvcli.output.folder import OutputDir

    real = OutputDir.write_bytes

    def full(self, rel, data):
        if str(rel) == "fig5.png":
            raise OSError(errno.ENOSPC, "No space left on device", str(self.tmp / rel))
        return real(self, rel, data)

    monkeypatch.setattr(OutputDir, "write_bytes", full)
    one_line_error(cli("reproduce-paper", "--out", str(tmp_path / "rp")), 1, "No space left on device", "fig5.png")
    assert list(tmp_path.iterdir()) == [], "nothing half-written"


def test_failure_in_the_study_exit_3(cli, one_line_error, tmp_path, monkeypatch):
    """An error in the study (here: infeasible design): exit 3, one line, nothing written."""
    import auvcli.paper.study as study
    from auvcli.errors import InfeasibleError

    def boom(*a, **k):
        raise InfeasibleError("pole placement at 0.75 m/s impossible: test")

    monkeypatch.setattr(study, "run_paper_study", boom)
    one_line_error(cli("reproduce-paper", "--out", str(tmp_path / "rp")), 3, "pole placement")
    assert list(tmp_path.iterdir()) == []
