"""Monte Carlo on a Dask LocalCluster of 2 worker processes: same bytes as in-process, a worker
killed mid-run, a scheduler that does not answer, a worker with another auvcli, cancellation."""

from __future__ import annotations

import os
import signal
import socket
import time

import pytest

distributed = pytest.importorskip("distributed")

from auvcli.config.scenario import load_config  # noqa: E402
from auvcli.config.sections.design import design_spec  # noqa: E402
from auvcli.config.sections.montecarlo import MonteCarloSection  # noqa: E402
from auvcli.config.sections.simulation import SimulationSection  # noqa: E402
from auvcli.distributed import Executor, run_chunks  # noqa: E402
from auvcli.errors import UsageError  # noqa: E402
from auvcli.montecarlo.chunks import run_montecarlo_chunked  # noqa: E402
from auvcli.simulate import CourseProfile, DisturbanceProfile  # noqa: E402

TINY = SimulationSection(duration=8.0, dt=0.1, course=CourseProfile.from_degrees([(1.0, 10.0)]),
                         disturbance=DisturbanceProfile("sinusoid", 4.0, 10.0, period_s=20.0))


@pytest.fixture
def client(dask_client):
    """The session's LocalCluster of 2 worker processes (tests/integration/conftest.py)."""
    return dask_client


@pytest.fixture(scope="module")
def reference():
    cfg = load_config(None)
    spec = MonteCarloSection(samples=60, seed=8)
    return cfg, spec, run_montecarlo_chunked(cfg.vehicle.load(), design_spec(cfg), spec, TINY)


def _same(a, b):
    assert a.to_pandas().to_csv() == b.to_pandas().to_csv()
    assert a.summary() == b.summary()


@pytest.mark.parametrize("chunk_size", [7, 50])
def test_cluster_equals_in_process(client, reference, chunk_size):
    # analytic: chunks are pure and reduced in sample order -> byte-identical to the in-process run.
    cfg, spec, ref = reference
    got = run_montecarlo_chunked(cfg.vehicle.load(), design_spec(cfg), spec, TINY,
                                 executor=Executor(chunk_size, client=client))
    _same(got, ref)


def test_cluster_streamed_equals_in_process(client, reference, tmp_path):
    # analytic: 9 chunks of 7 (more than the 3 per worker in flight at once) reduced as they come, rows
    # written chunk by chunk -> results.csv and the summary byte-identical to the in-process run.
    import functools

    from auvcli.montecarlo.stream import ResultsTable, reduce_streamed
    from auvcli.output.serialize import csv_text

    cfg, spec, ref = reference
    table = ResultsTable(tmp_path / "results.csv")
    got = run_montecarlo_chunked(cfg.vehicle.load(), design_spec(cfg), spec, TINY,
                                 executor=Executor(7, client=client),
                                 reduce=functools.partial(reduce_streamed, table=table))
    assert (tmp_path / "results.csv").read_text(encoding="utf-8") == csv_text(ref.to_pandas())
    assert got.summary() == ref.summary()


def _cube(chunk, shared):
    return shared * chunk ** 3


def test_more_chunks_than_in_flight_come_back_in_order(client):
    # analytic: 40 chunks, more than are submitted at once (IN_FLIGHT_PER_WORKER per worker), all come back, in order.
    assert list(run_chunks(_cube, list(range(40)), shared=2, client=client)) == [2 * i ** 3 for i in range(40)]


def test_killed_worker_chunks_recomputed(client, reference):
    # analytic: a worker killed mid-run loses its chunk; the scheduler recomputes it -> same output.
    cfg, spec, ref = reference
    killed = []

    def on_progress(stage, done, total):
        if stage == "simulate" and done > 0 and not killed:
            pids = client.run(os.getpid)  # the other chunks are sleeping on the workers now
            addr, pid = sorted(pids.items())[0]
            os.kill(pid, signal.SIGKILL)
            killed.append(addr)

    got = run_montecarlo_chunked(cfg.vehicle.load(), design_spec(cfg), spec, TINY,
                                 executor=Executor(6, client=client, chunk_delay_s=1.0), on_progress=on_progress)
    assert killed, "no worker was killed: the test did not exercise a fault"
    _same(got, ref)
    client.wait_for_workers(2, timeout=240)  # the nanny restarts it for the next tests (slow on a loaded machine)


def _closed_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def test_dead_scheduler_exit_2_within_timeout(cli, one_line_error, tmp_path):
    # analytic: nothing listens on the port -> exit 2, one line, within the timeout (+ start-up slack).
    port = _closed_port()
    out = tmp_path / "mc"
    t0 = time.monotonic()
    res = cli("montecarlo", "--samples", "3", "--scheduler", f"tcp://127.0.0.1:{port}", "--timeout-s", "2",
              "--out", str(out))
    elapsed = time.monotonic() - t0
    one_line_error(res, 2, "--scheduler", f"127.0.0.1:{port}", "2 s")
    assert not out.exists() and not list(tmp_path.iterdir()), "nothing may be written"
    assert elapsed < 60, f"took {elapsed:.0f} s"  # a hang, not a speed check


def test_other_auvcli_on_workers_is_refused(client, monkeypatch):
    # analytic: the probe's answer differs from this process's identity -> one-line UsageError, no work.
    monkeypatch.setattr("auvcli.distributed.local_identity", lambda: "9.9.9 (code 000000000000)")
    with pytest.raises(UsageError) as ei:
        list(run_chunks(divmod, [(1, 2)], client=client))
    msg = str(ei.value)
    assert "9.9.9" in msg and "worker" in msg and "\n" not in msg


def test_cluster_without_workers_is_refused():
    # analytic: a scheduler with no worker -> one-line UsageError after the timeout, not a hang.
    import logging

    with distributed.LocalCluster(n_workers=0, processes=True, dashboard_address="127.0.0.1:0",
                                  silence_logs=logging.ERROR) as cluster, \
            distributed.Client(cluster, set_as_default=False) as c:
        with pytest.raises(UsageError) as ei:
            list(run_chunks(divmod, [(1, 2)], client=c, timeout_s=1.0))
    assert "no worker" in str(ei.value) and "1 s" in str(ei.value) and "\n" not in str(ei.value)


def _slow(chunk, shared):
    time.sleep(chunk)
    return chunk


def test_leaving_early_cancels_futures(client):
    # analytic: closing the result stream (what Ctrl-C does) cancels the chunks still queued or running.
    gen = run_chunks(_slow, [0.0, 30.0, 30.0, 30.0], client=client)
    assert next(gen) == 0.0
    gen.close()
    deadline = time.monotonic() + 20
    while time.monotonic() < deadline and any(client.processing().values()):
        time.sleep(0.2)
    assert not any(client.processing().values()), client.processing()


@pytest.mark.slow
def test_cli_on_cluster_byte_identical(cli, tmp_path, client):
    # analytic: on a 2-worker cluster (--scheduler: the session's cluster, no second cluster start) the
    # CLI writes the same results.csv and --json as the in-process run.
    args = ("montecarlo", "--samples", "12", "--seed", "3", "--chunk-size", "5", "--json")
    short = tmp_path / "short.toml"
    from auvcli.resources import configs_dir

    short.write_text(f"""[vehicle]
file = "{(configs_dir() / "vehicles" / "nps_auv_ii.toml").as_posix()}"
water_density_kg_m3 = 1000.0

[simulation]
duration_s = 8.0
dt_s = 0.1

[[simulation.course]]
time_s = 1.0
heading_deg = 10.0
""")
    a = cli(*args, "--config", str(short), "--out", str(tmp_path / "a"))
    b = cli(*args, "--config", str(short), "--out", str(tmp_path / "b"), "--scheduler", client.scheduler.address)
    assert a.code == 0 and b.code == 0, (a.stderr, b.stderr)
    assert a.stdout == b.stdout
    for name in ("results.csv", "worst.csv"):
        assert (tmp_path / "a" / name).read_bytes() == (tmp_path / "b" / name).read_bytes(), name


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def test_every_worker_of_an_external_cluster_killed_one_line_exit_1(tmp_path):
    # issue 22 T16: a scheduler of its own and 2 workers without nannies (nothing restarts them); all
    # killed mid-run -> the chunks are cancelled (the scattered inputs died with the workers). README:
    # one line, exit 1 (analytic), nothing written; it was a 53-line FutureCancelledError traceback.
    import subprocess
    import sys
    from pathlib import Path

    env = dict(os.environ, PYTHONPATH=str(Path(__file__).resolve().parents[2]))
    addr = f"tcp://127.0.0.1:{_free_port()}"
    quiet = {"stdout": subprocess.DEVNULL, "stderr": subprocess.DEVNULL, "env": env}
    sched = subprocess.Popen([sys.executable, "-m", "distributed.cli.dask_scheduler", "--host", "127.0.0.1",
                              "--port", addr.rsplit(":", 1)[1], "--dashboard-address", "127.0.0.1:0"], **quiet)
    procs = [sched]
    try:
        with distributed.Client(addr, timeout=120, set_as_default=False) as c:
            workers = [subprocess.Popen([sys.executable, "-m", "distributed.cli.dask_worker", addr, "--no-nanny",
                                         "--nthreads", "1"], **quiet) for _ in range(2)]
            procs += workers
            c.wait_for_workers(2, timeout=240)
            out = tmp_path / "mc"
            p = subprocess.Popen([sys.executable, "-m", "auvcli", "montecarlo", "--samples", "600", "--chunk-size",
                                  "20", "--scheduler", addr, "--out", str(out)], stdout=subprocess.PIPE,
                                 stderr=subprocess.PIPE, text=True, env=env)
            procs.append(p)
            while p.poll() is None and not any(c.processing().values()):
                time.sleep(0.05)  # polling for a state (chunks running), not a timed assertion
            assert p.poll() is None, p.communicate()
            for w in workers:
                w.kill()
            stdout, stderr = p.communicate(timeout=300)
    finally:
        for x in procs:
            if x.poll() is None:
                x.kill()
            x.wait()
    assert p.returncode == 1, stderr[-3000:]
    assert stdout == "" and stderr.count("\n") == 1 and "Traceback" not in stderr, stderr[-3000:]
    assert stderr.startswith("auvcli: error: chunk ") and "workers" in stderr, stderr
    assert list(tmp_path.iterdir()) == [], "nothing written"
