"""The command's helper process (auvcli.worker): jobs in order, kept values, faults reported by the parent."""

from __future__ import annotations

import math
import os
import signal
import time
import types

import pytest

from auvcli.worker import Kept, Worker, WorkerError, call, import_modules, spare_core, warm_numba

fork_only = pytest.mark.skipif(not hasattr(os, "fork"), reason="needs POSIX fork")


def _pid() -> int:
    return os.getpid()


def _fail(text: str) -> None:
    raise ValueError(text)


def _first(xs):
    return xs[0]


def _proxy(d):
    return types.MappingProxyType(d)


def _warns(x):
    import warnings

    warnings.warn(f"careful with {x}", UserWarning, stacklevel=1)
    return x


@fork_only
def test_jobs_run_in_another_process_in_order():
    """analytic: the jobs run in one forked process (another pid), their results in submission order."""
    with Worker() as w:
        assert w.forked
        tickets = [w.submit(_pid), w.submit(math.factorial, 20), w.submit(_pid)]
        pid, fact, pid2 = (w.result(t) for t in tickets)
    assert pid == pid2 != os.getpid()
    assert fact == 2432902008176640000  # analytic: 20!


@pytest.mark.parametrize("fork", [True, False])
def test_kept_values_and_initial_values_stay_in_the_worker(fork):
    """A result kept in the worker feeds a later job without crossing the pipe; ``initial`` values
    (here an object that does not pickle) reach the worker through the fork."""
    unpicklable = types.MappingProxyType({"k": 7})
    with Worker(fork=fork, initial={"cfg": unpicklable}) as w:
        assert w.forked == (fork and hasattr(os, "fork"))
        w.submit(sorted, [3, 1, 2], keep="xs")
        first = w.submit(_first, Kept("xs"))
        viaproxy = w.submit(call, dict, Kept("cfg"))
        assert w.result(first) == 1
        assert w.result(viaproxy) == {"k": 7}


@pytest.mark.parametrize("fork", [True, False])
def test_a_failing_job_comes_back_as_worker_error_and_the_worker_goes_on(fork):
    with Worker(fork=fork) as w:
        bad, good = w.submit(_fail, "bug 17"), w.submit(math.sqrt, 16.0)
        with pytest.raises(WorkerError, match="ValueError: bug 17"):
            w.result(bad)
        assert w.result(good) == 4.0  # analytic


@fork_only
def test_an_argument_or_result_that_does_not_pickle_is_a_worker_error():
    with Worker() as w:
        t1 = w.submit(len, lambda: 0)  # a lambda cannot be sent
        t2 = w.submit(_proxy, {"a": 1})  # nor can a mappingproxy come back
        t3 = w.submit(math.sqrt, 9.0)
        with pytest.raises(WorkerError, match="could not be sent"):
            w.result(t1)
        with pytest.raises(WorkerError, match="could not be sent back"):
            w.result(t2)
        assert w.result(t3) == 3.0


@fork_only
def test_the_worker_ignores_ctrl_c():
    """Ctrl-C goes to the whole process group: the worker ignores it (the parent reports it once)."""
    with Worker() as w:
        t = w.submit(os.kill, w.proc.pid, signal.SIGINT)
        w.result(t)
        assert w.result(w.submit(math.sqrt, 4.0)) == 2.0 and w.proc.is_alive()


@fork_only
def test_a_worker_that_died_is_a_worker_error():
    with Worker() as w:
        os.kill(w.proc.pid, signal.SIGKILL)
        w.proc.join()
        with pytest.raises(WorkerError, match="ended"):
            w.result(w.submit(math.sqrt, 4.0))


@fork_only
def test_leaving_the_block_by_an_exception_stops_the_worker():
    with pytest.raises(RuntimeError, match="the command failed"), Worker() as w:
        w.submit(time.sleep, 60)
        proc = w.proc
        raise RuntimeError("the command failed")
    assert not proc.is_alive()


def test_serial_jobs_run_when_their_result_is_asked_for():
    calls = []
    with Worker(fork=False) as w:
        t1 = w.submit(calls.append, 1)
        t2 = w.submit(calls.append, 2)
        assert calls == []
        w.result(t2)  # runs the earlier job first: the order is kept
        assert calls == [1, 2]
        w.result(t1)


def test_helpers():
    import_modules(["json", "math"])
    warm_numba()  # a hint: never raises
    assert isinstance(spare_core(), bool)


@pytest.mark.parametrize("fork", [True, False])
def test_a_warning_raised_in_the_worker_reaches_the_parent(fork):
    """The parent shows (or, on an error, drops) a job's warnings as its own, wherever the job ran."""
    with Worker(fork=fork) as w:
        t = w.submit(_warns, 3)
        with pytest.warns(UserWarning, match="careful with 3"):
            assert w.result(t) == 3


def _wait_for(path: str, limit_s: float = 20.0) -> bool:
    deadline = time.monotonic() + limit_s
    while time.monotonic() < deadline:
        if os.path.exists(path):
            return True
        time.sleep(0.01)
    return False


@fork_only
def test_a_finished_result_comes_back_while_later_jobs_are_queued(tmp_path):
    """analytic: the worker answers for a job that is done even when jobs sent after it have not run
    yet (reproduce-paper queues the figures behind the runs it waits for). Job B waits for a file
    the parent writes only once it has A's result: answering in pipe order (the old protocol)
    would return A only after B gave up, so B would report False. Jobs still run in order."""
    flag = tmp_path / "go"
    with Worker() as w:
        a = w.submit(_pid)
        b = w.submit(_wait_for, str(flag))
        c = w.submit(_pid)
        pid = w.result(a)
        flag.write_text("go")
        assert w.result(b) is True
        assert w.result(c) == pid != os.getpid()


@fork_only
def test_close_lets_the_queued_jobs_finish(tmp_path):
    """analytic: close() ends the worker after the jobs already sent (their side effects happen)."""
    out = tmp_path / "done"
    with Worker() as w:
        w.submit(_wait_for, str(tmp_path / "never"), 0.2)
        w.submit(_touch, str(out))
    assert out.exists()


def _touch(path: str) -> None:
    with open(path, "w") as fh:
        fh.write("x")


@fork_only
def test_steal_takes_back_a_queued_job_and_never_a_started_one(tmp_path):
    """analytic: a job queued behind a job that blocks is taken back (True) and never runs in the
    worker (its side effect never happens, even after close() runs the queue); the blocking job,
    started, is not (False) and its result still comes back; a job whose result is kept for later
    jobs is never taken back."""
    started, go, never = tmp_path / "started", tmp_path / "go", tmp_path / "never"
    with Worker() as w:
        a = w.submit(_touch_then_wait, str(started), str(go))
        kept = w.submit(sorted, [2, 1], keep="xs")
        b = w.submit(_touch, str(never))
        assert _wait_for(str(started))  # a has started in the worker
        assert w.steal(a) is False
        assert w.steal(kept) is False
        assert w.steal(b) is True
        assert w.steal(b) is False  # once
        go.write_text("go")
        assert w.result(a) is True
        assert w.result(w.submit(_first, Kept("xs"))) == 1
    assert not never.exists()


def test_steal_serially_removes_a_pending_job(tmp_path):
    """analytic: without a fork, a job not run yet is taken back; one already run is not."""
    never = tmp_path / "never"
    with Worker(fork=False) as w:
        a = w.submit(_pid)
        b = w.submit(_touch, str(never))
        assert w.result(a) == os.getpid()
        assert w.steal(a) is False
        assert w.steal(b) is True
        c = w.submit(_pid)
        assert w.result(c) == os.getpid()
    assert not never.exists()


def _touch_then_wait(path: str, flag: str) -> bool:
    _touch(path)
    return _wait_for(flag)


@pytest.mark.parametrize("fork", [True, False])
def test_asking_for_a_job_taken_back_is_a_worker_error_not_a_hang(fork, tmp_path):
    """analytic: the result of a job taken back (steal) is never computed in the worker; asking for
    it anyway raises WorkerError at once (regression: the forked worker skipped the job without
    answering, so both processes waited for each other)."""
    go = tmp_path / "go"
    with Worker(fork=fork) as w:
        a = w.submit(_wait_for, str(go), 5.0)
        b = w.submit(_pid)
        assert w.steal(b) is True
        with pytest.raises(WorkerError, match="taken back"):
            w.result(b)
        go.write_text("go")
        assert w.result(a) is True


@fork_only
def test_without_shared_memory_nothing_is_taken_back_and_jobs_still_run(monkeypatch):
    """analytic: where POSIX shared memory or semaphores are missing (OSError), the worker still
    forks and runs every job; steal() then always answers False."""
    import multiprocessing.context as mpc

    def no_shm(*a, **k):
        raise OSError(38, "Function not implemented")

    monkeypatch.setattr(mpc.BaseContext, "RawArray", no_shm)
    with Worker() as w:
        assert w.forked
        t = w.submit(math.factorial, 5)
        assert w.steal(t) is False
        assert w.result(t) == 120  # analytic: 5!
