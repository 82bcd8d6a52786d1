"""The path-following and coupled-autopilot figures hide nothing (issue 22 rows 8 and 9): legends outside
the data, the fin limits inside the axes, axes that fit the data, batches on a labelled categorical axis."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from auvcli.mission.run import run_follow
from auvcli.mission.spec import AutopilotSpec, CurrentSpec, GaussMarkovSpec, GuidanceSpec, MissionSpec
from auvcli.report import mission_figures as F
from auvcli.report.mission_report import shown_runs

FIN_DEG = 20.0


@pytest.fixture(scope="module")
def batch(params):
    """Two guidance laws x two current seeds on a short two-leg mission (dt 0.2 s), both laws."""
    cur = CurrentSpec("gauss-markov", GaussMarkovSpec(0.1, noise=0.002, lower=0.05, upper=0.2),
                      GaussMarkovSpec(math.radians(45.0)), GaussMarkovSpec(0.0))
    base = MissionSpec(waypoints=((0.0, 0.0, 5.0), (60.0, 0.0, 5.0), (60.0, 60.0, 8.0)), acceptance_radius=8.0,
                       speed=1.5, duration_limit=80.0, guidance=GuidanceSpec("alos", 20.0, 20.0, 1e-3, 1e-3),
                       transient=10.0, current=cur, autopilot=AutopilotSpec(dt=0.2, record_every=2.0))
    ms = [dataclasses.replace(base, guidance=dataclasses.replace(base.guidance, kind=k),
                              current=dataclasses.replace(cur, seed=s)) for s in (0, 1) for k in ("alos", "los")]
    return run_follow(params, ms)


def _inside(ax) -> bool:
    return ax.get_legend() is not None


def test_time_series_legends_are_outside_the_axes(batch):
    runs = shown_runs(batch)
    for name, fig in (("track", F.track(batch, runs)), ("errors", F.errors(batch, runs)),
                      ("actuators", F.actuators(batch, runs, math.radians(FIN_DEG))),
                      ("current", F.current(batch, runs)), ("batch", F.batch_metrics(batch))):
        assert not [ax for ax in fig.axes if _inside(ax)], f"{name}: a legend inside an axes covers data"
        assert len(fig.legends) == 1, name
        labels = [t.get_text() for t in fig.legends[0].get_texts()]
        assert len(labels) == len(set(labels)), (name, labels)


def test_fin_limits_are_inside_the_actuator_axes_and_the_propeller_panel_is_short(batch):
    fig = F.actuators(batch, shown_runs(batch), math.radians(FIN_DEG))
    rudder, stern, prop = fig.axes[:3]
    for ax in (rudder, stern):
        lo, hi = ax.get_ylim()
        # analytic: limit_lines pads the limits by 12 % of the limit, so +-20 deg is never on a spine
        assert hi >= FIN_DEG * 1.1 and lo <= -FIN_DEG * 1.1, (lo, hi)
    h = [ax.get_position().height for ax in (rudder, stern, prop)]
    assert h[2] < 0.5 * h[0], h  # the propeller (held at trim here) is not a third of the figure
    assert any("constant" in t.get_text() and "rpm" in t.get_text() for t in prop.texts)


def test_batch_axis_is_categorical_and_labelled_by_guidance_and_seed(batch):
    fig = F.batch_metrics(batch)
    for ax in fig.axes[:2]:
        ticks = [t.get_text() for t in ax.get_xticklabels()]
        assert ticks == ["ALOS\nseed 0", "LOS\nseed 0", "ALOS\nseed 1", "LOS\nseed 1"], ticks
        assert list(ax.get_xticks()) == [0, 1, 2, 3]
        # points, not a line through the missions
        assert all(line.get_linestyle() == "None" for line in ax.get_lines()), [ln.get_linestyle()
                                                                                for ln in ax.get_lines()]


def _batch_of(batch, n_seeds: int):
    """A batch of ``n_seeds`` x the fixture's two guidance laws with made-up metrics: what
    :func:`F.batch_metrics` reads, without flying 2 x 64 runs."""
    from types import SimpleNamespace

    ms = tuple(dataclasses.replace(batch.missions[k], current=dataclasses.replace(batch.missions[k].current, seed=s))
               for s in range(n_seeds) for k in (0, 1))
    nm, rng = len(ms), np.random.default_rng(0)
    law = tuple(la for la in batch.laws for _ in range(nm))
    met = SimpleNamespace(cross_track_rms=rng.uniform(0.5, 3.0, len(law)), finish_time=rng.uniform(100, 200, len(law)))

    class Fake(SimpleNamespace):
        def __len__(self):
            return len(self.law)

    return Fake(missions=ms, laws=batch.laws, law=law, mission_index=np.tile(np.arange(nm), len(batch.laws)),
                metrics=met)


@pytest.mark.parametrize("n_seeds", [1, 8, 32])  # 2, 16 and 64 missions (64: the most of one follow call)
def test_batch_axis_labels_do_not_overlap_and_name_every_mission(batch, n_seeds):
    fig = F.batch_metrics(_batch_of(batch, n_seeds))
    fig.canvas.draw()
    ax = fig.axes[1]  # the lower / right panel always carries the labels
    labels = [t for t in ax.get_xticklabels() if t.get_visible() and t.get_text()]
    # analytic: 2 guidance laws x n_seeds seeds, every mission labelled
    assert len(labels) == 2 * n_seeds, [t.get_text() for t in labels]
    assert {t.get_text().replace("\n", ", ") for t in labels} == {
        f"{k}, seed {s}" for s in range(n_seeds) for k in ("ALOS", "LOS")}
    boxes = [t.get_window_extent() for t in labels]
    hit = [(labels[i].get_text(), labels[i + 1].get_text()) for i in range(len(boxes) - 1)
           if boxes[i].x1 > boxes[i + 1].x0 + 0.5]
    assert not hit, f"{len(hit)} overlapping label pairs, e.g. {hit[:2]}"
    fig_box = fig.bbox
    assert all(b.x0 >= fig_box.x0 and b.x1 <= fig_box.x1 and b.y0 >= fig_box.y0 for b in boxes)


def test_mission_page_says_which_missions_are_drawn_and_logged(batch):
    from auvcli.output.serialize import json_safe
    from auvcli.report.mission_report import render

    rec = json_safe(batch.summary())
    images = {k: f"{k}.png" for k in ("track", "errors", "actuators", "current", "batch")}
    page = render(batch, rec, {}, images, ["smc.mcap", "pid.mcap"], "tiny.toml")
    # analytic: 4 missions, the figures draw the first two, the logs hold the first
    drawn = "; drawn: 2 of the 4 missions (ALOS, seed 0; LOS, seed 0), every mission in the tables and batch.png"
    assert page.count("<figcaption>") == 5 and page.count(drawn + "</figcaption>") == 4, page
    assert "smc.mcap, pid.mcap: mission ALOS, seed 0 (the first of the 4 missions; the others are not logged)" \
        in page


# ------------------------------------------------------------------ coupled autopilot


@pytest.fixture(scope="module")
def ap_study(params):
    from auvcli.autopilot.study import ManoeuvreSpec, design_autopilot, run_study
    from auvcli.config.scenario import load_config
    from auvcli.config.sections.design import design_spec
    from auvcli.config.sections.dive import dive_design_spec

    cfg = load_config(None)
    des = design_autopilot(params, [1.5], design_spec(cfg), lambda u: dive_design_spec(cfg, u))
    spec = ManoeuvreSpec(speeds=(1.5,), switching=("sign", "tanh"), duration=120.0,
                         current_ned=(0.0, 0.1, 0.0), study_currents=((0.0, 0.0, 0.02),))
    return run_study(params, des, spec)


def test_autopilot_legends_are_outside_the_axes(ap_study):
    from auvcli.report import autopilot as R

    for key in R.figure_plan(ap_study):
        fig = R._draw(key, ap_study, None)
        inside = [ax for ax in fig.axes if ax.get_legend() is not None
                  and ax.get_legend().get_bbox_to_anchor().x0 < ax.get_window_extent().x1]
        assert not inside, f"{key}: a legend inside an axes covers data"


def test_autopilot_current_figure_is_not_clipped_and_names_the_base_current(ap_study):
    from auvcli.report import autopilot as R

    fig = R.current_figure(ap_study, "tanh")
    depth_ax, head_ax = fig.axes[:2]
    for ax in (depth_ax, head_ax):
        lo, hi = ax.get_ylim()
        for line in ax.get_lines():
            y = np.asarray(line.get_ydata(), float)
            assert lo <= np.nanmin(y) and np.nanmax(y) <= hi, (ax.get_ylabel(), np.nanmin(y), np.nanmax(y), lo, hi)
    labels = [t.get_text() for t in fig.legends[0].get_texts()]
    # analytic: the base run flew in the [autopilot] current 0.1 m/s east: not "still water"
    assert not [t for t in labels if "still water" in t or "no current" in t], labels
    assert any("current [0.0, 0.1, 0.0] m/s" in t for t in labels), labels
