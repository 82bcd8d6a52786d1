"""Figure of a design study: the Pareto scatter (matplotlib; returns a Figure, saving is the caller's)."""

from __future__ import annotations

import numpy as np
import pandas as pd
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure

from auvcli.report.names import LEGEND_FONTSIZE as LFS
from auvcli.report.names import count, label


def pareto_figure(table: pd.DataFrame, *, duration_s: float, with_mc: bool, title: str = "") -> Figure:
    """Settling time against rudder total variation, coloured by Monte Carlo success; the front ringed.

    Parameters
    ----------
    table : pandas.DataFrame
        The study table (columns ``settling_time_s``, ``rudder_total_variation_rad``,
        ``mc_success_rate``, ``feasible``, ``on_front``, ``point``).
    duration_s : float
        Length of the manoeuvre, s (points that did not settle are drawn at this time).
    with_mc : bool
        Colour by the Monte Carlo success rate (else one colour).
    title : str
        Figure title.

    Returns
    -------
    matplotlib.figure.Figure
    """
    fig = Figure(figsize=(9.5, 6.2), layout="constrained")
    FigureCanvasAgg(fig)
    ax = fig.subplots()
    ok = table[table["feasible"]]
    st = ok["settling_time_s"].to_numpy(float)
    tv = ok["rudder_total_variation_rad"].to_numpy(float)
    settled = np.isfinite(st) & np.isfinite(tv) & (tv > 0)
    c = ok["mc_success_rate"].to_numpy(float)
    kw = {"c": 100 * c[settled], "cmap": "viridis", "vmin": 0, "vmax": 100} if with_mc else {"color": "#2471a3"}
    sc = ax.scatter(st[settled], tv[settled], s=36, zorder=3, label="designed points (settled)", **kw)
    if with_mc and settled.any():
        fig.colorbar(sc, ax=ax, label="Monte Carlo success (%)")
    uns = ~np.isfinite(st) & np.isfinite(tv) & (tv > 0)
    if uns.any():
        ax.scatter(np.full(int(uns.sum()), duration_s), tv[uns], marker="x", color="#888", s=30, zorder=2,
                   label=f"not settled by the end ({int(uns.sum())}), drawn at {duration_s:g} s")
    front = ok[ok["on_front"].to_numpy(bool)]
    if len(front):
        ax.scatter(front["settling_time_s"], front["rudder_total_variation_rad"], s=140, facecolors="none",
                   edgecolors="#c0392b", linewidths=1.6, zorder=4, label=f"Pareto front ({len(front)})")
        for _, r in front.iterrows():
            ax.annotate(f"{int(r['point'])}", (r["settling_time_s"], r["rudder_total_variation_rad"]),
                        textcoords="offset points", xytext=(7, 5), fontsize=8, color="#c0392b")
    if settled.any() or uns.any():
        ax.set_yscale("log")
    ax.set_xlabel(label("settling_time", suffix=" after the last course change"))
    ax.set_ylabel(label("rudder_tv"))
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize=LFS, loc="best")
    n_bad = int((~table["feasible"]).sum())
    ax.set_title(title + (f" ({count(n_bad, 'infeasible point')} not shown)" if n_bad else ""), fontsize=11)
    return fig
