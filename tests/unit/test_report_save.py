"""save_figure: PNG, SVG and PDF with deterministic bytes (same data -> byte-identical files)."""

from __future__ import annotations

import io

import numpy as np
import pytest
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure

from auvcli.output.folder import OutputDir
from auvcli.report.save import parse_formats, save_figure


def _fig(scale: float = 1.0) -> Figure:
    fig = Figure(figsize=(4, 3))
    FigureCanvasAgg(fig)
    ax = fig.add_subplot()
    t = np.linspace(0, 10, 200)
    ax.plot(t, scale * np.sin(t), label="heading ψ")
    ax.fill_between(t, -1, 1, alpha=0.2)  # clip paths: their SVG ids are random without a hash salt
    ax.set_xlabel("time t (s)")
    ax.set_ylabel(r"control energy $\int \delta_r^2\,dt$ (rad² s)")
    ax.legend()
    return fig


def test_same_figure_gives_byte_identical_files(tmp_path):
    """regression: two separate figures from the same data -> identical bytes for png, svg and pdf."""
    fmts = ("png", "svg", "pdf")
    a = save_figure(_fig(), tmp_path / "a", "f", formats=fmts, dpi=80)
    b = save_figure(_fig(), tmp_path / "b", "f", formats=fmts, dpi=80)
    assert a == b == ["f.png", "f.svg", "f.pdf"]
    for n in a:
        da, db = (tmp_path / "a" / n).read_bytes(), (tmp_path / "b" / n).read_bytes()
        assert len(da) > 500 and da == db, n
    svg = (tmp_path / "a" / "f.svg").read_text()
    assert "<dc:date>" not in svg and "Matplotlib v" not in svg
    assert b"CreationDate" not in (tmp_path / "a" / "f.pdf").read_bytes()


def test_different_data_gives_different_files(tmp_path):
    """The determinism is not a constant output: other data -> other bytes."""
    save_figure(_fig(1.0), tmp_path / "a", "f", formats=("png", "svg"))
    save_figure(_fig(0.5), tmp_path / "b", "f", formats=("png", "svg"))
    for n in ("f.png", "f.svg"):
        assert (tmp_path / "a" / n).read_bytes() != (tmp_path / "b" / n).read_bytes()


def test_dpi_sets_the_png_size(tmp_path):
    """analytic: a 4 x 3 in figure at 50 dpi is 200 x 150 px (PNG IHDR width/height)."""
    save_figure(_fig(), tmp_path, "f", dpi=50)
    data = (tmp_path / "f.png").read_bytes()
    assert int.from_bytes(data[16:20], "big") == 200 and int.from_bytes(data[20:24], "big") == 150


def test_into_an_output_dir(tmp_path):
    """The OutputDir target: files land in the finished folder, under a sub-folder when the stem has one."""
    with OutputDir(tmp_path / "out", command="test") as od:
        names = save_figure(_fig(), od, "figs/g", formats=["svg", "png"])
    assert names == ["figs/g.svg", "figs/g.png"]
    assert (tmp_path / "out" / "figs" / "g.svg").is_file() and (tmp_path / "out" / "figs" / "g.png").is_file()


def test_parse_formats():
    assert parse_formats("png, SVG,png") == ("png", "svg")
    with pytest.raises(ValueError, match="'jpg' not allowed: must be one of png, svg, pdf"):
        parse_formats("png,jpg")
    with pytest.raises(ValueError, match="no figure format"):
        parse_formats("")


def test_figure_bytes_are_the_saved_files(tmp_path):
    """Regression: figure_bytes gives exactly the bytes save_figure writes, in every format (the
    reports draw their figures to these bytes and write them into the folder being built)."""
    from auvcli.report.save import FORMATS, figure_bytes

    save_figure(_fig(), tmp_path, "f", formats=FORMATS, dpi=70)
    for f in FORMATS:
        assert figure_bytes(_fig(), f, dpi=70) == (tmp_path / f"f.{f}").read_bytes(), f
    with pytest.raises(ValueError, match="not allowed"):
        figure_bytes(_fig(), "jpg")


def _constrained(n: int = 3) -> Figure:
    fig = Figure(figsize=(6, 5), layout="constrained")
    FigureCanvasAgg(fig)
    t = np.linspace(0, 200, 2000)
    for i, ax in enumerate(fig.subplots(n, 1)):
        ax.plot(t, (10 ** i) * np.sin(t / 7), label=f"series {i}, a long label")
        ax.set_ylabel(f"quantity {i} (unit)")
        ax.legend(loc="upper left", bbox_to_anchor=(1.01, 1.0))  # outside: the layout must make room
    fig.suptitle("three axes")
    return fig


def test_layout_once_places_the_axes_as_matplotlibs_constrained_layout():
    """analytic: figure_bytes lays the figure out once (laid_out_once) instead of in both of
    savefig's draws; the axes land where Matplotlib's own constrained-layout save puts them (same
    engine, same text extents), and the figure keeps its engine and dpi (it is not modified)."""
    from matplotlib.layout_engine import ConstrainedLayoutEngine

    from auvcli.report.save import figure_bytes

    ours, ref = _constrained(), _constrained()
    data = figure_bytes(ours, "png", dpi=110)
    ref.savefig(io.BytesIO(), format="png", dpi=110)
    for a, b in zip(ours.axes, ref.axes, strict=True):
        np.testing.assert_allclose(a.get_position().bounds, b.get_position().bounds, atol=1e-9)
    assert isinstance(ours.get_layout_engine(), ConstrainedLayoutEngine) and ours.dpi == ref.dpi
    assert data[:8] == b"\x89PNG\r\n\x1a\n"
    # the right margin holds the legends: the axes end well before the figure's edge
    assert max(ax.get_position().x1 for ax in ours.axes) < 0.8


def test_layout_once_saves_every_format_with_one_layout(tmp_path):
    """regression: several formats of one figure from one layout, byte-identical run to run, and a
    figure without a layout engine is saved as it is."""
    fmts = ("png", "svg")
    a = save_figure(_constrained(), tmp_path / "a", "f", formats=fmts, dpi=90)
    assert save_figure(_constrained(), tmp_path / "b", "f", formats=fmts, dpi=90) == a
    for n in a:
        assert (tmp_path / "a" / n).read_bytes() == (tmp_path / "b" / n).read_bytes(), n
    plain = _fig()
    before = [ax.get_position().bounds for ax in plain.axes]
    save_figure(plain, tmp_path / "c", "f", formats=("png",), dpi=90)
    assert [ax.get_position().bounds for ax in plain.axes] == before and plain.get_layout_engine() is None
