"""Report figures: every axis labelled with a unit, one name per quantity, fin-limit lines on rudder
axes, legends >= 8 pt, the chattering comparison not drawn as bars (issue 16).

The figures are fed small synthetic data (the figure functions only plot what they get).
"""

from __future__ import annotations

import math
import re
import types

import numpy as np
import pandas as pd
import pytest

from auvcli.report import figures as F
from auvcli.report import montecarlo_figures as MF
from auvcli.report import names as N
from auvcli.report import sweep_figures as SF

UNIT_AT_END = re.compile(r"[\(\[][^()\[\]]*[^\s()\[\]][^()\[\]]*[\)\]]\s*$")
#: a fin limit that is not the NPS AUV II's 20 deg, so a hard-coded limit would show (analytic: 0.3 rad)
FIN = 0.3
FIN_DEG = math.degrees(FIN)


def _axes_labels_ok(fig) -> list[str]:
    """Problems: axes whose x or y label is empty or lacks a unit in parentheses/brackets."""
    bad = []
    for k, ax in enumerate(fig.axes):
        labels = [("y", ax.get_ylabel())]
        if ax.xaxis.get_visible():  # a twinx axis hides its (shared) x axis
            labels.append(("x", ax.get_xlabel()))
        for which, lab in labels:
            if not lab.strip() or not UNIT_AT_END.search(lab):
                bad.append(f"axes {k} ({ax.get_title()!r}): {which}label {lab!r}")
    return bad


def _legend_sizes(fig) -> list[float]:
    legs = list(fig.legends) + [ax.get_legend() for ax in fig.axes if ax.get_legend() is not None]
    return [t.get_fontsize() for leg in legs for t in leg.get_texts()]


def _limit_lines(ax) -> list[float]:
    return sorted(float(ln.get_ydata()[0]) for ln in ax.get_lines() if ln.get_gid() == "fin-limit")


def _sim():
    n, b = 400, 2
    t = np.linspace(0.0, 100.0, n)
    psi = np.zeros((n, b, 12))
    psi[:, :, 11] = np.radians(30.0) * (1 - np.exp(-t / 20.0))[:, None]
    rud = np.stack([FIN * np.sign(np.sin(7 * t)), 0.1 * np.sin(0.1 * t)], axis=1)
    names = [f"x{i}" for i in range(11)] + ["psi"]
    tr = types.SimpleNamespace(t=t, state_names=names, heading_command=np.full((n, b), np.radians(30.0)),
                               state=psi, rudder_actual=rud)
    return types.SimpleNamespace(trace=tr)


def _chattering():
    return pd.DataFrame({"speed_mps": [0.75, 1.5], "tv_sign_rad": [800.0, 250.0], "tv_tanh_rad": [1.1, 0.2],
                         "reversals_sign": [1600, 2500], "reversals_tanh": [22, 20],
                         "energy_sign_rad2s": [6.5, 0.4], "energy_tanh_rad2s": [0.2, 0.045]})


def _sweep_df():
    u = np.array([0.5, 1.0, 1.5, 2.0])
    d = {"speed_mps": u, "feasible": [True, True, True, False]}
    for c in ("K_v", "K_r", "K_psi", "S_v", "S_r", "S_psi", "settling_time_s", "overshoot_deg",
              "saturation_fraction", "rudder_total_variation_rad", "control_energy", "heading_error_final_deg",
              "reaching_time_s", "reaching_time_bound_s"):
        d[c] = 1.0 + u
    d["switching_gain"], d["eta"] = 0.5 / u, 0.001 * u
    for m in ("numeric", "analytic"):
        for p in (2, 3):
            d[f"ol_pole{p}_re_{m}"] = -0.1 * p * u
        for c in ("A_vv", "A_vr", "A_rv", "A_rr"):
            d[f"{c}_{m}"] = -0.2 * u
        for c in ("b_v", "b_r"):
            d[f"{c}_{m}"] = 0.03 * u**2
    return pd.DataFrame(d)


def _schedule():
    t = np.linspace(0, 50, 101)
    runs = {name: {"psi_deg": 20 * (1 - np.exp(-t / 9)), "rudder_deg": 5 * np.exp(-t / 5), "u_mps": 0.75 + 0 * t,
                   "gain": 0.2 + 0 * t} for name in ("gain-scheduled", "fixed 0.75 m/s")}
    return t, np.full_like(t, 20.0), runs


def _mc():
    rng = np.random.default_rng(0)
    laws = ("sign", "tanh", "linear")
    keys = ("settling_time_s", "overshoot_deg", "rudder_total_variation_rad", "control_energy",
            "heading_error_final_deg")
    metrics = {law: {k: rng.uniform(0.1, 2.0, 30) for k in keys} for law in laws}
    success = {law: rng.uniform(size=30) > 0.1 for law in laws}
    return metrics, success, {"current_speed_mps": rng.uniform(0, 0.1, 30)}, laws


def _all_figures():
    sim = _sim()
    df = _sweep_df()
    metrics, success, factors, laws = _mc()
    return {
        "fig3": F.fig3_switching_functions(),
        "fig4": F.course_figure(sim, {"sign": 0, "tanh": 1}, 0.75, 4, {"sign": 30.0, "tanh": 35.0}, FIN),
        "chattering": F.chattering_figure(_chattering()),
        "gains": SF.gains_figure(df), "poles": SF.poles_figure(df), "model": SF.model_figure(df),
        "metrics": SF.metrics_figure(df), "schedule": SF.schedule_figure(*_schedule(), fin_limit=FIN),
        "histograms": MF.histograms(metrics, success, laws, "t"),
        "failures": MF.failure_map(factors, metrics, success, laws, 0.5),
    }


@pytest.fixture(scope="module")
def figs():
    return _all_figures()


def test_every_axis_is_labelled_with_a_unit(figs):
    """Issue 16: units on every axis (x and y of every panel, not only the zoom panel of Figs. 4-5)."""
    bad = {name: p for name, fig in figs.items() if (p := _axes_labels_ok(fig))}
    assert not bad, bad


def test_legends_are_at_least_8_pt(figs):
    """Issue 16: no 7-pt legends."""
    small = {name: min(s) for name, fig in figs.items() if (s := _legend_sizes(fig)) and min(s) < 8}
    assert not small, small


def test_rudder_axes_carry_the_fin_limit_from_the_parameters(figs):
    """analytic: +-degrees(fin_limit) on every rudder axis, from the value passed in (0.3 rad, not 20 deg)."""
    rudder_name = N.label("rudder")
    found = 0
    for name in ("fig4", "schedule"):
        for ax in figs[name].axes:
            if ax.get_ylabel() == rudder_name:
                found += 1
                assert _limit_lines(ax) == pytest.approx([-FIN_DEG, FIN_DEG]), (name, ax.get_title())
    assert found == 3, "fig4 has two rudder axes, the schedule figure one"


def test_one_name_per_quantity_across_figures(figs):
    """The heading and the commanded course have one name each in Figs. 4-5 and the schedule figure."""
    f4, sched = figs["fig4"], figs["schedule"]
    assert f4.axes[0].get_ylabel() == sched.axes[0].get_ylabel() == N.label("psi")
    for fig in (f4, sched):
        texts = [t.get_text() for t in fig.axes[0].get_legend().get_texts()]
        assert N.label("psi_d", with_unit=False) in texts, texts
    all_labels = [ax.get_ylabel() + " " + ax.get_xlabel() for fig in figs.values() for ax in fig.axes]
    assert not [lab for lab in all_labels if re.search(r"\bcourse \(deg\)|int delta|rad\^2|eta\)", lab)], all_labels


def test_chattering_is_a_dot_plot_on_log_axes_with_units(figs):
    """Issue 16: no bars on log axes (bar length means nothing there); reversals counted over the run."""
    fig = figs["chattering"]
    for ax in fig.axes:
        assert ax.get_yscale() == "log"
        assert not ax.containers and not any(type(p).__name__ == "Rectangle" for p in ax.patches)
    ylabels = [ax.get_ylabel() for ax in fig.axes]
    assert "count over the run" in ylabels[1]
    assert r"$\int \delta_r^2\,dt$" in ylabels[2], "control energy in mathtext, not ASCII"
    # regression: the ratio sign/tanh is written beside each pair (800/1.1 -> 727x)
    notes = [t.get_text() for t in fig.axes[0].texts]
    assert "727×" in notes, notes


def test_sigma_and_eta_units_are_consistent(figs):
    """sigma = S'x mixes m/s, rad/s and rad: labelled as mixed units; eta in sigma-units per s."""
    assert "mixed units" in figs["fig3"].axes[0].get_xlabel()
    twin = [ax for ax in figs["gains"].axes if not ax.xaxis.get_visible()]
    assert twin and twin[0].get_ylabel().endswith("(σ-units/s)"), [a.get_ylabel() for a in twin]


def test_monte_carlo_legend_is_outside_the_panels(figs):
    """The histogram legend is a figure legend (below the panels), not inside an axes over a bar."""
    fig = figs["histograms"]
    assert len(fig.legends) == 1 and all(ax.get_legend() is None for ax in fig.axes)


def test_figure_functions_do_not_use_pyplot():
    """Pure functions: building the figures registers nothing with pyplot (no global state to leak)."""
    import matplotlib.pyplot as plt

    before = list(plt.get_fignums())
    _all_figures()
    assert plt.get_fignums() == before


def test_sweep_reaching_bound_not_drawn_where_the_rudder_saturated():
    # issue 22 row 6: the bound assumes the unsaturated control; drawn only at speeds without saturation
    df = _sweep_df()
    df["saturation_fraction"] = [0.1, 0.0, 0.0, 0.0]
    fig = SF.metrics_figure(df)
    ax = fig.axes[0]
    bound = [ln for ln in ax.get_lines() if ln.get_label().startswith(N.label("reaching_bound", with_unit=False))]
    assert len(bound) == 1 and "where the rudder did not saturate" in bound[0].get_label(), \
        [ln.get_label() for ln in ax.get_lines()]
    y = np.asarray(bound[0].get_ydata(), float)
    # analytic: NaN at 0.5 m/s (saturated), the bound 1 + u elsewhere
    assert np.isnan(y[0]) and np.allclose(y[1:], 1.0 + np.array([1.0, 1.5, 2.0])), y


def test_close_releases_axes_and_raster():
    """``close`` lets a drawn figure's axes and Agg canvas (its raster buffer) go, without clearing
    each axes first; a figure drawn afterwards gives the same PNG bytes as before it (regression:
    the bytes of an equal figure)."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg

    from auvcli.report.save import figure_bytes

    def draw():
        fig = F._figure(4.0, 3.0)
        ax = fig.subplots()
        ax.plot([0.0, 1.0, 2.0], [1.0, 0.5, 2.0])
        ax.set_xlabel("time $t$ (s)")
        return fig

    first = draw()
    png = figure_bytes(first, "png", dpi=60)
    F.close(first)
    assert first.axes == []  # analytic: every axes removed
    assert not isinstance(first.canvas, FigureCanvasAgg)  # analytic: the Agg canvas and its renderer dropped
    assert figure_bytes(draw(), "png", dpi=60) == png  # regression: closing one figure changes no other


def test_montecarlo_histograms_say_what_they_leave_out():
    """trial #12 (a 2 s manoeuvre: no run settles; some rudders never move): the legend gives each law's success
    rate only (no "0 finite" read off the settling panel), an empty panel is not drawn as a flat line but says
    so, each panel names its runs without a finite value, and a 0 drawn at the log floor is noted on the axis."""
    n = 10
    laws = ("sign", "tanh", "linear")
    tv = np.linspace(0.0, 1.0, n)  # analytic: the first run's rudder total variation is exactly 0
    metrics = {law: {"settling_time_s": np.full(n, np.nan), "overshoot_deg": np.full(n, 0.5),
                     "rudder_total_variation_rad": tv, "control_energy": np.full(n, 0.2)} for law in laws}
    metrics["tanh"]["control_energy"] = np.r_[np.inf, np.full(n - 1, 0.2)]
    success = {law: np.zeros(n, bool) for law in laws}
    fig = MF.histograms(metrics, success, laws, "t")
    settle, _, rtv, energy = fig.axes
    assert [t.get_text() for t in fig.legends[0].get_texts()] == [
        "SMC sign (0 % success)", "SMC tanh (0 % success)", "linear -Kx + integrator (0 % success)"]
    assert not settle.patches and not settle.lines, "nothing drawn on the empty panel"
    assert "nothing to show" in " ".join(t.get_text() for t in settle.texts)
    assert settle.get_title(loc="left") == "not shown (no finite value): sign 10 of 10, tanh 10 of 10, linear 10 of 10"
    assert energy.get_title(loc="left") == "not shown (no finite value): tanh 1 of 10"
    assert rtv.get_title(loc="left") == ""
    assert "values below $10^{-6}$ (e.g. 0) shown there" in rtv.get_xlabel()
    assert "below" not in energy.get_xlabel()  # no value at the floor: no note


def _layout_problems(fig) -> list[str]:
    """What of a drawn figure leaves it (1 px slack) or covers another axes: each axes with everything it draws
    (tick labels, labels, title, legend, annotations: its tight bbox), the figure's legends and suptitle."""
    fig.canvas.draw()
    r = fig.canvas.get_renderer()
    inside = fig.bbox.padded(1.0)
    parts = [(f"axes {ax.get_ylabel()!r}", ax, ax.get_tightbbox(r)) for ax in fig.axes]
    extra = list(fig.legends) + ([fig._suptitle] if fig._suptitle is not None else [])
    parts += [(type(a).__name__, None, a.get_window_extent(r)) for a in extra]
    bad = []
    for what, owner, bb in parts:
        if not (inside.contains(bb.x0, bb.y0) and inside.contains(bb.x1, bb.y1)):
            bad.append(f"{what} leaves the figure ({bb.bounds})")
        bad += [f"{what} covers axes {ax.get_ylabel()!r}" for ax in fig.axes
                if ax is not owner and bb.overlaps(ax.bbox)]
    return bad


@pytest.mark.parametrize("name", ["fig3", "fig4", "chattering"])
def test_paper_figures_fixed_layout_keeps_texts_inside_and_off_other_axes(figs, name):
    """Regression (the fixed layout of :func:`auvcli.report.figures.place`): drawn, every label, tick label,
    title and legend text of a paper figure lies inside the figure and off the other axes; with the axes of
    Fig. 3 moved to the left edge the y label leaves the figure (the check can fail)."""
    assert _layout_problems(figs[name]) == []
    moved = F.place(F.fig3_switching_functions(), (0.05, 0.48, 6.3, 3.07))
    assert any("leaves the figure" in p for p in _layout_problems(moved))


@pytest.mark.parametrize("name", ["histograms", "failures"])
def test_montecarlo_figures_vehicle_title_clears_the_legend(name):
    """Regression (new-user finding): the vehicle's suptitle that the report adds (``name_vehicle``) covered the
    failure map's legend above the panels; drawn, the title overlaps no legend and nothing covers an axes."""
    from auvcli.report.save import name_vehicle

    metrics, success, factors, laws = _mc()
    fig = (MF.histograms(metrics, success, laws, "t") if name == "histograms"
           else MF.failure_map(factors, metrics, success, laws, 0.5))
    name_vehicle(fig, "NPS AUV II")
    assert [p for p in _layout_problems(fig) if "covers" in p] == []
    r = fig.canvas.get_renderer()
    title = fig._suptitle.get_window_extent(r)
    assert not any(title.overlaps(leg.get_window_extent(r)) for leg in fig.legends)
