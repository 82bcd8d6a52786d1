"""Shared layout of the HTML reports: one style, a header linking the reports, a files section.

The reports live side by side (the commands' default ``--out`` folders)::

    reports/paper/index.html        auvcli reproduce-paper
    reports/sweep/index.html        auvcli sweep
    reports/montecarlo/index.html   auvcli montecarlo
    reports/autopilot/, reports/mission/   (later)

:func:`page` wraps a report's body in the common document: the CSS, a header with a link to
every report (``../<folder>/index.html``, always all of them, so the page does not depend on
which siblings exist), the body, and a "Files" section linking every output file of the folder.
:func:`num` formats a number with its unit so that it never wraps. With
``self_contained=True`` the images are inlined as data URIs (:func:`inline_images`) so the
one HTML file can be mailed or published alone.

Typical use in a report writer::

    from auvcli.report import layout as L

    body = "<h2>Figures</h2>" + L.figure("gains.png", "K, S and the switching gain")
    html = L.page("Speed sweep", body, nav_current="sweep", files=L.folder_files(od.tmp),
                  out=od.path, folder=od.tmp, self_contained=False)
    od.write_text("index.html", html)
"""

from __future__ import annotations

import base64
import html as _html
import math
import os
import re
from collections.abc import Iterable, Mapping, Sequence
from pathlib import Path

__all__ = ["CSS", "REPORTS", "MARKER_NAME", "escape", "num", "nav", "files_section", "folder_files",
           "figure", "inline_images", "page"]

#: The reports of the header: (key, default folder name under ``reports/``, title).
REPORTS: tuple[tuple[str, str, str], ...] = (
    ("paper", "paper", "Paper reproduction"),
    ("sweep", "sweep", "Speed sweep"),
    ("montecarlo", "montecarlo", "Monte Carlo"),
    ("study", "study", "Design study"),
    ("autopilot", "autopilot", "Autopilot"),
    ("mission", "mission", "Mission"),
)

#: The command writing each report (header tooltips).
COMMANDS: dict[str, str] = {
    "paper": "auvcli reproduce-paper", "sweep": "auvcli sweep", "montecarlo": "auvcli montecarlo",
    "study": "auvcli study",
    "autopilot": "auvcli autopilot", "mission": "auvcli follow",
}

#: The marker file every auvcli output folder gets when it is complete (written last).
MARKER_NAME = ".auvcli-output.json"

#: What a file is, by name (files section); unknown files get no description.
DESCRIPTIONS: dict[str, str] = {
    "index.html": "this page",
    "provenance.json": "config, versions, git revision, seed (deterministic)",
    MARKER_NAME: "run record: command line, date, host (volatile)",
    "sweep.csv": "one row per speed: trim, models, design, metrics, feasibility",
    "sweep.json": "summary of the sweep",
    "schedule.json": "gain-scheduling run: summary (or why it was skipped)",
    "schedule_trace.csv": "gain-scheduling run: time series",
    "results.csv": "one row per (sample, law): factors, current, metrics, success",
    "worst.csv": "the worst samples of the law under test, with their parameters",
    "summary.json": "summary (the same as --json)",
    "checks.json": "one entry per checked number",
    "findings.json": "published-inconsistency analysis",
}

CSS = """
body{font-family:-apple-system,"Segoe UI",Roboto,Helvetica,Arial,sans-serif;margin:0;color:#1d232a;
background:#f6f7f9;line-height:1.45;font-size:15px}
main{max-width:1180px;margin:0 auto;padding:6px 28px 60px;background:#fff;box-shadow:0 0 12px #0001}
header.site{max-width:1180px;margin:0 auto;padding:8px 28px;background:#25364a;color:#dfe6ee;font-size:14px;
display:flex;flex-wrap:wrap;gap:4px 18px;align-items:baseline}
header.site .brand{font-weight:700;color:#fff;margin-right:8px}
header.site a{color:#cfe0ff;text-decoration:none}header.site a:hover{text-decoration:underline}
header.site .cur{color:#fff;font-weight:600;border-bottom:2px solid #f0c04b}
header.site .off{color:#8796a8}
h1{font-size:26px;margin:14px 0 4px}h2{font-size:20px;margin:34px 0 8px;border-bottom:2px solid #e3e6ea;
padding-bottom:4px}h3{font-size:16px;margin:22px 0 6px}
p.sub{color:#5a6470;margin:0 0 14px}
.badges span,.st{display:inline-block;border-radius:10px;padding:1px 9px;font-size:12.5px;font-weight:600;
white-space:nowrap}
.badges span{font-size:14px;padding:3px 12px;margin-right:8px}
.pass{background:#dff3e4;color:#1c6b33}.fail{background:#fbe0e0;color:#9b1c1c}
.published-inconsistency,.inc{background:#fff1d6;color:#8a5300}
.holds{background:#dff3e4;color:#1c6b33}.holds-approximately{background:#e6eefb;color:#254e8f}
.info{background:#eef0f3;color:#414b57}
.num{white-space:nowrap;font-variant-numeric:tabular-nums}
.tablewrap{overflow-x:auto}
table{border-collapse:collapse;font-size:13px;margin:6px 0 4px}
th,td{border-bottom:1px solid #e6e8eb;padding:4px 7px;text-align:right;vertical-align:top}
td{white-space:nowrap}
th{background:#f1f3f5;font-weight:600;position:sticky;top:0}
td.l,th.l{text-align:left;white-space:normal}td.num{font-family:"SFMono-Regular",Menlo,Consolas,
monospace;font-size:12.5px}
tr.bad td{background:#fbe3e1}
.note{color:#5a6470;font-size:13px;margin:2px 0 6px}
p.note,div.note{background:#f6f8fa;border-left:4px solid #89a;padding:.5em 1em}
figure{margin:16px 0;text-align:center}figure img{max-width:100%;border:1px solid #e3e6ea}
figcaption{font-size:13px;color:#5a6470;margin-top:4px}figcaption .alt a{margin-left:6px}
code,pre{font-family:"SFMono-Regular",Menlo,Consolas,monospace;font-size:12.5px}
code{background:#f0f1f3;padding:0 .2em;border-radius:3px}
pre{background:#f4f5f7;padding:8px 10px;border-radius:4px;overflow-x:auto;white-space:pre-wrap}
dl{display:grid;grid-template-columns:max-content 1fr;gap:2px 16px;font-size:13.5px}dt{color:#5a6470}dd{margin:0}
ul.files{columns:2;font-size:13.5px;padding-left:18px}ul.files li{break-inside:avoid}
ul.files .d{color:#5a6470}
tr.evi td{background:#fffaf0;color:#6b4a00;font-size:12.5px;text-align:left;white-space:normal;
border-bottom:1px solid #f0e2c4}
tr:target td,div.card:target{outline:2px solid #f0c04b;outline-offset:-2px}
td .by{display:block;color:#7a848f;font-size:11.5px;font-weight:400}
.card{border:1px solid #e3e6ea;border-left:5px solid #d4a017;border-radius:6px;padding:10px 14px;margin:12px 0;
background:#fffdf7}.card.ok{border-left-color:#2e9e50;background:#f8fdf9}.card.approx{border-left-color:#3b6fc4;
background:#f7f9fe}
.card h3{margin:0 0 4px}.card ul{margin:6px 0 0 18px;padding:0}.card li{margin:3px 0;font-size:13.5px}
nav.toc{font-size:13.5px;margin:10px 0 0}nav.toc a{margin-right:12px;color:#254e8f;text-decoration:none}
.assume{border:1px solid #e7c66b;background:#fffbea;padding:8px 12px;border-radius:6px;font-size:14px}
"""


def escape(s: object) -> str:
    """HTML-escaped text of ``s`` (quotes included)."""
    return _html.escape(str(s), quote=True)


def num(value: object, fmt: str = ".4g", unit: str | None = None, *, inf: str = "&infin;") -> str:
    """A number (and its unit) that never wraps: ``<span class="num">0.75&nbsp;m/s</span>``.

    Parameters
    ----------
    value : number or None
        ``None``/NaN gives a dash, infinities ``inf``; a non-number is shown escaped.
    fmt : str
        Format specification, e.g. ``".3g"`` or ``".1f"``.
    unit : str, optional
        Unit text (escaped), joined with a non-breaking space.
    inf : str
        HTML for an infinite value.
    """
    if value is None:
        core = "&ndash;"
    else:
        try:
            x = float(value)  # type: ignore[arg-type]
        except (TypeError, ValueError):
            core = escape(value)
        else:
            if math.isnan(x):
                core = "&ndash;"
            elif math.isinf(x):
                core = inf if x > 0 else "&minus;" + inf
            else:
                core = escape(format(x, fmt)).replace("-", "&minus;", 1) if x < 0 else escape(format(x, fmt))
    if unit:
        core += "&nbsp;" + escape(unit)
    return f'<span class="num">{core}</span>'


def nav(current: str, out: str | os.PathLike[str] | None = None,
        reports: Sequence[tuple[str, str, str]] = REPORTS) -> str:
    """The header linking every report (relative links ``../<folder>/index.html``).

    All reports are always linked, whether or not they have been generated yet: the page must
    not depend on what else is on disk (same inputs, byte-identical ``index.html``). A link to
    a report not generated yet leads nowhere until its command has run; the tooltip names it.

    Parameters
    ----------
    current : str
        Key of this report (``"sweep"`` ...), shown highlighted, not linked.
    out : path, optional
        Unused (kept for callers of the earlier signature): the links do not depend on the
        filesystem.
    reports : sequence of (key, folder, title)
        The known reports (default :data:`REPORTS`).
    """
    del out
    items = []
    for key, folder, title in reports:
        if key == current:
            items.append(f'<span class="cur" aria-current="page">{escape(title)}</span>')
        else:
            cmd = COMMANDS.get(key, key)
            items.append(f'<a href="../{escape(folder)}/index.html" title="written by {escape(cmd)} '
                         f'(default --out reports/{escape(folder)})">{escape(title)}</a>')
    return '<header class="site"><span class="brand">auvcli reports</span>' + "".join(items) + "</header>"


def folder_files(folder: str | os.PathLike[str], *, extra: Iterable[str] = ("index.html", MARKER_NAME)) -> list[str]:
    """Every file of a report folder (relative paths, sorted), plus ``extra`` names still to be written.

    Parameters
    ----------
    folder : path
        The folder (for an :class:`~auvcli.output.folder.OutputDir`, its ``tmp`` folder while writing).
    extra : iterable of str
        Files written after the page is rendered (the page itself, the marker).

    Notes
    -----
    The ownership record of the temporary folder (:data:`auvcli.output.temporaries.TMP_RECORD`) is left
    out, since it is removed before the folder is put in place.
    """
    from auvcli.output.temporaries import TMP_RECORD

    root = Path(folder)
    names = {rel for p in root.rglob("*") if p.is_file() and (rel := p.relative_to(root).as_posix()) != TMP_RECORD}
    names |= set(extra)
    return sorted(names, key=lambda n: (n.count("/"), n.startswith("."), n))


def files_section(files: Sequence[str], descriptions: Mapping[str, str] | None = None,
                  title: str = "Files") -> str:
    """A section linking every file (relative links), with a short description where known.

    Parameters
    ----------
    files : sequence of str
        Relative paths inside the report folder.
    descriptions : mapping, optional
        Name -> description, merged over :data:`DESCRIPTIONS`.
    title : str
        Section heading.
    """
    desc = {**DESCRIPTIONS, **(descriptions or {})}
    items = []
    for f in files:
        d = desc.get(f)
        items.append(f'<li><a href="{escape(f)}"><code>{escape(f)}</code></a>'
                     + (f' <span class="d">&ndash; {escape(d)}</span>' if d else "") + "</li>")
    return f'<h2 id="files">{escape(title)}</h2>\n<ul class="files">{"".join(items)}</ul>'


def figure(src: str, caption: str, *, alternates: Sequence[str] = (), alt: str | None = None,
           caption_html: bool = False) -> str:
    """A ``<figure>`` with an image, a caption and links to the other formats of the same figure.

    Parameters
    ----------
    src : str
        Relative path of the image shown (PNG or SVG). A file a browser cannot show in ``<img>``
        (PDF, written alone with ``--format pdf``) is linked in place of the image instead.
    caption : str
        Caption text (escaped unless ``caption_html``).
    alternates : sequence of str
        Relative paths of the same figure in other formats (SVG, PDF), linked in the caption.
    alt : str, optional
        Alternative text (default: the caption).
    caption_html : bool
        ``caption`` is already HTML.
    """
    cap = caption if caption_html else escape(caption)
    if alternates:
        cap += ' <span class="alt">' + "".join(
            f'<a href="{escape(a)}">{escape(a.rsplit(".", 1)[-1].upper())}</a>' for a in alternates) + "</span>"
    if Path(src).suffix.lower() not in _MIME:  # no <img> for a PDF: browsers show nothing
        ext = Path(src).suffix.lstrip(".").upper()
        return (f'<figure><p><a class="{_FIGURE_LINK}" href="{escape(src)}">{escape(Path(src).name)}</a> '
                f"({escape(ext)}; open the file to see the figure)</p><figcaption>{cap}</figcaption></figure>")
    return (f'<figure><img src="{escape(src)}" alt="{escape(alt if alt is not None else caption)}">'
            f"<figcaption>{cap}</figcaption></figure>")


_MIME = {".png": "image/png", ".svg": "image/svg+xml", ".jpg": "image/jpeg", ".jpeg": "image/jpeg",
         ".gif": "image/gif"}
_SRC = re.compile(r"""(<img\b[^>]*?\bsrc=)(["'])([^"']+)\2""", re.IGNORECASE)
#: Class of the link :func:`figure` puts in place of an image no browser shows in ``<img>`` (PDF).
_FIGURE_LINK = "figure-file"
_LINK = re.compile(rf"""<a class="{_FIGURE_LINK}" href="([^"]+)">""")


def inline_images(text: str, folder: str | os.PathLike[str]) -> str:
    """Replace every ``<img src="relative/file">`` by a data URI of that file in ``folder``.

    A figure linked in place of its image (a PDF, :func:`figure`) becomes a download link holding
    the file as a data URI: browsers refuse to open a data URI typed or clicked as a page (and an
    embedded PDF viewer is not everywhere), but every browser saves one with ``download``.

    Parameters
    ----------
    text : str
        HTML.
    folder : path
        Folder the relative ``src`` paths are resolved against.

    Raises
    ------
    FileNotFoundError
        A referenced image is missing (a self-contained page must not reference anything).
    """
    root = Path(folder)

    def repl(m: re.Match) -> str:
        src = _html.unescape(m.group(3))
        if src.startswith("data:"):
            return m.group(0)
        p = root / src
        mime = _MIME.get(p.suffix.lower(), "application/octet-stream")
        data = base64.b64encode(p.read_bytes()).decode("ascii")
        return f"{m.group(1)}{m.group(2)}data:{mime};base64,{data}{m.group(2)}"

    def link(m: re.Match) -> str:
        p = root / _html.unescape(m.group(1))
        data = base64.b64encode(p.read_bytes()).decode("ascii")
        mime = "application/pdf" if p.suffix.lower() == ".pdf" else "application/octet-stream"
        return f'<a class="{_FIGURE_LINK}" download="{escape(p.name)}" href="data:{mime};base64,{data}">'

    return _LINK.sub(link, _SRC.sub(repl, text))


def page(title: str, body: str, nav_current: str, files: Sequence[str] = (), *,
         out: str | os.PathLike[str] | None = None, folder: str | os.PathLike[str] | None = None,
         self_contained: bool = False, descriptions: Mapping[str, str] | None = None) -> str:
    """The complete HTML document of a report.

    Parameters
    ----------
    title : str
        Document title (``<title>``; the body brings its own ``<h1>``).
    body : str
        HTML of the report's content.
    nav_current : str
        Key of this report in :data:`REPORTS` (highlighted in the header).
    files : sequence of str
        Files of the report folder to link in the "Files" section (empty: no section).
    out : path, optional
        Final folder of the report (unused by the header, whose links do not depend on the filesystem).
    folder : path, optional
        Folder holding the images now (e.g. ``OutputDir.tmp``); needed with ``self_contained``.
    self_contained : bool
        Inline the images as data URIs (one file that stands alone).
    descriptions : mapping, optional
        File name -> description for the files section.
    """
    doc = (f'<!DOCTYPE html>\n<html lang="en"><head><meta charset="utf-8">'
           f'<meta name="viewport" content="width=device-width, initial-scale=1">'
           f"<title>{escape(title)}</title><style>{CSS}</style></head>\n<body>\n"
           f"{nav(nav_current, out)}\n<main>\n{body}\n"
           f"{files_section(files, descriptions) if files else ''}\n</main>\n</body></html>\n")
    if self_contained:
        if folder is None:
            raise ValueError("page(self_contained=True) needs the folder holding the images")
        doc = inline_images(doc, folder)
    return doc
