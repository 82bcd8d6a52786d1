"""One page comparing the vehicles of one command (``follow`` / ``sweep`` with several vehicles): OUT/index.html.

Each vehicle's complete report is its own sub-folder ``OUT/<vehicle>/`` (the single-vehicle command's,
unchanged); this page puts them side by side: the table the command prints (the same rows,
:func:`rows`), figures with every vehicle, and a link to each vehicle's report. Written once for
both commands (:func:`write`); the command opens the :class:`~auvcli.output.folder.OutputDir` of ``OUT``
and writes the vehicles' folders inside it first, so ``OUT`` appears complete or not at all.

Folder layout (beside the vehicles' folders)::

    index.html          this page
    side_by_side.csv    the table (one row per vehicle and law for follow, per vehicle for sweep)
    tracks.*, errors.*  follow: every vehicle's plan view and track errors, one column per vehicle
    feasible.*          sweep: every vehicle's feasible speeds on one speed axis, settling times
"""

from __future__ import annotations

import dataclasses
from collections.abc import Sequence
from typing import Any

import pandas as pd

from auvcli.report import layout as L
from auvcli.report import vehicles_figures as VF
from auvcli.report.layout import escape as _e
from auvcli.report.names import law_title
from auvcli.report.save import save_figure, shown_and_alternates


@dataclasses.dataclass(frozen=True)
class Vehicle:
    """One vehicle of the page: its registered model, the sub-folder of its report and its result.

    Attributes
    ----------
    model : str
        Registered model name (``auvcli vehicles``).
    folder : str
        Sub-folder of its own report (relative to the page).
    result : FollowResult or SweepResult
    config : str
        The config it flew (shown), or empty.
    name : str
        The vehicle as shown on the page: its file's ``[source] name`` (its folder where two vehicles share
        one); empty: the model's title.
    """

    model: str
    folder: str
    result: Any
    config: str = ""
    name: str = ""

    @property
    def title(self) -> str:
        """The vehicle as shown: :attr:`name`, else the model's title (``REMUS 100``), else its name."""
        from auvcli.vehicle.models import MODELS

        return self.name or (MODELS[self.model].title if self.model in MODELS else self.model)


#: The columns of each command's table: (row key, short header (stdout), header (page), format).
COLUMNS: dict[str, tuple[tuple[str, str, str, str], ...]] = {
    "follow": (("finished", "finished", "finished", ""), ("finish_time_s", "finish s", "time to finish (s)", ".1f"),
               ("cross_track_rms_m", "y_e RMS m", "cross-track RMS (m)", ".3g"),
               ("vertical_track_rms_m", "z_e RMS m", "vertical RMS (m)", ".3g"),
               ("rudder_total_variation_rad", "rudder TV", "rudder TV (rad)", ".3g"),
               ("stern_plane_total_variation_rad", "stern TV", "stern-plane TV (rad)", ".3g")),
    "sweep": (("feasible_min_mps", "from m/s", "feasible from (m/s)", ".2f"),
              ("feasible_max_mps", "to m/s", "feasible to (m/s)", ".2f"),
              ("feasible", "feasible", "feasible speeds", "d"), ("speeds", "of speeds", "of speeds", "d")),
}


def feasible_range(result) -> dict:
    """The feasible speeds of a sweep: ``{"feasible_min_mps", "feasible_max_mps", "feasible", "speeds"}``
    (the extremes of the feasible grid speeds; None when none is feasible).

    Parameters
    ----------
    result : SweepResult
    """
    ok = result.speed[result.feasible]
    return {"feasible_min_mps": float(ok.min()) if len(ok) else None,
            "feasible_max_mps": float(ok.max()) if len(ok) else None,
            "feasible": int(result.feasible.sum()), "speeds": len(result)}


def rows(kind: str, vehicles: Sequence[Vehicle]) -> list[dict]:
    """The side-by-side rows (stdout, ``--json`` ``side_by_side``, the page, ``side_by_side.csv``).

    Parameters
    ----------
    kind : {"follow", "sweep"}
    vehicles : sequence of Vehicle

    Returns
    -------
    list of dict
        ``follow``: one per vehicle and law (``vehicle``, ``law``, ``finished`` "k/n", the means over the
        law's runs); ``sweep``: one per vehicle (``vehicle``, :func:`feasible_range`).
    """
    if kind == "sweep":
        return [{"vehicle": v.title, **feasible_range(v.result)} for v in vehicles]
    out = []
    for v in vehicles:
        for law, r in v.result.law_summary().iterrows():
            out.append({"vehicle": v.title, "law": law, "finished": f"{int(r.finished)}/{int(r.runs)}",
                        **{k: r.get(f"{k}_mean") for k, *_ in COLUMNS["follow"][1:]}})
    return out


def _cell(value, fmt: str) -> str:
    if not fmt:
        return f"<td class='num'>{_e(value)}</td>"
    fmt = ".0f" if fmt == "d" else fmt  # L.num formats a float
    return f"<td class='num'>{L.num(value, fmt, inf='&ndash;') if value is not None else '&ndash;'}</td>"


def _table(kind: str, vehicles: Sequence[Vehicle], table: Sequence[dict]) -> str:
    """The rows as an HTML table, the first row of each vehicle linking its report."""
    cols = COLUMNS[kind]
    head = "<th class='l'>vehicle</th>" + ("<th class='l'>law</th>" if kind == "follow" else "") + "".join(
        f"<th>{_e(h)}</th>" for _, _, h, _ in cols) + "<th class='l'>its report</th>"
    folder = {v.title: v.folder for v in vehicles}
    body, seen = [], set()
    for r in table:
        first = r["vehicle"] not in seen
        seen.add(r["vehicle"])
        link = f"<a href='{_e(folder[r['vehicle']])}/index.html'>{_e(folder[r['vehicle']])}/</a>" if first else ""
        body.append(f"<tr><td class='l'>{_e(r['vehicle']) if first else ''}</td>"
                    + (f"<td class='l'>{_e(law_title(r['law']))}</td>" if kind == "follow" else "")
                    + "".join(_cell(r.get(k), f) for k, _, _, f in cols) + f"<td class='l'>{link}</td></tr>")
    return f"<div class='tablewrap'><table><thead><tr>{head}</tr></thead><tbody>{''.join(body)}</tbody></table></div>"


#: Per command: the page title, the report key of the header, the intro, the figures (stem, drawer, caption).
_KINDS = {
    "follow": ("Path following", "mission",
               "Each vehicle flew the mission as alone, on its config named below (its own trim, designs, laws and "
               "time base); the table gives "
               "the mean over each law's runs, its report every run, figure and log.",
               (("tracks", VF.tracks, "Plan view of every vehicle's runs (first mission, every law)"),
                ("errors", VF.errors, "Cross-track and vertical-track error of every vehicle (first mission; "
                                      "each vehicle on its own time base, up to its finish)"))),
    "sweep": ("Speed sweep", "sweep",
              "Each vehicle swept as alone, on its config named below (its design, manoeuvre and [sweep] speeds, "
              "unless --speeds); a speed is feasible when the vehicle trims, the design exists and the manoeuvre "
              "meets the config's [sweep] criteria (the reasons: the vehicle's sweep.csv).",
              (("feasible", VF.feasible, "Feasible speeds of every vehicle, and the settling time at each"),)),
}


def render(kind: str, vehicles: Sequence[Vehicle], table: Sequence[dict], images: dict, alternates: dict, *,
           files: Sequence[str] = (), folder=None, self_contained: bool = False) -> str:
    """The page (every number from ``table``, i.e. from the results).

    Parameters
    ----------
    kind : {"follow", "sweep"}
    vehicles : sequence of Vehicle
    table : sequence of dict
        :func:`rows`.
    images, alternates : dict
        Figure stem -> file shown / the other formats.
    files : sequence of str
        Files of the page's folder (its files section).
    folder : path, optional
        Folder holding the images now (for ``self_contained``).
    self_contained : bool
        Inline the images as data URIs.
    """
    title, key, intro, figures = _KINDS[kind]
    names = " and ".join(v.title for v in vehicles)
    configs = "".join(f"<li>{_e(v.title)}: <a href='{_e(v.folder)}/index.html'>{_e(v.folder)}/index.html</a>"
                      + (f" (config {_e(v.config)})" if v.config else "") + "</li>" for v in vehicles)
    body = (f"<h1>{_e(title)}: {_e(names)} side by side</h1><p class='sub'>{_e(intro)}</p>"
            f"<ul>{configs}</ul>{_table(kind, vehicles, table)}<h2>Figures</h2>"
            + "".join(L.figure(images[stem], cap, alternates=alternates.get(stem, ())) for stem, _, cap in figures))
    return L.page(f"{title}: {names}", body, key, files, folder=folder, self_contained=self_contained,
                  descriptions={"side_by_side.csv": "the table of this page"})


def write(od, kind: str, vehicles: Sequence[Vehicle], *, formats: Sequence[str] = ("png",), dpi: float = 100,
          self_contained: bool = False) -> list[dict]:
    """Write the page, its figures and ``side_by_side.csv`` into the open output folder ``od`` (after the
    vehicles' folders, which are already in it).

    Parameters
    ----------
    od : OutputDir
    kind : {"follow", "sweep"}
    vehicles : sequence of Vehicle
    formats : sequence of str
        Figure formats.
    dpi : float
        Raster resolution.
    self_contained : bool
        Inline the images in index.html.

    Returns
    -------
    list of dict
        :func:`rows`.
    """
    table = rows(kind, vehicles)
    od.write_csv("side_by_side.csv", pd.DataFrame(table))
    images, alternates = {}, {}
    for stem, draw, _ in _KINDS[kind][3]:
        images[stem], alternates[stem] = shown_and_alternates(save_figure(draw(vehicles), od, stem, formats=formats,
                                                                          dpi=dpi))
    own = [f for f in L.folder_files(od.tmp) if "/" not in f]  # this page's files; the vehicles' are theirs
    files = own + [f"{v.folder}/index.html" for v in vehicles]
    od.write_text("index.html", render(kind, vehicles, table, images, alternates, files=files, folder=od.tmp,
                                       self_contained=self_contained))
    return table
