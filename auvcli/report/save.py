"""Save a matplotlib figure as PNG, SVG and/or PDF with deterministic bytes.

The same figure (same data, same matplotlib) gives byte-identical files every run: no
creation date, no software/version string, and a fixed SVG hash salt (the ids of clip paths
and glyphs in an SVG are otherwise random).

>>> save_figure(fig, od, "gains", formats=("png", "svg"), dpi=150)  # doctest: +SKIP
['gains.png', 'gains.svg']
"""

from __future__ import annotations

import contextlib
import os
from collections.abc import Iterator, Sequence
from pathlib import Path
from typing import Any

__all__ = ["FORMATS", "METADATA", "save_figure", "figure_bytes", "parse_formats", "shown_and_alternates"]

#: Formats :func:`save_figure` writes.
FORMATS: tuple[str, ...] = ("png", "svg", "pdf")

#: Metadata per format that removes every volatile entry (dates, software versions).
METADATA: dict[str, dict[str, None]] = {
    "png": {"Software": None},
    "svg": {"Date": None, "Creator": None},
    "pdf": {"CreationDate": None, "ModDate": None, "Producer": None, "Creator": None},
}

#: rcParams in force while saving (fixed SVG ids, text as paths so no font is needed to view it).
_RC = {"svg.hashsalt": "auvcli", "svg.fonttype": "path", "pdf.compression": 6,
       "figure.autolayout": False, "figure.constrained_layout.use": False}


@contextlib.contextmanager
def laid_out_once(fig: Any, dpi: float) -> Iterator[None]:
    """Within the block, ``fig`` has its constrained layout done (once, at ``dpi``) and no layout
    engine; on leaving, its engine and dpi are restored.

    With a layout engine, ``savefig`` draws the figure twice (a pass with a disabled renderer,
    which lays it out, then the real draw, which lays it out again): one layout here and a save
    without an engine give the same kind of layout for one draw and one layout pass fewer
    (~10 % less time for the paper's four figures, measured serially). Every format saved in
    the block shares the layout (text extents measured by Agg at ``dpi``). A figure without a
    constrained layout is left as it is.

    Parameters
    ----------
    fig : matplotlib.figure.Figure
    dpi : float
        Resolution the layout is measured at (the raster resolution of the save).
    """
    import matplotlib
    from matplotlib.layout_engine import ConstrainedLayoutEngine

    engine = fig.get_layout_engine()
    if not isinstance(engine, ConstrainedLayoutEngine) or not fig.axes:
        yield
        return
    dpi0 = fig.dpi
    try:
        with matplotlib.rc_context(_RC):
            fig.set_dpi(dpi)
            engine.execute(fig)
            fig.set_layout_engine(None)  # with _RC's autolayout False: no engine at all (one draw per save)
        yield
    finally:
        fig.set_layout_engine(engine)
        fig.set_dpi(dpi0)


def parse_formats(spec: str | Sequence[str]) -> tuple[str, ...]:
    """``"png,svg"`` or ``["png", "svg"]`` -> ``("png", "svg")`` (order kept, duplicates dropped).

    Parameters
    ----------
    spec : str or sequence of str
        Comma-separated formats or a sequence of them.

    Raises
    ------
    ValueError
        An empty list or a format not in :data:`FORMATS` (the message names the allowed ones).
    """
    items = spec.split(",") if isinstance(spec, str) else list(spec)
    out: list[str] = []
    for it in items:
        f = str(it).strip().lower()
        if not f:
            continue
        if f not in FORMATS:
            raise ValueError(f"figure format {f!r} not allowed: must be one of {', '.join(FORMATS)}")
        if f not in out:
            out.append(f)
    if not out:
        raise ValueError(f"no figure format given: use one or more of {', '.join(FORMATS)}")
    return tuple(out)


def shown_and_alternates(names: Sequence[str]) -> tuple[str, list[str]]:
    """The file of a figure a page shows (its PNG, else its SVG, else the first) and the others (linked).

    Parameters
    ----------
    names : sequence of str
        The files of one figure, e.g. ``["gains.png", "gains.svg", "gains.pdf"]``.

    Returns
    -------
    (str, list of str)
    """
    shown = next((n for n in names if n.endswith((".png", ".svg"))), names[0])
    return shown, [n for n in names if n != shown]


def name_vehicle(fig: Any, title: str) -> Any:
    """Name the vehicle in ``fig``'s title: ``"TITLE: "`` before its suptitle, else a suptitle ``TITLE``.

    Parameters
    ----------
    fig : matplotlib.figure.Figure
        The figure (changed in place and returned).
    title : str
        The vehicle's title (its file's ``[source] name``); empty: ``fig`` unchanged.
    """
    if not title:
        return fig
    sup = getattr(fig, "_suptitle", None)  # matplotlib's suptitle Text (None until one is set)
    if sup is not None and sup.get_text():
        sup.set_text(f"{title}: {sup.get_text()}")
    else:
        fig.suptitle(title, fontsize=10)
    return fig


def save_figure(fig: Any, target: Any, stem: str, formats: Sequence[str] = ("png",), dpi: float = 150) -> list[str]:
    """Write ``fig`` as ``<stem>.<format>`` for each format; return the file names written.

    Parameters
    ----------
    fig : matplotlib.figure.Figure
        The figure (not modified, not closed).
    target : OutputDir or path
        An open :class:`auvcli.output.folder.OutputDir` (the file goes into the folder being built)
        or a folder (created if missing).
    stem : str
        File name without extension; may contain a sub-folder (``"figs/gains"``).
    formats : sequence of str
        Any of :data:`FORMATS`.
    dpi : float
        Resolution of raster output (PNG; also the raster parts of PDF/SVG), dots per inch.

    Returns
    -------
    list of str
        Relative file names, in the order of ``formats``.
    """
    import matplotlib  # here, not at import: the CLI parses --format before any figure exists

    fmts = parse_formats(formats)
    names = []
    with matplotlib.rc_context(_RC), laid_out_once(fig, dpi):
        for f in fmts:
            rel = f"{stem}.{f}"
            if hasattr(target, "file"):
                path = Path(target.file(rel))
            else:
                path = Path(os.fspath(target)) / rel
                path.parent.mkdir(parents=True, exist_ok=True)
            fig.savefig(path, format=f, dpi=dpi, metadata=dict(METADATA[f]))
            names.append(rel)
    return names


def save_named(figs: Sequence[tuple[str, Any]], target: Any, *, vehicle: str, formats: Sequence[str] = ("png",),
               dpi: float = 150) -> tuple[dict[str, str], dict[str, list[str]]]:
    """Save each ``(stem, figure)`` of a report, its title naming the vehicle (:func:`name_vehicle`).

    Returns
    -------
    (dict, dict)
        stem -> the file shown, stem -> the same figure in the other formats (:func:`shown_and_alternates`).
    """
    images, alternates = {}, {}
    for stem, fig in figs:
        images[stem], alternates[stem] = shown_and_alternates(save_figure(name_vehicle(fig, vehicle), target, stem,
                                                                          formats=formats, dpi=dpi))
    return images, alternates


def figure_bytes(fig: Any, fmt: str = "png", dpi: float = 150) -> bytes:
    """The bytes :func:`save_figure` writes for ``fig`` in format ``fmt`` (nothing written).

    Parameters
    ----------
    fig : matplotlib.figure.Figure
        The figure (not modified, not closed).
    fmt : str
        One of :data:`FORMATS`.
    dpi : float
        Resolution of raster output, dots per inch.

    Returns
    -------
    bytes
    """
    import io

    import matplotlib

    (f,) = parse_formats([fmt])
    buf = io.BytesIO()
    with matplotlib.rc_context(_RC), laid_out_once(fig, dpi):
        fig.savefig(buf, format=f, dpi=dpi, metadata=dict(METADATA[f]))
    return buf.getvalue()
