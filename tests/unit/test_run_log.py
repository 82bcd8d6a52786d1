"""The reader of auvcli run logs (auvcli/logs/read.py) and the per-run table and figures drawn from it."""

from __future__ import annotations

import io

import numpy as np
import pandas as pd
import pytest
from _yaw import fly, yaw_runs

from auvcli.control import smc
from auvcli.errors import UsageError
from auvcli.logs.foxglove import foxglove_topics, write_topics
from auvcli.logs.mcap_log import json_topic, run_bytes, write_run
from auvcli.logs.read import read_log
from auvcli.output.folder import OutputDir
from auvcli.paper.published import paper_design_spec
from auvcli.report import run_figures as RF
from auvcli.report.mission_report import CONTROL, REFERENCE
from auvcli.simulate import CourseProfile
from auvcli.vehicle.dynamics import STATE_NAMES

#: The table's column names of a simulate log of the 6-DOF plant (units in the names, README "Per-run plots").
SIM_COLUMNS = ["t_s", "u_mps", "v_mps", "w_mps", "p_radps", "q_radps", "r_radps", "x_m", "y_m", "z_m", "phi_rad",
               "theta_rad", "psi_rad", "rudder_command_rad", "rudder_actual_rad", "sigma", "sat",
               "heading_error_rad", "heading_command_rad"]


@pytest.fixture(scope="module")
def result(params, model, trim_paper, yaw_numeric):
    law = smc.design(yaw_numeric, paper_design_spec())
    b = yaw_runs(params, trim_paper, law, ["tanh", "sign"], course=CourseProfile.from_degrees([(1.0, 20.0)]))
    return fly(b, duration=6.0, dt=0.05, trace=True, model=model)


def test_simulate_log_table_is_the_recorded_series(result, tmp_path):
    """analytic: the log holds shortest round-trip floats, so every column equals the trace bit for bit; times are
    the integer-ns log times minus the first (k * 0.05 s to the nearest ns)."""
    held = {"stern_plane_actual": 0.01, "propeller_actual": 62.5}
    p = write_run(tmp_path / "run.mcap", result, 0, {"held_inputs": held})
    log = read_log(p)
    tr = result.trace
    assert log.kind == "simulate" and log.state_names == tuple(STATE_NAMES) and log.waypoints is None
    df = log.table()
    assert list(df.columns) == [*SIM_COLUMNS, "stern_plane_actual_rad", "propeller_actual_radps"]
    assert np.array_equal(df[[f"{n}_{log.unit(n)}" for n in STATE_NAMES]].to_numpy(), tr.state[:, 0, :])
    for name, series in [("rudder_command_rad", tr.rudder_command), ("rudder_actual_rad", tr.rudder_actual),
                         ("sigma", tr.sigma), ("sat", tr.switching), ("heading_error_rad", tr.heading_error),
                         ("heading_command_rad", tr.heading_command)]:
        assert np.array_equal(df[name].to_numpy(), series[:, 0]), name
    assert np.array_equal(df["t_s"].to_numpy(), np.rint(tr.t * 1e9) / 1e9)
    # analytic: the held inputs are the metadata's constants on every sample
    assert (df["stern_plane_actual_rad"] == 0.01).all() and (df["propeller_actual_radps"] == 62.5).all()
    # the same run from its bytes (simulate --plot without --out) reads the same
    again = read_log(run_bytes(result, 0, {"held_inputs": held}))
    assert again.table().equals(df)


def test_csv_columns_and_values_equal_the_log(result, tmp_path):
    """analytic: run.csv is written with Python's shortest round-trip floats: read back, it equals the log's table."""
    log = read_log(write_run(tmp_path / "run.mcap", result, 0))
    with OutputDir(tmp_path / "out", command="test") as od:
        names = RF.write_run_plots(od, log, "run", formats=("png",), dpi=40)
    assert names == ["run.csv", *(f"{s}.png" for s in RF.STEMS)]
    back = pd.read_csv(tmp_path / "out" / "run.csv")
    assert list(back.columns) == SIM_COLUMNS
    assert np.array_equal(back.to_numpy(), log.table().to_numpy())


def _mission_log(path, n: int = 50):
    """A mission-shaped log written as `follow` writes one (its topics, schemas and /mission/path), synthetic data."""
    rng = np.random.default_rng(0)
    t = np.arange(n) * 0.5
    state = rng.normal(size=(n, 12))
    ctl, ref = rng.normal(size=(n, len(CONTROL))), rng.normal(size=(n, len(REFERENCE)))
    wp = np.array([[0.0, 0.0, 5.0], [100.0, 0.0, 5.0], [100.0, 80.0, 15.0]])
    topics = [json_topic("/state", "auvcli.State", STATE_NAMES, state, t),
              json_topic("/control", "auvcli.MissionControl", CONTROL, ctl, t),
              json_topic("/reference", "auvcli.MissionReference", REFERENCE, ref, t),
              *foxglove_topics(t, state, wp, 0)]
    write_topics(path, topics, metadata={"metrics": {"law": "pid"}, "design": {"pitch": {}}})
    return state, ctl, ref, wp


def test_mission_log_reads_every_topic_and_the_waypoints(tmp_path):
    """analytic: the synthetic series come back exactly; PID's depth-channel error is theta - theta_d (rad)."""
    state, ctl, ref, wp = _mission_log(tmp_path / "pid.mcap")
    log = read_log(tmp_path / "pid.mcap")
    assert log.kind == "mission"
    assert np.array_equal(log.waypoints, wp)
    for names, values in ((STATE_NAMES, state), (CONTROL, ctl), (REFERENCE, ref)):
        for j, n in enumerate(names):
            assert np.array_equal(log.fields[n], values[:, j]), n
    cols = list(log.table().columns)
    assert "depth_error_rad" in cols and "propeller_actual_radps" in cols and "leg" in cols
    assert [s for s, _ in RF.figure_set(log)] == list(RF.STEMS)


def test_linear_plant_log_has_no_positions_figure(params, model, trim_paper, yaw_numeric, tmp_path):
    """The linear yaw model logs v, r, psi only: no plan view, and the other panels show what it has."""
    law = smc.design(yaw_numeric, paper_design_spec())
    b = yaw_runs(params, trim_paper, law, ["sign", "tanh"], course=CourseProfile.from_degrees([(1.0, 20.0)]))
    res = fly(b, duration=2.0, dt=0.05, trace=True, model=model, plant="linear")
    log = read_log(write_run(tmp_path / "lin.mcap", res, 0))
    assert list(log.table().columns)[:4] == ["t_s", "v_mps", "r_radps", "psi_rad"]
    assert [s for s, _ in RF.figure_set(log)] == ["attitude", "velocities", "actuators", "references"]


def test_heading_command_drawn_on_the_state_branch():
    """analytic: psi + wrap(psi_d - psi) equals psi_d modulo 2 pi and lies within pi of psi."""
    psi = np.array([0.0, 3.0, 6.5, -7.0])
    cmd = np.array([0.1, -3.1, 0.2, 3.0])
    drawn = RF._heading_on_state_branch(psi, cmd)
    assert np.allclose(np.angle(np.exp(1j * (drawn - cmd))), 0.0, atol=1e-12)
    assert np.all(np.abs(drawn - psi) <= np.pi)


@pytest.mark.parametrize("content, needle", [
    (None, "no such file"),
    (b"t_s,u_mps\n0,1\n", "not an MCAP file"),
    ("truncated", "damaged"),
    ("foreign", "not an auvcli run log"),
])
def test_bad_logs_are_one_usage_error_naming_the_file(result, tmp_path, content, needle):
    p = tmp_path / "bad.mcap"
    if content == "truncated":
        data = run_bytes(result, 0)
        p.write_bytes(data[: len(data) // 2])
    elif content == "foreign":
        from mcap.writer import Writer

        with open(p, "wb") as fh:
            w = Writer(fh)
            w.start()
            ch = w.register_channel("/foo", "json", w.register_schema("x", "jsonschema", b"{}"))
            w.add_message(ch, 1, b'{"a": 1}', 1)
            w.finish()
    elif content is not None:
        p.write_bytes(content)
    with pytest.raises(UsageError) as exc:
        read_log(p)
    msg = str(exc.value)
    assert "bad.mcap" in msg and needle in msg and "\n" not in msg, msg


def test_a_folder_is_refused(tmp_path):
    with pytest.raises(UsageError, match="is a folder"):
        read_log(tmp_path)


def test_show_without_display_says_so_in_one_line(result, monkeypatch):
    monkeypatch.setattr("sys.platform", "linux")
    monkeypatch.delenv("DISPLAY", raising=False)
    monkeypatch.delenv("WAYLAND_DISPLAY", raising=False)
    reason = RF.show_figures(read_log(run_bytes(result, 0)))
    assert reason is not None and "no display" in reason and "\n" not in reason


def test_decoded_topics_one_array_decode_equals_per_message_json(result):
    """regression: decoding a topic's messages as one JSON array gives what one json.loads per message gives."""
    import json

    from mcap.reader import make_reader

    from auvcli.logs.read import decoded_topics

    data = run_bytes(result, 0)
    msgs, _, _ = decoded_topics(data, ["/control"])
    per = [json.loads(m.data) for _, _, m in make_reader(io.BytesIO(data)).iter_messages(topics=["/control"])]
    assert msgs["/control"][1] == per


def test_track_animation_gif_has_the_frames(result, tmp_path, monkeypatch):
    """analytic: FRAMES evenly spaced samples (fewer when the run has fewer) give that many GIF frames."""
    from PIL import Image

    from auvcli.report import run_animation as RA

    monkeypatch.setattr(RA, "FRAMES", 4)
    log = read_log(run_bytes(result, 0))
    with OutputDir(tmp_path / "out", command="test") as od:
        name = RA.write_animation(od, log, "track3d", RA.check_animation("GIF"), dpi=30)
    with Image.open(tmp_path / "out" / name) as im:
        assert name == "track3d.gif" and im.n_frames == 4


def test_animation_bad_format_and_linear_log(params, model, trim_paper, yaw_numeric):
    from auvcli.report import run_animation as RA

    with pytest.raises(UsageError, match="--animation: format 'avi' not allowed: must be one of gif, mp4"):
        RA.check_animation("avi")
    law = smc.design(yaw_numeric, paper_design_spec())
    b = yaw_runs(params, trim_paper, law, ["sign", "tanh"], course=CourseProfile.from_degrees([(1.0, 20.0)]))
    lin = read_log(run_bytes(fly(b, duration=1.0, dt=0.05, trace=True, model=model, plant="linear"), 0))
    with pytest.raises(UsageError, match="no positions"):
        RA.track_animation(lin)


def test_show_with_a_display_but_no_interactive_backend_says_so(result, monkeypatch):
    import matplotlib.pyplot as plt

    monkeypatch.setenv("DISPLAY", ":99")
    monkeypatch.setattr(plt, "get_backend", lambda: "agg")
    reason = RF.show_figures(read_log(run_bytes(result, 0)))
    assert reason is not None and "no interactive backend" in reason and "'agg'" in reason


def test_show_draws_the_figure_set_in_pyplot_windows(result, monkeypatch):
    """With an interactive backend every figure of the set becomes a titled pyplot window, then plt.show()."""
    import matplotlib.pyplot as plt

    made, titles, shown = [], [], []

    class _Manager:
        def set_window_title(self, text):
            titles.append(text)

    def fake_figure(figsize, layout):
        fig = RF.agg_figure(figsize)
        fig.canvas.manager = _Manager()
        made.append(fig)
        return fig

    monkeypatch.setenv("DISPLAY", ":99")
    monkeypatch.setattr(plt, "get_backend", lambda: "TkAgg")
    monkeypatch.setattr(plt, "figure", fake_figure)
    monkeypatch.setattr(plt, "show", lambda: shown.append(True))
    assert RF.show_figures(read_log(run_bytes(result, 0))) is None
    assert titles == [f"auvcli: {s}" for s in RF.STEMS] and len(made) == len(RF.STEMS) and shown == [True]
