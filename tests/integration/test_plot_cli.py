"""``simulate --out FOLDER`` (log, table, figures) and ``auvcli plot LOG.mcap`` through the real CLI (in-process)."""

from __future__ import annotations

import json

import numpy as np
import pandas as pd
import pytest

from auvcli.logs import read_run
from auvcli.report.run_figures import STEMS
from auvcli.resources import default_config_path


@pytest.fixture(scope="module")
def short_config(tmp_path_factory):
    # the shipped config, 20 s of a 10 deg step (the figures need a run, not the paper's 200 s)
    text = default_config_path().read_text()
    text = text.replace("duration_s = 200.0", "duration_s = 20.0").replace("heading_deg = 30.0", "heading_deg = 10.0")
    text = text.replace('file = "vehicles/nps_auv_ii.toml"',
                        f'file = "{(default_config_path().parent / "vehicles" / "nps_auv_ii.toml").as_posix()}"')
    p = tmp_path_factory.mktemp("cfg") / "short.toml"
    p.write_text(text)
    return p


@pytest.fixture(scope="module")
def sim_folder(cli_runner, short_config, tmp_path_factory):
    out = tmp_path_factory.mktemp("sim") / "u1.5"  # a dot in the name, no .mcap: a folder
    res = cli_runner("simulate", "--speed", "1.5", "--config", str(short_config), "--out", str(out),
                     "--format", "png,svg", "--dpi", "50", "--json")
    assert res.code == 0, res.stderr
    return out, json.loads(res.stdout)


def _files(folder):
    return sorted(p.name for p in folder.iterdir() if not p.name.startswith("."))


def test_simulate_folder_holds_log_table_and_figures(sim_folder):
    out, d = sim_folder
    figs = [f"{s}.{f}" for s in STEMS for f in ("png", "svg")]
    assert _files(out) == sorted(["run.mcap", "run.csv", *figs])
    assert d["mcap"] == str(out / "run.mcap") and d["files"] == ["run.mcap", "run.csv", *figs]
    for s in STEMS:
        assert (out / f"{s}.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_csv_equals_the_mcap_series(sim_folder):
    """analytic: run.csv holds the log's floats in shortest round-trip form: equal to every recorded sample."""
    out, _ = sim_folder
    run = read_run(out / "run.mcap")
    csv = pd.read_csv(out / "run.csv")
    st, ctl = run["/state"], run["/control"]
    for name in ("u", "v", "w", "p", "q", "r", "x", "y", "z", "phi", "theta", "psi"):
        unit = {"u": "mps", "v": "mps", "w": "mps", "p": "radps", "q": "radps", "r": "radps"}.get(
            name, "m" if name in "xyz" else "rad")
        assert np.array_equal(csv[f"{name}_{unit}"].to_numpy(), st[name].to_numpy()), name
    for name, col in (("rudder_command", "rudder_command_rad"), ("rudder_actual", "rudder_actual_rad"),
                      ("sigma", "sigma"), ("sat", "sat"), ("heading_error", "heading_error_rad")):
        assert np.array_equal(csv[col].to_numpy(), ctl[name].to_numpy()), name
    assert np.array_equal(csv["heading_command_rad"].to_numpy(), run["/reference"]["heading_command"].to_numpy())
    ns = st["log_time_ns"].to_numpy()
    assert np.array_equal(csv["t_s"].to_numpy(), (ns - ns[0]) / 1e9)
    held = run.metadata["held_inputs"]  # the stern plane and propeller held at trim: constant columns
    assert (csv["stern_plane_actual_rad"] == held["stern_plane_actual"]).all()
    assert (csv["propeller_actual_radps"] == held["propeller_actual"]).all()


def test_output_estimate_of_a_folder_is_honest(sim_folder, short_config):
    """trial #19: the guard's estimate of run.mcap + run.csv is an upper bound within 1.5 x of the bytes written
    (it was 2 x 1500 B a sample: 4 x the 300 B of the compressed MCAP plus the 420 B CSV row)."""
    from auvcli import guards
    from auvcli.config.scenario import load_config

    out, _ = sim_folder
    est = guards.simulation_estimate(load_config(short_config).section("simulation"), 1, trace=True, logs=1,
                                     tables=1)
    written = (out / "run.mcap").stat().st_size + (out / "run.csv").stat().st_size
    assert written <= est.output_bytes <= 1.5 * written, (written, est.output_bytes)


def test_plot_of_the_simulate_log_writes_the_same_files(cli, sim_folder, tmp_path):
    """regression: `plot` re-draws from the log what simulate drew from the same log: the same bytes."""
    out, _ = sim_folder
    p = tmp_path / "again"
    res = cli("plot", str(out / "run.mcap"), "--out", str(p), "--format", "png,svg", "--dpi", "50")
    assert res.code == 0, res.stderr
    assert _files(p) == sorted(set(_files(out)) - {"run.mcap"})
    for name in _files(p):
        assert (p / name).read_bytes() == (out / name).read_bytes(), name
    assert "auvcli: log:" in res.stderr


def test_mcap_file_out_is_unchanged_in_form(cli, short_config, tmp_path):
    """--out NAME.mcap is still the log itself (nothing else is written), --format is refused there."""
    out = tmp_path / "run.mcap"
    res = cli("simulate", "--speed", "1.5", "--config", str(short_config), "--out", str(out))
    assert res.code == 0, res.stderr
    assert _files(tmp_path) == ["run.mcap"] and res.stdout.rstrip().endswith(f"wrote {out}")


@pytest.mark.parametrize("args, code, needles", [
    (("plot", "{tmp}/nope.mcap"), 2, ("nope.mcap", "no such file")),
    (("plot", "{tmp}"), 2, ("is a folder",)),
    (("plot", "{tmp}/notes.txt"), 2, ("notes.txt", "not an MCAP file")),
    (("plot", "{log}", "--format", "gif"), 2, ("--format", "gif", "png, svg, pdf")),
    (("plot", "{log}", "--animation", "avi"), 2, ("--animation", "avi", "gif, mp4")),
    (("simulate", "--speed", "1.5", "--out", "{tmp}/x.mcap", "--format", "svg"), 2, ("--format", "--out FOLDER")),
    (("simulate", "--speed", "1.5", "--format", "svg"), 2, ("--format", "no --out")),
])
def test_bad_input_one_line_nothing_written(cli, one_line_error, sim_folder, tmp_path, args, code, needles):
    (tmp_path / "notes.txt").write_text("t,x\n0,1\n")
    before = _files(tmp_path)
    log = str(sim_folder[0] / "run.mcap")
    args = [a.format(tmp=tmp_path, log=log) for a in args]
    one_line_error(cli(*args, "--out", str(tmp_path / "figs")) if args[0] == "plot" else cli(*args), code, *needles)
    assert _files(tmp_path) == before, "nothing written"


def test_plot_of_a_fifo_is_refused_not_read(cli, one_line_error, tmp_path):
    """A FIFO as LOG is refused at once (one line), as --out FIFO is: reading it would block until a writer
    comes. Without the check the reader would wait; a writer thread (non-blocking, retried) ends that wait
    so that the old behaviour shows as a wrong message, not as a hung test."""
    import errno
    import os
    import threading

    fifo = tmp_path / "log.mcap"
    os.mkfifo(fifo)
    stop = threading.Event()

    def writer():
        while not stop.is_set():
            try:
                os.close(os.open(fifo, os.O_WRONLY | os.O_NONBLOCK))  # a reader waits: give it EOF
            except OSError as exc:
                if exc.errno != errno.ENXIO:  # ENXIO: no reader yet
                    return
            stop.wait(0.05)

    th = threading.Thread(target=writer, daemon=True)
    th.start()
    try:
        res = cli("plot", str(fifo), "--out", str(tmp_path / "figs"))
    finally:
        stop.set()
        th.join()
    one_line_error(res, 2, "log.mcap", "not a regular file")
    assert _files(tmp_path) == ["log.mcap"], "nothing written"


def test_plot_never_replaces_the_folder_holding_its_log(cli, one_line_error, sim_folder):
    out, _ = sim_folder
    before = {p.name: p.read_bytes() for p in out.iterdir() if p.is_file()}
    one_line_error(cli("plot", str(out / "run.mcap"), "--out", str(out), "--force"), 2, "--out", "input file")
    assert {p.name: p.read_bytes() for p in out.iterdir() if p.is_file()} == before


def test_plot_flag_without_display_is_one_note(cli, short_config, tmp_path, monkeypatch):
    """--plot where no display exists: the run is reported as usual plus one note; exit 0; nothing written."""
    monkeypatch.setattr("sys.platform", "linux")
    monkeypatch.delenv("DISPLAY", raising=False)
    monkeypatch.delenv("WAYLAND_DISPLAY", raising=False)
    monkeypatch.chdir(tmp_path)
    res = cli("simulate", "--speed", "1.5", "--config", str(short_config), "--plot")
    assert res.code == 0, res.stderr
    notes = [ln for ln in res.stderr.splitlines() if "--plot" in ln]
    assert len(notes) == 1 and "no display" in notes[0], res.stderr
    assert list(tmp_path.iterdir()) == []


def test_linear_plant_folder_has_no_plan_view(cli, short_config, tmp_path):
    """The linear yaw model has no position and holds no stern plane or propeller: four figures, v r psi columns."""
    out = tmp_path / "lin"
    res = cli("simulate", "--speed", "1.5", "--plant", "linear", "--config", str(short_config), "--out", str(out))
    assert res.code == 0, res.stderr
    assert _files(out) == sorted(["run.mcap", "run.csv", *(f"{s}.png" for s in STEMS if s != "positions")])
    assert list(pd.read_csv(out / "run.csv").columns)[:4] == ["t_s", "v_mps", "r_radps", "psi_rad"]


def test_help_says_the_units_of_the_columns_without_a_suffix(cli):
    """trial #18: sigma and sat carry no SI suffix; the help says why (sigma in the surface's units, sat and leg
    dimensionless) instead of leaving "units in the column names" unexplained for them."""
    res = cli("plot", "--help")
    assert res.code == 0
    text = " ".join(res.stdout.split())
    assert "sigma is in the sliding surface's units, sat and leg are dimensionless" in text, text
