"""The forked figure job (auvcli.report.figure_job) and the sweep's use of it (same bytes as serial)."""

from __future__ import annotations

import errno
import os
import time

import pandas as pd
import pytest

from auvcli.report.figure_job import FigureJob

fork_only = pytest.mark.skipif(not hasattr(os, "fork"), reason="needs POSIX fork")


@fork_only
def test_the_child_runs_in_another_process_and_wait_joins_it(tmp_path):
    """analytic: draw() runs in a forked child (another pid); wait() returns once its file exists."""
    def draw():
        (tmp_path / "pid").write_text(str(os.getpid()))

    job = FigureJob(draw)
    assert job.proc is not None
    job.wait()
    assert int((tmp_path / "pid").read_text()) != os.getpid()


def test_without_fork_wait_draws_serially(tmp_path):
    job = FigureJob(lambda: (tmp_path / "pid").write_text(str(os.getpid())), fork=False)
    assert not (tmp_path / "pid").exists(), "nothing is drawn before wait()"
    job.wait()
    assert int((tmp_path / "pid").read_text()) == os.getpid()


@fork_only
@pytest.mark.parametrize("exc, raised", [(OSError(errno.ENOSPC, "No space left on device"), OSError),
                                         (OSError(errno.EROFS, "Read-only file system"), OSError),
                                         (KeyboardInterrupt(), KeyboardInterrupt),
                                         (ValueError("bug"), RuntimeError)])
def test_a_failing_child_is_reported_once_by_the_parent(exc, raised, capfd):
    """A write fault comes back as OSError with the child's errno (EROFS too, whose status
    CHILD_OSERROR + 30 = 130 must not read as an interrupt), Ctrl-C as KeyboardInterrupt, both
    with the child quiet (the parent reports once); anything else as RuntimeError."""
    def draw():
        raise exc

    job = FigureJob(draw)
    with pytest.raises(raised) as info:
        job.wait()
    if raised is OSError:
        assert info.value.errno == exc.errno, info.value
    if raised is not RuntimeError:  # a bug's traceback from the child is a diagnostic, not a fault report
        assert capfd.readouterr().err == ""


@fork_only
def test_cancel_stops_a_running_child(tmp_path):
    job = FigureJob(lambda: time.sleep(60))
    t0 = time.monotonic()
    job.cancel()
    assert not job.proc.is_alive() and time.monotonic() - t0 < 30


@fork_only
def test_sweep_figures_of_the_child_are_byte_identical_to_serial(tmp_path, monkeypatch):
    """analytic: a figure drawn in the forked child has the same bytes as drawn in the parent
    (one figure, poles, as the child's share; PNG and SVG)."""
    from auvcli.output import OutputDir
    from auvcli.sweep import outputs

    df = pd.DataFrame({"speed_mps": [0.5, 1.0, 1.5, 2.0], "feasible": [True, True, True, False],
                       **{f"ol_pole{p}_re_{m}": [-0.1 * p - 0.01 * i - (m == "analytic") * 0.001 for i in range(4)]
                          for p in (2, 3) for m in ("numeric", "analytic")}})

    class Result:
        def to_pandas(self):
            return df

    monkeypatch.setattr(outputs, "CHILD_FIGURES", ("poles",))
    files = {}
    for parallel in (True, False):
        with OutputDir(tmp_path / str(parallel), command="test") as od:
            job = outputs.start_figures(od, Result(), formats=("png", "svg"), dpi=50, parallel=parallel)
            assert (job.proc is not None) == parallel
            job.wait()
        files[parallel] = {f: (tmp_path / str(parallel) / f).read_bytes() for f in ("poles.png", "poles.svg")}
    assert files[True] == files[False]
