"""The forked figure jobs (auvcli.report.figure_jobs): bytes back to the parent, the same bytes as serially."""

from __future__ import annotations

import os
import signal
import time

import pandas as pd
import pytest

from auvcli.report.figure_jobs import FigureJob, can_fork

fork_only = pytest.mark.skipif(not can_fork(), reason="needs POSIX fork")


def _pid_render(inputs, names, formats, dpi):
    """A render function that reports the process it ran in (and its inputs) instead of drawing."""
    return {n: [(f"{n}.{f}", f"{os.getpid()} {inputs} {dpi}".encode()) for f in formats] for n in names}


@fork_only
def test_the_child_renders_in_another_process_and_returns_the_bytes():
    """analytic: render() runs in a forked child (another pid); result() returns its files in format order."""
    job = FigureJob(("a", "b"), "in", ("png", "svg"), 72, render=_pid_render)
    assert job.proc is not None
    out = job.result()
    assert list(out) == ["a", "b"] and [rel for rel, _ in out["a"]] == ["a.png", "a.svg"]
    pid, inputs, dpi = out["a"][0][1].decode().split()
    assert int(pid) != os.getpid() and inputs == "in" and dpi == "72"


def test_without_fork_result_renders_serially():
    calls = []

    def render(inputs, names, formats, dpi):
        calls.append(names)
        return _pid_render(inputs, names, formats, dpi)

    job = FigureJob(("a",), "in", render=render, fork=False)
    assert job.proc is None and calls == [], "nothing is drawn before result()"
    job.request(("b",), "more")
    out = job.result()
    assert calls == [("a",), ("b",)]
    assert out["a"][0][1].decode().split()[:2] == [str(os.getpid()), "in"]
    assert out["b"][0][1].decode().split()[1] == "more"


@fork_only
def test_a_request_is_pickled_to_the_child_and_drawn_there():
    job = FigureJob(("a",), None, render=_pid_render)
    job.request(("b",), {"speeds": [0.75, 1.5]})
    out = job.result()
    assert list(out) == ["a", "b"]
    assert out["b"][0][1].decode().startswith(out["a"][0][1].decode().split()[0])  # same child
    assert "0.75, 1.5" in out["b"][0][1].decode()


@fork_only
def test_a_job_failing_in_the_child_is_drawn_again_by_the_parent():
    """A figure that fails in the worker is drawn here: the same bytes when it works here, the same
    error (raised here, once) when it does not."""
    parent = os.getpid()

    def render(inputs, names, formats, dpi):
        if os.getpid() != parent:
            raise OSError("a fault only the child sees")
        return _pid_render(inputs, names, formats, dpi)

    out = FigureJob(("a",), "in", render=render).result()
    assert out["a"][0][1].decode().split()[0] == str(parent)

    def bug(*a):
        raise ValueError("bug")

    with pytest.raises(ValueError, match="bug"):
        FigureJob(("a",), None, render=bug).result()


@fork_only
def test_the_child_ignores_ctrl_c_and_the_parent_reports_it():
    """Ctrl-C goes to the whole process group: the child ignores it (the parent reports the interrupt once)."""
    def render(inputs, names, formats, dpi):
        os.kill(os.getpid(), signal.SIGINT)  # what a Ctrl-C to the process group does to the child
        return _pid_render(inputs, names, formats, dpi)

    out = FigureJob(("a",), None, render=render).result()
    assert list(out) == ["a"]


@fork_only
def test_cancel_stops_a_running_child():
    job = FigureJob(("a",), None, render=lambda *a: time.sleep(60))
    t0 = time.monotonic()
    job.cancel()
    assert job.proc is None and time.monotonic() - t0 < 30


def _poles_frame() -> pd.DataFrame:
    return pd.DataFrame({"speed_mps": [0.5, 1.0, 1.5, 2.0], "feasible": [True, True, True, False],
                         **{f"ol_pole{p}_re_{m}": [-0.1 * p - 0.01 * i - (m == "analytic") * 0.001 for i in range(4)]
                            for p in (2, 3) for m in ("numeric", "analytic")}})


@fork_only
def test_sweep_figures_of_the_child_are_byte_identical_to_serial(tmp_path, monkeypatch):
    """analytic: a figure drawn in the forked child has the same bytes as drawn serially, and as
    save_figure writes it (one figure, poles, as the child's share; PNG and SVG)."""
    from auvcli.report import sweep_figures
    from auvcli.report.save import save_figure
    from auvcli.sweep import outputs

    df = _poles_frame()

    class Result:
        def to_pandas(self):
            return df

    monkeypatch.setattr(outputs, "CHILD_FIGURES", ("poles",))
    files = {}
    for parallel in (True, False):
        job = outputs.start_figures(None, Result(), formats=("png", "svg"), dpi=50, parallel=parallel)
        assert (job.proc is not None) == parallel
        files[parallel] = dict(job.result()["poles"])
    assert files[True] == files[False]
    save_figure(sweep_figures.poles_figure(df), tmp_path, "poles", formats=("png", "svg"), dpi=50)
    assert files[True] == {f: (tmp_path / f).read_bytes() for f in ("poles.png", "poles.svg")}


def _block_until(flag: str) -> bool:
    deadline = time.monotonic() + 60
    while not os.path.exists(flag) and time.monotonic() < deadline:
        time.sleep(0.01)
    return os.path.exists(flag)


@fork_only
def test_collect_draws_here_the_figures_the_busy_worker_has_not_started(tmp_path):
    """analytic: with the worker held in a job of its own, collect() takes fig3 back and draws it
    here (it returns while the worker is still held, so the worker cannot have drawn it), byte
    for byte what figure_files draws serially; the held job then finishes normally."""
    import types

    from auvcli.report.figure_jobs import PaperFigures, figure_files
    from auvcli.worker import Worker

    report = types.SimpleNamespace(sim=None, runs=(), chattering=None,  # no runs: fig3 only
                                   reproduction=types.SimpleNamespace(params=types.SimpleNamespace(fin_limit=0.4)))
    flag = tmp_path / "go"
    with Worker() as w:
        held = w.submit(_block_until, str(flag))
        figs = PaperFigures(("png",), 60, worker=w)  # queues the figure imports behind it
        figs.simulated(report)  # one job per figure: fig3
        out = figs.collect()
        assert not flag.exists()
        flag.write_text("go")
        assert w.result(held) is True
    assert list(out) == ["fig3"]
    assert out == figure_files(None, ("fig3",), ("png",), 60)


@fork_only
def test_a_figure_job_with_steal_draws_here_what_the_held_worker_has_not_started(tmp_path):
    """analytic: FigureJob(steal=True) on a worker held in another job returns every figure,
    drawn here (the worker cannot have drawn them), in the order of the names."""
    from auvcli.worker import Worker

    flag = tmp_path / "go"
    with Worker() as w:
        held = w.submit(_block_until, str(flag))
        job = FigureJob(("a", "b"), "in", ("png",), 72, render=_pid_render, worker=w, steal=True)
        out = job.result()
        assert not flag.exists()
        flag.write_text("go")
        assert w.result(held) is True
    assert list(out) == ["a", "b"]
    assert {out[n][0][1].decode().split()[0] for n in out} == {str(os.getpid())}
