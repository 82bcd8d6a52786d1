"""The ``index.html`` of the paper report, in the shared layout (:mod:`auvcli.report.layout`).

Rendering only: every number comes from the :class:`~auvcli.report.paper_report.PaperReport`
(checks, findings, simulation metrics) or from the provenance record. Every check row has the
anchor ``#check-<id>`` and every finding card ``#finding-<id>``; a mention of a check or finding
id in any text of the page links to it (:func:`link_ids`). Each check row names its equation
and the ``module:function`` that computed it.
"""

from __future__ import annotations

import collections
import html
import math
import re

import numpy as np

from auvcli.paper import published as P
from auvcli.paper.checks.record import COMPARISON_TEXT, TABLES
from auvcli.provenance import git_text
from auvcli.report import layout as L
from auvcli.simulate.metrics import BOUND_NOT_APPLICABLE, bound_applies

#: The page's style is the one of every report (:data:`auvcli.report.layout.CSS`).
CSS = L.CSS


def escape(s: object) -> str:
    """HTML-escaped text of ``s`` (quotes included)."""
    return html.escape(str(s), quote=True)


def fmt_number(x: object, fmt: str = ".6g", inf: str = "&infin;") -> str:
    """A number for an HTML table: dash for None/NaN, ``inf`` for infinities, text escaped."""
    if x is None:
        return "&ndash;"
    try:
        xf = float(x)
    except (TypeError, ValueError):
        return escape(x)
    if math.isnan(xf):
        return "&ndash;"
    if math.isinf(xf):
        return inf
    return L.num(xf, fmt)


_e = escape
_num = fmt_number


def anchor(kind: str, ident: str) -> str:
    """The element id of a check (``kind="check"``) or finding: ``check-eq10.A.v.r``, ``finding-F24``.

    Parameters
    ----------
    kind : {"check", "finding"}
        What is anchored.
    ident : str
        The check or finding id.
    """
    return f"{kind}-{ident}"


class IdLinker:
    """Turns every mention of a known check or finding id in (escaped) text into a link to its anchor.

    Parameters
    ----------
    check_ids : iterable of str
        Ids of the checks on the page.
    finding_ids : iterable of str
        Ids of the findings on the page.
    """

    def __init__(self, check_ids, finding_ids) -> None:
        self.targets = {i: anchor("check", i) for i in check_ids}
        self.targets.update({i: anchor("finding", i) for i in finding_ids})
        words = sorted(self.targets, key=len, reverse=True)
        self.rx = re.compile(r"(?<![\w.#-])(" + "|".join(re.escape(w) for w in words) + r")(?![\w-]|\.\w)") \
            if words else None

    def __call__(self, text: str, skip: str | None = None) -> str:
        """Escape ``text`` and link the ids in it (except ``skip``, the element's own id).

        Parameters
        ----------
        text : str
            Plain text.
        skip : str, optional
            An id not to link (a row does not link to itself).
        """
        out = escape(text)
        if self.rx is None:
            return out
        return self.rx.sub(lambda m: m.group(1) if m.group(1) == skip else
                           f'<a href="#{escape(self.targets[m.group(1)])}">{m.group(1)}</a>', out)


def link_ids(text: str, check_ids, finding_ids) -> str:
    """``text`` escaped, with each known check/finding id linked to ``#check-<id>`` / ``#finding-<id>``.

    Parameters
    ----------
    text : str
        Plain text.
    check_ids : iterable of str
        Check ids on the page.
    finding_ids : iterable of str
        Finding ids on the page.
    """
    return IdLinker(check_ids, finding_ids)(text)


def _rel(x) -> str:
    if x is None or (isinstance(x, float) and math.isnan(x)):
        return "&ndash;"
    return L.num(100 * float(x), ".3g", "%")


def _status(s: str) -> str:
    return f'<span class="st {_e(s)}">{_e(s)}</span>'


def _common_sentences(texts: list[str]) -> str:
    """The longest run of whole leading sentences shared by all ``texts``."""
    if not texts:
        return ""
    split = [t.split(". ") for t in texts]
    out = []
    for parts in zip(*split, strict=False):
        if all(p == parts[0] for p in parts):
            out.append(parts[0])
        else:
            break
    s = ". ".join(out)
    return s + ("." if out and not s.endswith(".") else "") if out else ""


#: Columns of a check table per comparison kind: (header, record field, number format).
_COLUMNS = {
    "published": (("published", "published", "g"), ("reproduced", "reproduced", ".6g"),
                  ("abs error", "abs_error", ".3g"), ("rel error", "rel_error", "rel"),
                  ("tolerance", "tolerance", ".3g")),
    "analytic": (("published", "published", "g"), ("model coefficient (reference)", "reference", ".7g"),
                 ("eq. 8 formula (reproduced)", "reproduced", ".7g"), ("abs error", "abs_error", ".3g"),
                 ("rel error", "rel_error", "rel"), ("tolerance", "tolerance", ".3g")),
    "condition": (("printed input", "published", "g"), ("bound it must exceed (reference)", "reference", ".4g"),
                  ("margin (reproduced)", "reproduced", ".3g")),
}
#: One-line explanation above a table, per comparison kind.
_KIND_NOTE = {
    "published": "",
    "analytic": "Formula-vs-model check (internal, not a reproduction): the paper prints formulas only, so there "
                "is no published number "
                "(published = null in checks.json); the formula of eq. 8 on the data file is compared with the "
                "coefficient the full 6-DOF model uses.",
    "condition": "Condition check: an inequality the paper states. The printed input is compared with the bound it "
                 "must exceed; the margin (input - bound) must be > 0. No abs/rel error: the margin is not a "
                 "reproduction of a printed number.",
}


def _check_table(df, link=None) -> str:
    ev = list(df["evidence"])
    common = _common_sentences(ev)
    if not common and ev:
        text, count = collections.Counter(ev).most_common(1)[0]
        common = text if count >= 2 else ""
    kinds = set(df["comparison"]) if "comparison" in df else {"published"}
    kind = kinds.pop() if len(kinds) == 1 else "published"
    cols = _COLUMNS[kind]
    link = link or IdLinker((), ())
    head = ["quantity", "eq.", *(h for h, _, _ in cols), "verdict"]
    rows = ['<table><thead><tr>' + "".join(f'<th class="{"l" if i == 0 else ""}">{_e(h)}</th>'
                                            for i, h in enumerate(head)) + "</tr></thead><tbody>"]
    for r in df.to_dict(orient="records"):
        cells = []
        for _, field, fmt in cols:
            v = r.get(field)
            if field == "published" and kind == "analytic":
                cells.append("<span class='num'>formula only</span>")
            elif fmt == "rel":
                cells.append(_rel(v))
            else:
                cells.append(_num(v, fmt))
        by = r.get("computed_by") or ""
        rows.append(f'<tr id="{_e(anchor("check", r["id"]))}"><td class="l">{_e(r["quantity"])} '
                    f'<a href="#{_e(anchor("check", r["id"]))}"><code style="color:#8a939c">{_e(r["id"])}</code></a> '
                    f'<span class="note">[{_e(r.get("kind", ""))}]</span>'
                    + (f'<span class="by">computed by <code>{_e(by)}</code></span>' if by else "") + "</td>"
                    f'<td class="num">{_e(r.get("equation", ""))}</td>'
                    + "".join(f'<td class="num">{c}</td>' for c in cells) + f"<td>{_status(r['status'])}</td></tr>")
        evidence = r["evidence"]
        extra = evidence[len(common):].strip() if evidence.startswith(common) else evidence
        if extra:
            rows.append(f'<tr class="evi"><td colspan="{len(head)}">{link(extra, r["id"])}</td></tr>')
    rows.append("</tbody></table>")
    note = " ".join(x for x in (_KIND_NOTE[kind], common) if x)
    return (f'<p class="note">{link(note)}</p>' if note else "") + '<div class="tablewrap">' + "".join(rows) \
        + "</div>"


def _finding_card(f, link=None) -> str:
    link = link or IdLinker((), ())
    cls = {"published-inconsistency": "", "holds": "ok", "holds-approximately": "approx"}.get(f.verdict, "")
    items = "".join(f"<li>{link(e, f.id)}</li>" for e in f.evidence)
    aid = _e(anchor("finding", f.id))
    return (f'<div class="card {cls}" id="{aid}"><h3><a href="#{aid}">{_e(f.id)}</a> &middot; eq. {_e(f.equation)}: '
            f'{_e(f.title)} {_status(f.verdict)}</h3><div>{link(f.summary, f.id)}</div><ul>{items}</ul></div>')


def _scenario(cfg, report) -> str:
    sim = cfg.section("simulation")
    d = report.design
    course = ", ".join(f"{math.degrees(h):g} deg at t = {t:g} s"
                       for t, h in zip(sim.course.times_s, sim.course.headings_rad, strict=True))
    dist = sim.disturbance
    if dist.kind == "none":
        dtext = "none"
    else:
        dtext = (f"{dist.kind}: sway force {dist.sway_force_N:g} N, yaw moment {dist.yaw_moment_Nm:g} N m"
                 + (f", period {dist.period_s:g} s" if dist.kind == "sinusoid" else "")
                 + (f", from t = {dist.start_s:g} s" if dist.kind == "step" else ""))
    dfm = report.sim.metrics["delta_f_max"] if report.sim is not None else None
    eta = ", ".join(f"{e:g} at {s:g} m/s" for s, e in zip(d.speed, d.law.eta, strict=True))
    rows = [
        ("vehicle", f"{_e(report.reproduction.params.name)} (data file {_e(cfg.vehicle.file.name)}), "
                    f"water density {cfg.vehicle.water_density:g} kg/m<sup>3</sup>"),
        ("operating points", ", ".join(f"{s:g} m/s" for s in P.PAPER_SPEEDS)),
        ("design inputs of the checks", f"the config's (model-vs-paper checks): poles "
                                        f"{_e([float(x) for x in report.reproduction.law.poles])}, eta "
                                        + ", ".join(f"{e:g} at {s:g} m/s" for s, e in zip(
                                            report.reproduction.law.speed, report.reproduction.law.eta, strict=True))
                                        + f", phi {float(report.reproduction.law.phi[0]):g}; the paper-vs-paper checks "
                                        f"use the printed ones (poles {_e(list(P.PAPER_POLES))}, eta "
                                        f"{_e(P.PAPER_ETA)}, phi {P.PAPER_PHI:g})"),
        ("simulated laws", f"[design] model = {_e(d.model)}, poles {_e([float(x) for x in d.law.poles])}, eta {eta} "
                           f"({_e(d.eta_rule)}), phi {_e(float(d.law.phi[0]))}"),
        ("course command", _e(course) + f"; initial heading {math.degrees(sim.initial_heading):g} deg"),
        ("disturbance", _e(dtext) + ("" if dfm is None else
                                     f"; equivalent yaw-plane ||Delta f|| max {_num(np.max(dfm), '.3g')} "
                                     f"(declared bound {P.PAPER_DELTA_F_BOUND:g})")),
        ("ocean current", _e(f"{list(sim.current_ned)} m/s NED") + (
            f"; sway fed back relative to the {_e(sim.sway_reference)}" if any(sim.current_ned) else "")),
        ("integration", _e(f"RK4, dt = {sim.dt:g} s, {sim.duration:g} s; rudder saturation "
                           f"{'on' if sim.rudder_saturation else 'off'} (+-"
                           f"{math.degrees(report.reproduction.params.fin_limit):g} deg); actuator lag "
                           f"{'on' if sim.actuator_lag else 'off'}")),
    ]
    if report.inputs:
        rows.append(("printed design inputs", "; ".join(
            f"{_e(x['quantity'])} {_e(x['equation'])}: printed {_num(x['published'], 'g')}, used "
            f"{_num(x['used'], 'g')}" for x in report.inputs)
            + " &ndash; checked as config-vs-paper (table Design inputs), never counted as reproduction passes"))
    dl = "".join(f"<dt>{k}</dt><dd>{v}</dd>" for k, v in rows)
    return (
        '<div class="assume"><b>Assumed scenario.</b> The paper states neither the course command nor the '
        "disturbance behind its Figs. 4&ndash;5 (&ldquo;desired values is reached &hellip; even if disturbances "
        "exist&rdquo;). The manoeuvre below is our assumption, read from the <code>[simulation]</code> section of "
        f"<code>{_e(cfg.path.name if cfg.path else 'the default config')}</code>; it is not a printed result and is "
        "not checked against the paper.</div>" + f"<dl>{dl}</dl>")


def _laws(report) -> str:
    law = report.reproduction.law
    out = []
    for i, s in enumerate(law.speed):
        eq = "(28)" if np.isclose(s, 0.75) else "(29)"
        key = "eq28" if eq == "(28)" else "eq29"
        Kp, Sp = P.vector(f"{key}.K"), P.vector(f"{key}.S")
        g = P.get(f"{key}.gain").value
        printed = (f"u_rudder = -[{Kp[0]:g} {Kp[1]:g} {Kp[2]:g}]x + {g:g} * tanh([{Sp[0]:g} {Sp[1]:g} "
                   f"{Sp[2]:g}]x / {P.PAPER_PHI:g})")
        out.append(f"<h3>{eq} u0 = {s:g} m/s</h3><pre>printed     {_e(printed)}\nreproduced  "
                   f"{_e(law.law_text(i))}</pre>")
    return "".join(out)


def _bound_cells(r: dict, sw: str) -> str:
    """The two reaching-bound cells of a chattering-table row: the bounds, or n/a when the rudder saturated."""
    if not bound_applies(r.get(f"saturation_{sw}", 0.0)):
        return "<td class='num'>n/a (saturated)</td>" * 2
    return (f"<td class='num'>{_num(r.get(f'reaching_bound_{sw}_s'), '.4g')}</td>"
            f"<td class='num'>{_num(r.get(f'reaching_bound_disturbed_{sw}_s'), '.4g')}</td>")


def _chattering(report) -> str:
    from auvcli.report.paper_report import chattering_verdict

    ch = report.chattering
    if not len(ch):
        return "<p>No simulation.</p>"
    from auvcli.report import names as N

    head = ("speed (m/s)", "switching", N.text("rudder_tv"), N.text("rudder_reversals"), N.text("control_energy"),
            N.text("settling_time"), N.text("overshoot"), "final heading error (deg)", N.text("reaching_time"),
            N.text("reaching_bound"), "bound with disturbance (s)")
    rows = ["<div class='tablewrap'><table><thead><tr>" + "".join(f"<th>{_e(h)}</th>" for h in head)
            + "</tr></thead><tbody>"]
    for r in ch.to_dict(orient="records"):
        for sw in ("sign", "tanh"):
            rows.append(
                f"<tr><td>{L.num(r['speed_mps'], 'g')}</td><td>{sw}</td>"
                f"<td class='num'>{_num(r[f'tv_{sw}_rad'], '.4g')}</td>"
                f"<td class='num'>{int(r[f'reversals_{sw}'])}</td>"
                f"<td class='num'>{_num(r[f'energy_{sw}_rad2s'], '.4g')}</td>"
                f"<td class='num'>{_num(r[f'settling_{sw}_s'], '.4g')}</td>"
                f"<td class='num'>{_num(r[f'overshoot_{sw}_deg'], '.3g')}</td>"
                f"<td class='num'>{_num(r[f'final_error_{sw}_deg'], '.3g')}</td>"
                f"<td class='num'>{_num(r.get(f'reaching_{sw}_s'), '.4g')}</td>"
                + _bound_cells(r, sw) + "</tr>")
    rows.append("</tbody></table></div>")
    rows.append("<p class='note'>Reaching: first time |&sigma;| &le; &phi; after the last course change. The bound "
                "|&sigma;<sub>0</sub>|/&eta; is the ideal reaching law (16) without a disturbance; with the "
                "disturbance (22) only guarantees |&sigma;<sub>0</sub>|/(&eta; &minus; ||S|| max||&Delta;f||), "
                "&infin; when &eta; &le; ||S|| max||&Delta;f|| (no finite guarantee)."
                + (f" <b>n/a</b>: the rudder saturated in that run, and {_e(BOUND_NOT_APPLICABLE)}."
                   if any(not bound_applies(r.get(f"saturation_{sw}", 0.0)) for r in ch.to_dict(orient="records")
                          for sw in ("sign", "tanh")) else "") + "</p>")
    verdict = "".join(f"<li>{_e(s)}</li>" for s in chattering_verdict(ch))
    return ("<p>The paper concludes that the sign law chatters, &ldquo;consumes a lot of control energy and damages "
            "AUV&rdquo;, and that tanh prevents it. Measured on the 6-DOF runs of Figs. 4&ndash;5:</p>"
            + "".join(rows) + f'<ul style="font-size:13.5px">{verdict}</ul>')


def _provenance(prov: dict, run: dict | None) -> str:
    cfg = prov.get("config") or {}
    veh = cfg.get("vehicle") or {}
    git = prov.get("git") or {}
    versions = prov.get("versions") or {}
    extra = prov.get("extra") or {}
    del run  # date, host, command: only in the marker file, so that index.html is byte-identical
    rows = [
        ("config", f"<code>{_e(cfg.get('file'))}</code>" + (f" ({_e(cfg['origin'])})" if cfg.get("origin") else "")
                   + f" sha256 <code>{_e((cfg.get('sha256') or '')[:16])}</code>"),
        ("vehicle data", f"<code>{_e(veh.get('file'))}</code> sha256 <code>{_e((veh.get('sha256') or '')[:16])}"
                         f"</code>, rho {_e(veh.get('water_density_kg_m3'))} kg/m<sup>3</sup>"),
        ("git revision", f"<code>{_e(git_text(git))}</code>"),
        ("simulation backend", _e(extra.get("simulation_backend") or "none")),
        ("packages", ", ".join(f"{_e(k)} {_e(v)}" for k, v in versions.items())),
        ("paper", _e(P.CITATION)),
    ]
    return ("<p class='note'><a href='provenance.json'>provenance.json</a> holds the deterministic part "
            "(identical for identical inputs, like this page); date, host, platform and the command line are in "
            "<a href='.auvcli-output.json'><code>.auvcli-output.json</code></a>.</p>"
            "<dl>" + "".join(f"<dt>{k}</dt><dd>{v}</dd>" for k, v in rows) + "</dl>")


def render_index(report, cfg, prov: dict, tables: dict, figs: dict[str, str], logs: list[str],
                 run: dict | None = None, *, files: list[str] | None = None,
                 alternates: dict[str, list[str]] | None = None, folder=None, self_contained: bool = False) -> str:
    """The report page as one HTML string (shared layout: header, style, files section).

    Parameters
    ----------
    report : PaperReport
    cfg : Config
    prov : dict
        The deterministic provenance record written to ``provenance.json``
        (:meth:`auvcli.output.folder.OutputDir.write_provenance`).
    tables : dict
        Check tables by key (:func:`auvcli.report.paper_report.equation_tables`).
    figs : dict
        Figure stem -> relative path of the image shown (PNG, else SVG).
    logs : list of str
        Relative MCAP paths.
    run : dict, optional
        The volatile part (:func:`auvcli.provenance.volatile_provenance`); not shown, so that the
        page is byte-identical for the same inputs (it lives in the marker file).
    files : list of str, optional
        Every file of the report folder (linked in the Files section); default: the files the
        page knows of.
    alternates : dict, optional
        Figure stem -> the same figure in the other formats written (linked under it).
    folder : path, optional
        Folder holding the images now (needed with ``self_contained``).
    self_contained : bool
        Inline the images as data URIs.
    """
    from auvcli.paper.checks.record import KIND_TEXT, counts_by_kind, summary_line

    n = report.counts
    total = len(report.checks)
    by = counts_by_kind(report.checks)
    m = by["model-vs-paper"]
    verdict = ("No check fails: every reproduced number is within tolerance, or the printed number disagrees with "
               "two independent computations that agree with each other (published-inconsistency)."
               if n["fail"] == 0 else f"{n['fail']} check(s) FAIL.")
    kind_rows = "".join(
        f"<tr><td class='l'><b>{_e(k)}</b> &ndash; {_e(KIND_TEXT[k])}</td><td class='num'>{b['n']}</td>"
        f"<td class='num'>{b['pass']}</td><td class='num'>{b['published-inconsistency']}</td>"
        f"<td class='num'>{b['fail']}</td></tr>" for k, b in by.items())
    link = IdLinker([c.id for c in report.checks], [f.id for f in report.findings])
    alternates = alternates or {}
    parts = [
        "<h1>Reproduction of &ldquo;Sliding Mode Control of Autonomous Underwater Vehicle&rdquo;</h1>",
        f"<p class='sub'>{_e(P.CITATION)}. NPS AUV II, full 6-DOF model; generated by <code>auvcli "
        "reproduce-paper</code>.</p>",
        f"<div class='badges'><span class='info'>{m['n']} model-vs-paper checks</span>"
        f"<span class='pass'>{m['pass']} reproduced</span>"
        f"<span class='info'>of all {total} checks:</span>"
        f"<span class='inc'>{n['published-inconsistency']} published-inconsistency</span>"
        f"<span class='{'fail' if n['fail'] else 'pass'}'>{n['fail']} fail</span></div>",
        f"<p><b>{_e(verdict)}</b></p>",
        "<table><thead><tr><th class='l'>kind (what is compared)</th><th>checks</th><th>pass</th>"
        "<th>published-inconsistency</th><th>fail</th></tr></thead><tbody>" + kind_rows + "</tbody></table>",
        f"<p class='note'>{_e(summary_line(report.checks))} Only model-vs-paper passes count as reproduction "
        "passes.</p>",
        "<nav class='toc'><a href='#scenario'>Scenario</a><a href='#findings'>Inconsistencies</a>"
        "<a href='#tables'>Tables</a>"
        "<a href='#laws'>Control laws</a><a href='#figures'>Figures</a><a href='#chattering'>Chattering</a>"
        "<a href='#provenance'>Provenance</a><a href='#files'>Files</a>"
        "<a href='../autopilot/index.html'>Beyond the paper: autopilot &rarr;</a></nav>",
        f"<p class='note'>{total} checks, each of which can fail. Comparisons (<code>comparison</code> in "
        "checks.json): " + "; ".join(f"<b>{_e(k)}</b> &ndash; {_e(v)}" for k, v in COMPARISON_TEXT.items()) + ".</p>",
        "<p class='note'>Verdicts: <b>pass</b> &ndash; within the tolerance of <code>published.csv</code> (reason "
        "per row in <code>tolerance_reason</code>); <b>published-inconsistency</b> &ndash; only when our number was "
        "computed two independent ways that agree to <code>agreement_tol</code> and both disagree with the printed "
        "number; <b>fail</b> &ndash; any other disagreement (including our two computations disagreeing). "
        "Equation numbers are the paper's.</p>",
        "<h2 id='scenario'>Scenario and settings</h2>", _scenario(cfg, report),
        "<h2 id='findings'>Where the paper contradicts itself</h2>",
        "<p class='note'>Each relation the paper states between its own equations, evaluated with its printed "
        "numbers; every statement below is computed (see <a href='findings.json'>findings.json</a>).</p>",
        "".join(_finding_card(f, link) for f in report.findings),
        "<h2 id='tables'>Published vs reproduced</h2>",
        "<p class='note'>One row per printed number (<a href='checks.json'>checks.json</a>, CSV per table in "
        "<code>tables/</code>). Tolerances are absolute; rel error = abs error / |published| (or / |reference| for "
        "the analytic eq. 8 rows).</p>",
    ]
    for key, df in tables.items():
        eq, title = TABLES[key]
        parts.append(f"<h3>{_e(eq)} {_e(title)} <a class='note' href='tables/{key}.csv'>csv</a></h3>")
        parts.append(_check_table(df, link))
    parts += ["<h2 id='laws'>Control laws (28) and (29)</h2>", _laws(report), "<h2 id='figures'>Figures</h2>"]
    captions = {
        "fig3": "Fig. 3 &ndash; the switching functions: tanh(&sigma;/&phi;) for &phi; &isin; {0.1, 0.5, 1} and "
                "sign(&sigma;). (The laws (28)&ndash;(29) use &phi; = 0.01, steeper than any curve of the paper's "
                "Fig. 3.)",
        "fig4": "Fig. 4 &ndash; course angle and rudder at u0 = 0.75 m/s, sign and tanh laws on the 6-DOF model, "
                "with the commanded course (assumed scenario). Bottom: the rudder in a 10 s window of the sliding "
                "phase.",
        "fig5": "Fig. 5 &ndash; the same at u0 = 1.5 m/s.",
        "chattering": "Chattering comparison: rudder total variation, rate reversals and control energy, sign vs "
                      "tanh per speed (dot plot on log axes: position, not length, carries the value; sign/tanh ratio "
                      "beside each "
                      "pair).",
    }
    for name, rel in figs.items():
        parts.append(L.figure(rel, captions.get(name, ""), alternates=alternates.get(name, ()), alt=name,
                              caption_html=True))
    if logs:
        parts.append("<p class='note'>Run logs (MCAP, open in Foxglove): "
                     + ", ".join(f"<a href='{_e(x)}'>{_e(x)}</a>" for x in logs) + "</p>")
    parts += ["<h2 id='chattering'>Chattering: does tanh help? (sign vs tanh, with numbers)</h2>",
              _chattering(report)]
    parts += ["<h2 id='beyond'>Beyond the paper</h2>",
              "<p class='note'>Not part of the paper's checks above: the diving plane and the coupled yaw + depth "
              "autopilot (<code>auvcli autopilot</code>) &ndash; <a href='../autopilot/index.html'>coupled "
              "autopilot report</a>.</p>"]
    known = sorted({"checks.json", "findings.json", "summary.json", "provenance.json", "tables/checks.csv",
                    *[f"tables/{k}.csv" for k in tables], *(["tables/chattering.csv"] if len(report.chattering)
                                                              else []),
                    *(["tables/inputs.csv"] if report.inputs else []), *figs.values(),
                    *(a for alts in alternates.values() for a in alts), *logs, "index.html", L.MARKER_NAME})
    parts += ["<h2 id='provenance'>Provenance</h2>", _provenance(prov, run)]
    descriptions = {"tables/checks.csv": "every check, one row each (the same as checks.json)",
                    "tables/chattering.csv": "sign vs tanh per speed", "tables/inputs.csv": "printed design inputs",
                    **{f"tables/{k}.csv": f"checks of {TABLES[k][0]} {TABLES[k][1]}" for k in tables},
                    **{x: "closed-loop run (MCAP; open in Foxglove)" for x in logs}}
    return L.page("auvcli reproduce-paper: Sliding Mode Control of AUV", "\n".join(parts), "paper",
                  files if files is not None else known,
                  folder=folder, self_contained=self_contained, descriptions=descriptions)
