"""The Monte Carlo page on a real (tiny) study: links every file of its folder and the sibling
reports, shows the PNG and links the SVG, and inlines everything in self-contained mode (issue 16)."""

from __future__ import annotations

import dataclasses
import html.parser

import pytest

from auvcli.config.scenario import load_config
from auvcli.config.sections.design import design_spec
from auvcli.output.folder import OutputDir
from auvcli.resources import configs_dir


class _Refs(html.parser.HTMLParser):
    def __init__(self) -> None:
        super().__init__()
        self.href: list[str] = []
        self.src: list[str] = []

    def handle_starttag(self, tag, attrs):
        a = dict(attrs)
        self.href += [a["href"]] if "href" in a else []
        self.src += [a["src"]] if "src" in a else []


def _refs(text: str) -> _Refs:
    p = _Refs()
    p.feed(text)
    return p


@pytest.fixture(scope="module")
def study(tmp_path_factory):
    """A 3-sample study on a 6 s manoeuvre (cheap), and its config."""
    from auvcli.montecarlo.run import run_montecarlo

    vehicle = (configs_dir() / "vehicles" / "nps_auv_ii.toml").as_posix()
    p = tmp_path_factory.mktemp("cfg") / "short.toml"
    p.write_text(f"""[vehicle]
file = "{vehicle}"
water_density_kg_m3 = 1000.0

[simulation]
duration_s = 6.0
dt_s = 0.05

[[simulation.course]]
time_s = 1.0
heading_deg = 10.0

[montecarlo]
samples = 3
""")
    cfg = load_config(p)
    spec = dataclasses.replace(cfg.section("montecarlo"), samples=3, seed=1)
    result = run_montecarlo(cfg.vehicle.load(), design_spec(cfg), spec, cfg.section("simulation"))
    return cfg, result, result.summary()


def _write(root, study, **kw):
    from auvcli.report.montecarlo_report import write

    cfg, result, summary = study
    out = root / "reports" / "montecarlo"
    with OutputDir(out, command="montecarlo") as od:
        write(od, result, summary, cfg, **kw)
    return out


def test_page_links_every_file_and_the_sibling_reports(tmp_path, study):
    (tmp_path / "reports" / "sweep").mkdir(parents=True)
    (tmp_path / "reports" / "sweep" / "index.html").write_text("<html></html>")
    out = _write(tmp_path, study, formats=("png", "svg"))
    page = (out / "index.html").read_text()
    refs = _refs(page)
    on_disk = {p.relative_to(out).as_posix() for p in out.rglob("*") if p.is_file()}
    assert {"histograms.svg", "failures.svg", ".auvcli-output.json", "results.csv"} <= on_disk
    assert on_disk <= set(refs.href), on_disk - set(refs.href)
    # every report is linked, generated or not (the page must not depend on the filesystem)
    assert "../sweep/index.html" in refs.href and "../paper/index.html" in refs.href
    assert refs.src == ["histograms.png", "failures.png"], refs.src


def test_self_contained_page_references_no_file(tmp_path, study):
    out = _write(tmp_path, study, formats=("svg",), self_contained=True)
    refs = _refs((out / "index.html").read_text())
    assert len(refs.src) == 2 and all(s.startswith("data:image/svg+xml;base64,") for s in refs.src)
    assert (out / "histograms.svg").is_file() and not (out / "histograms.png").exists()


def test_paper_chattering_table_marks_the_bound_not_applicable_when_saturated():
    # issue 22 row 6: the reaching bounds assume the unsaturated control
    import types

    import pandas as pd

    from auvcli.report import paper_sections as H

    row = {"speed_mps": 0.75, "tv_ratio": 50.0, "energy_ratio": 2.0, "energy_excess_pct": 100.0}
    for sw, sat in (("sign", 0.11), ("tanh", 0.0)):
        row.update({f"tv_{sw}_rad": 1.0, f"reversals_{sw}": 3, f"energy_{sw}_rad2s": 0.5, f"settling_{sw}_s": 30.0,
                    f"overshoot_{sw}_deg": 1.0, f"final_error_{sw}_deg": 0.1, f"saturation_{sw}": sat,
                    f"reaching_{sw}_s": 22.1, f"reaching_bound_{sw}_s": 18.99,
                    f"reaching_bound_disturbed_{sw}_s": 20.33})
    text = H.chattering_section(types.SimpleNamespace(chattering=pd.DataFrame([row])))
    sign_row, tanh_row = (r.split("</tr>")[0] for r in text.split("<tr>")
                          if "</td><td>sign</td>" in r or "</td><td>tanh</td>" in r)
    # analytic: the saturated (sign) run shows n/a in both bound cells; the unsaturated one its numbers
    assert sign_row.count("n/a (saturated)") == 2 and "18.99" not in sign_row, sign_row
    assert "18.99" in tanh_row and "20.33" in tanh_row and "n/a" not in tanh_row, tanh_row
    assert "the rudder saturated in that run" in text and "unsaturated reaching law" in text
    # analytic: with no saturated run the note does not mention it (the shipped paper report is unchanged)
    row["saturation_sign"] = 0.0
    text = H.chattering_section(types.SimpleNamespace(chattering=pd.DataFrame([row])))
    assert "n/a" not in text and "saturated in that run" not in text
