"""Shared fixtures: the NPS AUV II at rho = 1000 kg/m^3 and its trims at the paper's speeds.

Everything expensive is session-scoped and computed once (one model compile, one trim of
both paper speeds, one numeric linearisation), so the whole suite stays fast.
"""

from __future__ import annotations

import base64
import io
import sys
from contextlib import redirect_stderr, redirect_stdout
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pytest

from auvcli.config.vehicle_file import load_vehicle
from auvcli.linearize import LinearModel, analytic_yaw, numeric
from auvcli.paper import published
from auvcli.resources import configs_dir
from auvcli.trim import TrimPoint, trim
from auvcli.vehicle.dynamics import Model, compile_model
from auvcli.vehicle.params import VehicleParams


@pytest.fixture(scope="session")
def vehicle_path() -> Path:
    """The shipped NPS AUV II data file."""
    return configs_dir() / "vehicles" / "nps_auv_ii.toml"


@pytest.fixture(scope="session")
def params(vehicle_path) -> VehicleParams:
    """Nominal parameters at rho = 1000 kg/m^3 (the density that reproduces the paper)."""
    return load_vehicle(vehicle_path, water_density=1000.0)


@pytest.fixture(scope="session")
def model(params) -> Model:
    """The compiled full model (all force groups on)."""
    return compile_model(params)


@pytest.fixture(scope="session")
def paper_speeds() -> np.ndarray:
    """The paper's two operating points, m/s (from auvcli.paper.published)."""
    return np.array(published.PAPER_SPEEDS, dtype=float)


@pytest.fixture(scope="session")
def trim_paper(params, model, paper_speeds) -> TrimPoint:
    """Trim at both paper speeds, solved together."""
    return trim(params, paper_speeds, model=model)


@pytest.fixture(scope="session")
def linear_full(params, model, trim_paper) -> LinearModel:
    """12-state numeric linearisation at both paper speeds."""
    return numeric(params, trim_paper, model=model)


@pytest.fixture(scope="session")
def yaw_numeric(linear_full) -> LinearModel:
    """Yaw-plane subsystem (v, r, psi; rudder) of the numeric model (eq. 10)."""
    return linear_full.yaw()


@pytest.fixture(scope="session")
def yaw_analytic(params, paper_speeds) -> LinearModel:
    """The analytic small-perturbation yaw model (eqs. 7-9) at both paper speeds."""
    return analytic_yaw(params, paper_speeds)


@dataclass
class CliResult:
    """Outcome of one in-process CLI run."""

    code: int
    stdout: str
    stderr: str


def run_cli(*args: str) -> CliResult:
    """Run ``auvcli.cli.main`` in-process; capture exit status, stdout and stderr.

    Any exception other than ``SystemExit`` propagates, i.e. fails the test: that is the
    in-process equivalent of a traceback.
    """
    from auvcli.cli import main

    out, err = io.StringIO(), io.StringIO()
    code = 0
    old_argv = sys.argv
    sys.argv = ["auvcli", *args]  # as a real run sees it (provenance records the command line)
    try:
        with redirect_stdout(out), redirect_stderr(err):
            main(list(args))
    except SystemExit as exc:
        code = exc.code if isinstance(exc.code, int) else (0 if exc.code is None else 1)
    finally:
        sys.argv = old_argv
    return CliResult(code, out.getvalue(), err.getvalue())


@pytest.fixture(scope="session")
def cli_runner():
    """:func:`run_cli` for fixtures of any scope (``tests`` is not an importable package)."""
    return run_cli


@pytest.fixture
def cli():
    """The in-process CLI runner (see :func:`run_cli`)."""
    return run_cli


@pytest.fixture
def one_line_error():
    """The checker of a user error's output (see :func:`assert_one_line_error`)."""
    return assert_one_line_error


def assert_one_line_error(res: CliResult, code: int, *needles: str) -> None:
    """A user error: the exit status, nothing on stdout, one line on stderr, no traceback."""
    assert res.code == code, f"exit status {res.code}, expected {code}; stderr={res.stderr!r}"
    assert res.stdout == "", f"nothing may be written to stdout on error, got {res.stdout!r}"
    # No .strip(): a blank line before the message (e.g. left by a progress bar) is a second line.
    assert res.stderr.endswith("\n") and res.stderr.count("\n") == 1, (
        f"expected exactly one newline-terminated line on stderr: {res.stderr!r}")
    assert res.stderr.strip(), f"the line on stderr must not be blank: {res.stderr!r}"
    assert "Traceback" not in res.stderr, res.stderr
    for n in needles:
        assert n.lower() in res.stderr.lower(), f"stderr should name {n!r}: {res.stderr!r}"


#: The bytes of a figure file whose rendering a test skipped.
UNRENDERED = b"placeholder: figure rendering skipped by the test\n"


def unrendered_sweep_figure_files(inputs, names, formats=("png",), dpi=None) -> dict:
    """:func:`auvcli.report.sweep_figures.figure_files` without matplotlib: the same file names
    (a placeholder in each), for CLI tests whose claim is not about figure pixels (drawing the
    five sweep figures is most of a sweep's time; the figures are tested in
    tests/unit/test_report_figures.py and one real sweep run of tests/integration/test_sweep_cli.py)."""
    return {n: [(f"{n}.{f}", UNRENDERED) for f in formats] for n in names}


@pytest.fixture
def unrendered_figures(monkeypatch):
    """The sweep writes placeholder figure files (see :func:`unrendered_sweep_figure_files`)."""
    import importlib

    # by module (the dotted string would resolve ``auvcli.sweep`` to the API function of that name)
    monkeypatch.setattr(importlib.import_module("auvcli.report.sweep_figures"), "figure_files",
                        unrendered_sweep_figure_files)


@pytest.fixture(scope="session")
def unrendered_save():
    """:func:`unrendered_sweep_figure_files`, for fixtures of any scope."""
    return unrendered_sweep_figure_files


def broken_links(folder: Path) -> list[str]:
    """Every href/src of every HTML page under a report ``folder`` that does not resolve.

    Allowed: a relative link to a file that exists in the folder, an in-page anchor (``#id`` of an
    element of that page), a ``data:`` URI (self-contained pages) and the header's links to the
    sibling reports (``../<folder>/index.html`` for each folder of
    :data:`auvcli.report.layout.REPORTS`, always shown, whether generated or not).
    Returns ``"page: link"`` strings (empty when every link resolves).
    """
    from html.parser import HTMLParser
    from urllib.parse import unquote, urlsplit

    from auvcli.report.layout import REPORTS

    class _Refs(HTMLParser):
        def __init__(self) -> None:
            super().__init__()
            self.refs: list[str] = []
            self.ids: set[str] = set()

        def handle_starttag(self, tag, attrs):
            a = dict(attrs)
            self.refs += [a[k] for k in ("href", "src") if a.get(k) is not None]
            if a.get("id"):
                self.ids.add(a["id"])

    header = {f"../{sub}/index.html" for _, sub, _ in REPORTS}
    bad = []
    root = Path(folder).resolve()
    for page in sorted(root.rglob("*.html")):
        p = _Refs()
        p.feed(page.read_text(encoding="utf-8"))
        for ref in p.refs:
            parts = urlsplit(ref)
            if ref.startswith("data:") or (page.parent == root and ref in header):
                continue
            if parts.scheme or parts.netloc:
                bad.append(f"{page.relative_to(root)}: {ref} (not a file of the report)")
                continue
            if not parts.path:
                if parts.fragment not in p.ids:
                    bad.append(f"{page.relative_to(root)}: {ref} (no such anchor)")
                continue
            target = (page.parent / unquote(parts.path)).resolve()
            if root not in target.parents or not target.is_file():
                bad.append(f"{page.relative_to(root)}: {ref}")
    return bad


@pytest.fixture(scope="session")
def broken_links_of():
    """:func:`broken_links`, for tests of any scope."""
    return broken_links


def png_size(path) -> tuple[int, int]:
    """(width, height) in pixels of a PNG file (its IHDR chunk)."""
    import struct

    data = open(path, "rb").read(24)
    assert data[:8] == b"\x89PNG\r\n\x1a\n", f"{path} is not a PNG"
    return struct.unpack(">II", data[16:24])


@pytest.fixture(scope="session")
def png_size_of():
    """:func:`png_size`, for tests (``tests`` is not an importable package)."""
    return png_size


@pytest.fixture(scope="session")
def pdf_figures_checked():
    """The checker of a report written with ``--format pdf`` alone: each figure is a link to its PDF
    (a data-URI download link with ``self_contained``), never an ``<img>`` no browser shows."""

    def check(out, stems, self_contained: bool = False) -> None:
        import re

        html = (out / "index.html").read_text(encoding="utf-8")
        imgs = re.findall(r'<img src="([^"]{0,40})', html)
        assert not [s for s in imgs if s.endswith(".pdf") or s.startswith("data:application")], imgs
        for stem in stems:
            assert (out / f"{stem}.pdf").is_file() and not (out / f"{stem}.png").exists(), stem
            if self_contained:  # analytic: the link holds the PDF's own bytes
                m = re.search(rf'<a class="figure-file" download="{stem}.pdf" href="data:application/pdf;base64,'
                              r'([^"]+)">', html)
                assert m and base64.b64decode(m.group(1)) == (out / f"{stem}.pdf").read_bytes(), stem
            else:
                assert f'<a class="figure-file" href="{stem}.pdf">{stem}.pdf</a>' in html, stem
        assert broken_links(out) == []

    return check


@pytest.fixture(scope="session")
def figure_options_checked():
    """The checker of a report written with ``--format png,svg --dpi 60 --self-contained`` (issue 22 row 7)."""

    def check(out, stems, width_in: dict) -> None:
        html = (out / "index.html").read_text(encoding="utf-8")
        assert '<img src="data:image/png;base64,' in html, "--self-contained inlines the images"
        assert 'src="' + stems[0] + '.png"' not in html
        for stem in stems:
            assert (out / f"{stem}.png").is_file() and (out / f"{stem}.svg").is_file(), stem
            assert f'href="{stem}.svg"' in html, f"the page links {stem}.svg"
            if stem in width_in:  # analytic: figure width (in) x 60 dpi
                assert png_size(out / f"{stem}.png")[0] == round(width_in[stem] * 60), stem

    return check


def mcap_topics_and_first_times(path) -> tuple[dict[str, str], dict[str, int]]:
    """An MCAP log's ``{topic: schema name}`` and ``{topic: first log time (ns)}``."""
    from mcap.reader import make_reader

    with open(path, "rb") as fh:
        reader = make_reader(fh)
        summary = reader.get_summary()
        topics = {c.topic: summary.schemas[c.schema_id].name for c in summary.channels.values()}
        first: dict[str, int] = {}
        for _, ch, msg in reader.iter_messages(log_time_order=True):
            first.setdefault(ch.topic, msg.log_time)
    return topics, first


@pytest.fixture(scope="session")
def mcap_first_times():
    """:func:`mcap_topics_and_first_times`, for tests of every log writer."""
    return mcap_topics_and_first_times
