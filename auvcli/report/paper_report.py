"""``reproduce-paper``: the report of the paper study (rendering only; nothing is computed here).

:func:`auvcli.paper.study.run_paper_study` runs the pipeline and the checks once and returns
a :class:`~auvcli.paper.study.PaperReport` (no files); :func:`write` puts it in a folder
through :class:`auvcli.output.folder.OutputDir` (all or nothing):

==========================  ================================================================
``index.html``              tables, figures, scenario, inconsistency findings, provenance
``checks.json``             one entry per checked number (list)
``findings.json``           the published-inconsistency analysis with its numbers
``summary.json``            counts, timings, chattering table, file list
``provenance.json``         config, package versions, git revision, date
``tables/*.csv``            one table per equation (``eq10.csv`` ...), ``checks.csv``,
                            ``chattering.csv``
``fig3.png`` ...            Fig. 3, Fig. 4, Fig. 5, the chattering comparison
``logs/*.mcap``             the four closed-loop runs behind Figs. 4-5
==========================  ================================================================

The checks use the config (vehicle, rho, ``[design]`` poles, eta, phi; eq. 22 on the model along
the ``[simulation]`` manoeuvre; :mod:`auvcli.paper.checks`); the simulated laws come from the same
``[design]`` section through the design stage, the manoeuvre from ``[simulation]``.
"""

from __future__ import annotations

import time
from pathlib import Path

import pandas as pd

from auvcli.paper.checks.record import TABLES, Check, to_frame
from auvcli.paper.study import PaperReport  # noqa: F401
from auvcli.report.save import shown_and_alternates


def chattering_verdict(ch: pd.DataFrame) -> list[str]:
    """Sentences testing the paper's conclusion ('sign consumes a lot of control energy') with numbers."""
    out = []
    for _, r in ch.iterrows():
        out.append(
            f"u0 = {r.speed_mps:g} m/s: rudder total variation sign {r.tv_sign_rad:.3g} rad vs tanh "
            f"{r.tv_tanh_rad:.3g} rad ({r.tv_ratio:.0f}x), rate reversals {int(r.reversals_sign)} vs "
            f"{int(r.reversals_tanh)}; control energy ∫δr² dt {r.energy_sign_rad2s:.4g} vs "
            f"{r.energy_tanh_rad2s:.4g} rad² s ({r.energy_ratio:.1f}x).")
    tv_all = bool((ch.tv_ratio > 10).all())
    e_all = bool((ch.energy_excess_pct > 10).all())
    out.append(
        ("Chattering: confirmed at both speeds, tanh removes it (total variation down "
         f"{ch.tv_ratio.min():.0f}-{ch.tv_ratio.max():.0f}x). " if tv_all else
         "Chattering: not confirmed at every speed. ")
        + ("Energy: sign costs markedly more control energy (> 10 %) at both speeds."
           if e_all else
           f"Energy: the excess of sign over tanh is {ch.energy_excess_pct.min():+.1f} to "
           f"{ch.energy_excess_pct.max():+.1f} %, so 'consumes a lot of control energy' is not borne out "
           "in this scenario: the course change itself dominates the energy; the damage argument "
           "(rudder activity) is."))
    return out


def inputs_frame(inputs: list[dict]) -> pd.DataFrame:
    """The printed design inputs as a table (``tables/inputs.csv``)."""
    return pd.DataFrame(inputs, columns=["id", "equation", "quantity", "published", "used", "unit", "note"])


def equation_tables(checks: list[Check]) -> dict[str, pd.DataFrame]:
    """The checks grouped into one table per equation (key from :data:`TABLES`), report order."""
    df = to_frame(checks)
    tabs = {}
    tkey = [c.table for c in checks]
    df["table"] = tkey
    for key in TABLES:
        sub = df[df.table == key].drop(columns=["table"])
        if len(sub):
            tabs[key] = sub.reset_index(drop=True)
    return tabs


def shown_figure(stem: str, formats: tuple[str, ...]) -> tuple[str, list[str]]:
    """The file of figure ``stem`` the page shows (PNG, else SVG, else PDF) and the other formats' files.

    Parameters
    ----------
    stem : str
        Figure file name without extension.
    formats : tuple of str
        The formats written.
    """
    return shown_and_alternates([f"{stem}.{f}" for f in formats])


def _put_figures(od, rendered: dict) -> None:
    """Write rendered figure files (stem -> [(file name, bytes)]) into the folder being built."""
    for files in rendered.values():
        for rel, data in files:
            od.write_bytes(rel, data)


def figure_names(report: PaperReport) -> list[str]:
    """Stems of the figures :func:`auvcli.report.figures.paper_figures` draws for ``report``."""
    return ["fig3", *(["fig4", "fig5"] if report.sim is not None else []),
            *(["chattering"] if len(report.chattering) else [])]


def simulation_backend(report: PaperReport) -> str | None:
    """The plant backend the report's runs used (``numba`` or ``numpy``; ``None`` without runs).

    As the study recorded it (:attr:`~auvcli.paper.study.PaperReport.backend`), else as it
    resolves here.
    """
    if report.sim is None:
        return None
    if getattr(report, "backend", None):
        return report.backend
    from auvcli.vehicle.plant import resolve_backend

    return resolve_backend("auto", len(report.runs))


def figure_files(report: PaperReport, names, formats: tuple[str, ...] = ("png",),
                 dpi: float | None = None) -> dict[str, list[tuple[str, bytes]]]:
    """Draw the report's figures ``names`` and return their files' bytes (nothing written).

    Parameters
    ----------
    report : PaperReport
    names : iterable of str
        Figure stems (see :func:`auvcli.report.figures.figures_of`).
    formats : tuple of str
        File formats.
    dpi : float, optional
        Raster resolution (default :data:`auvcli.report.figures.DPI`).

    Returns
    -------
    dict
        stem -> [(file name, bytes), ...] in the order of ``formats``.
    """
    from auvcli.report import figures as F
    from auvcli.report.save import figure_bytes

    out: dict[str, list[tuple[str, bytes]]] = {}
    for name, fig in F.paper_figures(report, tuple(names)).items():
        out[name] = [(f"{name}.{f}", figure_bytes(fig, f, dpi=F.DPI if dpi is None else dpi)) for f in formats]
        F.close(fig)
    return out


def _write_files(report, cfg, od, prov, figs, written, command, formats=("png",), dpi=None,
                 self_contained=False) -> None:
    def put(rel, fn, *a, **k):
        fn(rel, *a, **k)
        written.append(str(rel))

    logs: list[str] = []
    if report.sim is not None:
        from auvcli.logs.mcap_log import run_bytes
        from auvcli.logs.read import plot_records

        # the deterministic provenance: "config" (resolved, with file hashes) and "provenance"
        # (versions, git revision, seed, extra incl. the simulation backend)
        meta = {"config": prov.get("config"), "provenance": {k: v for k, v in prov.items() if k != "config"}}
        sim = cfg.section("simulation")
        vehicle = cfg.vehicle.load()  # once: each load reads and checks the vehicle file (~5 ms)
        fin = vehicle.fin_limit if sim.rudder_saturation else None  # plot's fin-limit lines
        speeds = [float(v) for v in report.design.speed]
        for i, (fig, s, sw) in enumerate(report.runs):
            rel = f"logs/{fig}_u{s:g}_{sw}.mcap"
            held = report.design.trim.inputs[speeds.index(float(s))]  # the 6-DOF runs hold these at trim
            records = plot_records(held=held, fin_limit=fin, vehicle=vehicle.name)
            # the bytes write_run writes (tested), written plainly like every file of the folder, which is
            # swapped in whole at the end: no temporary sibling and fsync per log
            od.write_bytes(rel, run_bytes(report.sim, i, metadata={**meta, **records}, epoch_ns=sim.epoch_ns))
            written.append(rel)
            logs.append(rel)
    if figs:
        _put_figures(od, figure_files(report, tuple(figs), formats, dpi))
    tabs = equation_tables(report.checks)
    put("checks.json", od.write_json, [c.record() for c in report.checks])
    put("findings.json", od.write_json, [f.record() for f in report.findings])
    put("tables/checks.csv", od.write_csv, to_frame(report.checks))
    for key, df in tabs.items():
        put(f"tables/{key}.csv", od.write_csv, df)
    if len(report.chattering):
        put("tables/chattering.csv", od.write_csv, report.chattering)
    if report.inputs:
        put("tables/inputs.csv", od.write_csv, inputs_frame(report.inputs))
    from auvcli.provenance import volatile_provenance
    from auvcli.report.html import render_index

    run = volatile_provenance(command)
    shown = {n: shown_figure(n, formats) for n in figs}
    files = sorted({*written, "index.html", "summary.json", od_marker()},
                   key=lambda n: (n.count("/"), n.startswith("."), n))
    put("index.html", od.write_text, render_index(
        report, cfg, prov, tabs, {n: v[0] for n, v in shown.items()}, logs, run=run, files=files,
        alternates={n: v[1] for n, v in shown.items()}, folder=od.tmp, self_contained=self_contained))
    s = report.summary()  # the file list goes before the chattering table (summary.json's key order)
    summary = {**{k: v for k, v in s.items() if k != "chattering"}, "files": sorted([*written, "summary.json"]),
               "chattering": s["chattering"]}
    put("summary.json", od.write_json, summary)


def od_marker() -> str:
    """Name of the marker file every finished output folder holds (linked from the page)."""
    from auvcli.report.layout import MARKER_NAME

    return MARKER_NAME


def write(report: PaperReport, cfg, out: str | Path, *, force: bool = False, command: str | None = None,
          figures: bool = True, formats: tuple[str, ...] | str = ("png",), dpi: float | None = None,
          self_contained: bool = False, option: str = "--out") -> list[str]:
    """Write the report folder (atomically) and return the relative paths written.

    Parameters
    ----------
    report : PaperReport
    cfg : Config
    out : path
        Output folder (replaced as a whole; see :class:`auvcli.output.folder.OutputDir`).
    force : bool
        Replace a folder auvcli did not write.
    command : str, optional
        Command line for the marker and provenance.
    figures : bool
        Render the figures (and show them in index.html).
    formats : tuple of str or str
        Figure formats (``png``, ``svg``, ``pdf`` or ``"png,svg"``); the page shows the PNG, else
        the SVG, and links the others.
    dpi : float, optional
        Resolution of the raster figures (default :data:`auvcli.report.figures.DPI`).
    self_contained : bool
        Inline the images in index.html as data URIs (one file that stands alone).
    option : str
        How ``out`` is named in error lines (``--out`` on the command line, ``out`` in the API).
    """
    from auvcli.report.save import parse_formats

    fmts = parse_formats(formats)
    from auvcli.output.folder import OutputDir

    t0 = time.perf_counter()
    written: list[str] = []
    with OutputDir(out, force=force, command=command or "reproduce-paper", option=option) as od:
        # provenance.json: deterministic (byte-identical for the same inputs and checkout);
        # date, host and command line go to the folder's marker file.
        prov = od.write_provenance(cfg, command=command, extra={
            "speeds_mps": [float(s) for s in report.reproduction.speeds],
            "simulation_backend": simulation_backend(report)})
        written.append("provenance.json")
        figs = {n: [f"{n}.{f}" for f in fmts] for n in figure_names(report)} if figures else {}
        written += [f for names in figs.values() for f in names]
        _write_files(report, cfg, od, prov, figs, written, command, fmts, dpi, self_contained)
        report.timings["write_s"] = time.perf_counter() - t0
    return sorted(written)
