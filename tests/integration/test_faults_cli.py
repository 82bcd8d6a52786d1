"""Faults and hostile requests through the real CLI (issue 10): one line, the right exit status,
nothing destroyed or half-written. Exit statuses are the project's contract (*analytic*):
2 usage/config, 3 infeasible, 1 failed check or failed write, 130 interrupted, 141 broken pipe.
"""

from __future__ import annotations

import errno
import importlib
import io
import os
import signal
import stat
import subprocess
import sys
import threading
from pathlib import Path

import pytest

from auvcli.resources import configs_dir

ROOT = Path(__file__).resolve().parents[2]


def _config(tmp_path: Path, name: str = "c.toml", *, replace: dict[str, str] | None = None, extra: str = "") -> Path:
    """The shipped paper config with some ``key = value`` lines replaced (vehicle path made absolute)."""
    lines = []
    for line in (configs_dir() / "paper.toml").read_text().splitlines():
        key = line.split("=")[0].strip()
        if replace and key in replace:
            line = f"{key} = {replace[key]}"
        lines.append(line)
    text = "\n".join(lines) + "\n" + extra
    text = text.replace('file = "vehicles/', f'file = "{configs_dir().as_posix()}/vehicles/')
    p = tmp_path / name
    p.write_text(text)
    return p


@pytest.fixture(autouse=True)
def _ctrl_c_reaches_the_commands():
    """A test process started with Ctrl-C ignored (a background job of a shell, ``pytest &``) passes the
    ignore on to every command it starts, and a command keeps an inherited ignore by design
    (:mod:`auvcli._early`). These tests send Ctrl-C as a terminal does, so their commands start with the
    default disposition: a handler here is reset to the default in every child at exec."""
    ignored = threading.current_thread() is threading.main_thread() and \
        signal.getsignal(signal.SIGINT) == signal.SIG_IGN
    if ignored:
        signal.signal(signal.SIGINT, signal.default_int_handler)
    yield
    if ignored:
        signal.signal(signal.SIGINT, signal.SIG_IGN)


def _env() -> dict[str, str]:
    return dict(os.environ, PYTHONPATH=str(ROOT))


def _run(args: list[str], shell_redirect: str = "", **kw) -> subprocess.CompletedProcess:
    cmd = " ".join([sys.executable, "-m", "auvcli", *[_q(a) for a in args]]) + " " + shell_redirect
    return subprocess.run(cmd, shell=True, capture_output=True, text=True, env=_env(), **kw)


def _q(a: str) -> str:
    import shlex

    return shlex.quote(a)


# ------------------------------------------------------------------ rows 1-2: simulate --out


def test_simulate_out_device_refused(cli, one_line_error, tmp_path):
    node = tmp_path / "null"
    try:
        os.mknod(node, 0o666 | stat.S_IFCHR, os.makedev(1, 3))
    except OSError:
        os.mkfifo(node)  # not root: a FIFO is refused the same way
    mode = os.lstat(node).st_mode
    for extra in ((), ("--force",)):
        one_line_error(cli("simulate", "--speed", "0.75", "--out", str(node), *extra), 2, "--out", "never replaces")
        assert os.lstat(node).st_mode == mode, "the node must not be replaced by a regular file"
    one_line_error(cli("reproduce-paper", "--out", str(node), "--force"), 2, "--out", "never replaces")
    assert os.lstat(node).st_mode == mode, "reproduce-paper --force must not turn it into a folder"


def test_simulate_out_existing_file_needs_force(cli, one_line_error, tmp_path):
    notes = tmp_path / "notes.txt"
    notes.write_text("precious\n")
    one_line_error(cli("simulate", "--speed", "0.75", "--out", str(notes)), 2, "--out", "--force", "notes.txt")
    assert notes.read_text() == "precious\n"
    res = cli("simulate", "--speed", "0.75", "--out", str(notes), "--force")
    assert res.code == 0, res.stderr
    assert notes.read_bytes()[:5] == b"\x89MCAP", "replaced by the MCAP log with --force"


def test_out_cannot_replace_config_in_use(cli, one_line_error, tmp_path):
    cfg = _config(tmp_path)
    before = cfg.read_bytes()
    one_line_error(cli("simulate", "--speed", "0.75", "--config", str(cfg), "--out", str(cfg), "--force"), 2,
                   "in use")
    assert cfg.read_bytes() == before


# ------------------------------------------------------------------ row 4: cwd / config folder


def test_reproduce_paper_never_deletes_cwd_with_its_config(cli, one_line_error, tmp_path, monkeypatch):
    work = tmp_path / "work"
    work.mkdir()
    cfg = _config(work, "my.toml")
    monkeypatch.chdir(work)
    one_line_error(cli("reproduce-paper", "--config", "my.toml", "--out", "../work", "--force"), 2,
                   "--out", "even with --force")
    assert cfg.is_file() and sorted(p.name for p in work.iterdir()) == ["my.toml"]


# ------------------------------------------------------------------ row 6: full disk / full stdout


def test_simulate_out_full_disk_one_line_exit_1(cli, one_line_error, tmp_path, monkeypatch):
    import auvcli.logs.mcap_log as mcap_log

    real = mcap_log.write_interleaved

    def full(fh, *a, **k):  # the records written, then the disk is full at the end of the file
        real(fh, *a, **k)
        raise OSError(errno.ENOSPC, "No space left on device")

    monkeypatch.setattr(mcap_log, "write_interleaved", full)
    out = tmp_path / "run.mcap"
    one_line_error(cli("simulate", "--speed", "0.75", "--out", str(out)), 1, "No space left on device", "run.mcap")
    assert list(tmp_path.iterdir()) == [], "nothing half-written"


def test_sweep_full_disk_keeps_earlier_output(cli, one_line_error, tmp_path, monkeypatch):
    from auvcli.output.folder import OutputDir

    out = tmp_path / "sw"
    with OutputDir(out) as od:
        od.write_text("sweep.csv", "earlier\n")
    real = OutputDir.write_text

    def full(self, rel, text):
        if str(rel).endswith(".csv"):
            raise OSError(errno.ENOSPC, "No space left on device", str(self.tmp / rel))
        return real(self, rel, text)

    monkeypatch.setattr(OutputDir, "write_text", full)
    one_line_error(cli("sweep", "--speeds", "0.75,1.5", "--out", str(out)), 1, "No space left on device", str(out))
    assert (out / "sweep.csv").read_text() == "earlier\n"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["sw"]


def test_montecarlo_full_disk_one_line_exit_1(cli, one_line_error, tmp_path, monkeypatch):
    from auvcli.output.folder import OutputDir

    def full(self, rel, *a, **k):
        raise OSError(errno.ENOSPC, "No space left on device", str(self.tmp / rel))

    monkeypatch.setattr(OutputDir, "write_csv", full)
    out = tmp_path / "mc"
    one_line_error(cli("montecarlo", "--samples", "2", "--out", str(out)), 1, "No space left on device", str(out))
    assert list(tmp_path.iterdir()) == []


def test_stdout_write_fault_is_one_line_exit_1(cli_runner, monkeypatch):
    from auvcli.cli import main

    class Full(io.StringIO):
        def write(self, s):
            raise OSError(errno.ENOSPC, "No space left on device")

    err = io.StringIO()
    monkeypatch.setattr(sys, "stdout", Full())
    monkeypatch.setattr(sys, "stderr", err)
    with pytest.raises(SystemExit) as ei:
        main(["trim", "--speed", "1.5"])
    assert ei.value.code == 1
    assert err.getvalue().count("\n") == 1 and "standard output" in err.getvalue(), err.getvalue()


def test_check_to_dev_full_subprocess():
    if not Path("/dev/full").exists():
        pytest.skip("no /dev/full")
    r = _run(["check"], "> /dev/full")
    assert r.returncode == 1, r.stderr
    assert r.stderr.count("\n") == 1 and "No space left on device" in r.stderr and "Traceback" not in r.stderr


# ------------------------------------------------------------------ row 7: numba without a cache


@pytest.mark.slow
def test_numba_without_cache_location_compiles_in_memory(tmp_path):
    pytest.importorskip("numba")
    code = ("import numba.core.caching as c; c.CacheImpl._locator_classes = []\n"
            "import sys; from auvcli.cli import main; sys.argv = ['auvcli', 'simulate', '--speed', '0.75']; "
            "main(sys.argv[1:])")
    env = dict(_env(), HOME=str(tmp_path / "nohome"))
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, env=env)
    assert r.returncode == 0, r.stderr[-2000:]
    # the note, then (issue 16, 22) the lines naming the config and the vehicle file of the successful run
    assert r.stderr.count("\n") == 3 and "numba cache" in r.stderr and "in memory" in r.stderr, r.stderr
    assert r.stderr.splitlines()[-2].startswith("auvcli: config: "), r.stderr
    assert r.stderr.splitlines()[-1].startswith("auvcli: vehicle: "), r.stderr
    assert "final heading error" in r.stdout


def test_cached_njit_falls_back(monkeypatch, capsys):
    numba = pytest.importorskip("numba")
    import auvcli.vehicle.dynamics_numba as dn

    real = numba.njit
    calls = []

    def njit(**kw):
        calls.append(kw.get("cache"))
        if kw.get("cache"):
            def fail(fn):
                raise RuntimeError("cannot cache function 'f': no locator available for file 'x.py'")
            return fail
        return real(**kw)

    monkeypatch.setattr(numba, "njit", njit)
    monkeypatch.setattr(dn, "_NOTICE_SHOWN", [])

    @dn.cached_njit(fastmath=False)
    def f(x):
        return x + 1.0

    assert f(1.0) == 2.0 and calls == [True, False]
    assert capsys.readouterr().err.count("\n") == 1


def _numba_notes():
    """Trigger both numba notes: a block without a compiled form, and no writable cache folder."""
    numba = pytest.importorskip("numba")
    import auvcli.vehicle.dynamics_numba as dn
    from auvcli.simulate import compiled

    compiled._NOTICES.discard("block Fake has no compiled form: running the NumPy loop")
    compiled._notice("block Fake has no compiled form: running the NumPy loop")
    real = numba.njit

    def njit(**kw):
        if kw.get("cache"):
            def fail(fn):
                raise RuntimeError("cannot cache function 'f': no locator available for file 'x.py'")
            return fail
        return real(**kw)

    numba.njit = njit
    dn._NOTICE_SHOWN.clear()
    try:
        dn.cached_njit()(lambda x: x)
    finally:
        numba.njit = real


def test_numba_notes_never_precede_an_error_line(cli, one_line_error, monkeypatch):
    # issue 22 T23: a numba note was printed before the one error line (README: notes and warnings
    # are shown only when the command succeeds).
    from auvcli.errors import InfeasibleError

    def fail(*a, **k):
        _numba_notes()
        raise InfeasibleError("no trim")

    monkeypatch.setattr(importlib.import_module("auvcli.simulate.pipeline"), "run_design_and_simulate", fail)
    one_line_error(cli("simulate", "--speed", "0.75"), 3, "no trim")


def test_numba_notes_shown_after_success(cli, monkeypatch):
    pipeline = importlib.import_module("auvcli.simulate.pipeline")
    real = pipeline.run_design_and_simulate

    def run(*a, **k):
        _numba_notes()
        return real(*a, **k)

    monkeypatch.setattr(pipeline, "run_design_and_simulate", run)
    res = cli("simulate", "--speed", "0.75")
    assert res.code == 0, res.stderr
    lines = res.stderr.splitlines()
    # regression: the two notes, once each, then the config line
    assert [x.split(":")[1].strip() for x in lines] == ["note", "note", "config", "vehicle"], res.stderr
    assert "no compiled form" in lines[0] and "numba cache" in lines[1]


# ------------------------------------------------------------------ rows 8-9: signals


def _self_signal(sig):
    def fire(*a, **k):
        os.kill(os.getpid(), sig)
        for _ in range(10_000):
            pass
        raise AssertionError("the signal must interrupt")
    return fire


@pytest.mark.parametrize("command, target, attr", [
    (("simulate", "--speed", "0.75"), "auvcli.simulate.pipeline", "run_design_and_simulate"),
    (("bench", "--batches", "1", "--steps", "2"), "auvcli.benchmark.measure", "run_bench"),
    (("reproduce-paper", "--out", "RP"), "auvcli.paper.study", "run_paper_study"),
])
@pytest.mark.parametrize("sig", ["SIGTERM", "SIGINT"])
def test_sigterm_and_sigint_exit_130_one_line(cli, one_line_error, monkeypatch, tmp_path, command, target, attr,
                                              sig):
    import importlib

    monkeypatch.chdir(tmp_path)
    old = signal.signal(signal.SIGINT, signal.default_int_handler)  # a test run may start with Ctrl-C ignored
    try:
        monkeypatch.setattr(importlib.import_module(target), attr, _self_signal(getattr(signal, sig)))
        one_line_error(cli(*command), 130, "interrupted")
    finally:
        signal.signal(signal.SIGINT, old)
    assert list(tmp_path.iterdir()) == []


@pytest.mark.parametrize("interrupt", [KeyboardInterrupt, "Terminated"])
def test_interrupt_inside_an_extension_import_exits_130_one_line(cli, one_line_error, monkeypatch, interrupt):
    """A signal inside a C extension's initialisation comes back as ImportError (CI, stop 19)."""
    from auvcli.output.signals import Terminated

    exc_type = Terminated if interrupt == "Terminated" else interrupt

    def lazy_import(*a, **k):
        try:
            raise exc_type("signal")
        except KeyboardInterrupt:
            raise ImportError("initialization failed")  # noqa: B904 - what CPython does; the interrupt is the context

    monkeypatch.setattr(importlib.import_module("auvcli.simulate.pipeline"), "run_design_and_simulate", lazy_import)
    one_line_error(cli("simulate", "--speed", "0.75"), 130, "interrupted")


def test_a_real_import_error_is_not_an_interrupt(cli, monkeypatch):
    def broken(*a, **k):
        raise ImportError("no module named foo")

    monkeypatch.setattr(importlib.import_module("auvcli.simulate.pipeline"), "run_design_and_simulate", broken)
    with pytest.raises(ImportError):
        cli("simulate", "--speed", "0.75")


def test_ctrl_c_in_figure_phase_one_line(tmp_path):
    """Ctrl-C to the process group while reproduce-paper writes its report (logs, figures): one line."""
    import time

    p = subprocess.Popen([sys.executable, "-m", "auvcli", "reproduce-paper", "--out", "rp"], cwd=tmp_path,
                         stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env=_env(),
                         start_new_session=True)
    try:
        while p.poll() is None and not list(tmp_path.glob(".rp.tmp-*/provenance.json")):
            time.sleep(0.02)  # polling for a state, not a timed assertion
        time.sleep(0.3)  # the report is being written by then
        if p.poll() is None:
            os.killpg(p.pid, signal.SIGINT)
        out, err = p.communicate(timeout=600)
    finally:
        if p.poll() is None:
            os.killpg(p.pid, signal.SIGKILL)
    if p.returncode == 0:
        pytest.skip("the run finished before the signal arrived (very fast machine)")
    assert p.returncode == 130, err
    assert err == "auvcli: error: interrupted\n", err
    assert sorted(x.name for x in tmp_path.iterdir()) == [], "nothing left behind"


# ------------------------------------------------------------------ row 10: broken pipe


def test_broken_pipe_exits_141_quietly(monkeypatch):
    from auvcli.cli import main

    class Closed(io.StringIO):
        def write(self, s):
            raise BrokenPipeError(errno.EPIPE, "Broken pipe")

    err = io.StringIO()
    monkeypatch.setattr(sys, "stdout", Closed())
    monkeypatch.setattr(sys, "stderr", err)
    monkeypatch.setattr("auvcli.cli._quiet_stdout", lambda: None)
    with pytest.raises(SystemExit) as ei:
        main(["check"])
    assert ei.value.code == 141, "the shell's SIGPIPE convention, not 1 (a failed check)"
    assert err.getvalue() == ""


# ------------------------------------------------------------------ row 11: deep nesting


@pytest.mark.parametrize("text", ["a = " + "[" * 50_000 + "]" * 50_000 + "\n",
                                  "a = " + "{b = " * 3_000 + "1" + "}" * 3_000 + "\n"])
def test_deeply_nested_config_one_line(cli, one_line_error, tmp_path, text):
    f = tmp_path / "deep.toml"
    f.write_text(text)
    one_line_error(cli("trim", "--speed", "1", "--config", str(f)), 2, str(f), "nested", "64")


def test_recursion_error_is_last_resort(tmp_path, monkeypatch):
    import auvcli.config.reader as reader
    from auvcli.errors import ConfigError

    monkeypatch.setattr(reader, "_max_depth", lambda text: (0, 1))  # the pre-scan missed it
    f = tmp_path / "deep.toml"
    f.write_text("a = " + "[" * 50_000 + "]" * 50_000 + "\n")
    with pytest.raises(ConfigError, match="nesting too deep"):
        reader.load_toml(f)


# ------------------------------------------------------------------ row 12: runaway requests


def test_tiny_dt_refused_with_estimate(cli, one_line_error, tmp_path):
    cfg = _config(tmp_path, replace={"dt_s": "1e-9"})
    # analytic: 200 s / 1e-9 s = 2e11 steps > 1e9
    one_line_error(cli("simulate", "--speed", "0.75", "--config", str(cfg)), 2, "2e+11 vehicle-steps", "dt_s",
                   "max_steps")


def test_huge_trace_refused_with_estimate(cli, one_line_error, tmp_path):
    cfg = _config(tmp_path, replace={"dt_s": "1e-3", "duration_s": "1e5"})
    out = tmp_path / "x.mcap"
    # analytic: 1e8 samples x 192 B = 19.2 GB trace
    one_line_error(cli("simulate", "--speed", "0.75", "--config", str(cfg), "--out", str(out)), 2,
                   "trace 19.2 GB", "log_every", "max_trace_mb")
    assert not out.exists()


def test_bench_huge_steps_refused(cli, one_line_error):
    one_line_error(cli("bench", "--steps", "1000000000"), 2, "--steps", "max_steps")


def test_limits_are_configurable_and_large_requests_print_estimate(cli, one_line_error, tmp_path):
    cfg = _config(tmp_path, extra="\n[limits]\nmax_steps = 1000\n")
    one_line_error(cli("simulate", "--speed", "0.75", "--config", str(cfg)), 2, "4e+03 vehicle-steps",
                   "max_steps = 1e+03")
    cfg = _config(tmp_path, "c2.toml", extra="\n[limits]\nmax_steps = 20000\n")  # 4000 > 5 % of 20000
    res = cli("simulate", "--speed", "0.75", "--config", str(cfg))
    assert res.code == 0 and "large request: 4e+03 vehicle-steps" in res.stderr, res.stderr
    bad = _config(tmp_path, "c3.toml", extra="\n[limits]\nmax_stepz = 1\n")
    one_line_error(cli("trim", "--speed", "1", "--config", str(bad)), 2, "max_stepz")


def _autopilot_config(tmp_path: Path, extra: str = "") -> Path:
    """The shipped autopilot config (vehicle path made absolute) with ``extra`` appended."""
    text = (configs_dir() / "autopilot.toml").read_text().replace('file = "vehicles/',
                                                                   f'file = "{configs_dir().as_posix()}/vehicles/')
    p = tmp_path / "autopilot.toml"
    p.write_text(text + extra)
    return p


def test_follow_honours_limits_before_flying(cli, one_line_error, tmp_path):
    # issue 22 T10: follow had no guard; [limits] was ignored.
    cfg = _config(tmp_path, extra="\n[limits]\nmax_steps = 1\n")
    out = tmp_path / "mission"
    # analytic: the shipped mission, 3000 s / dt 0.05 s = 60000 steps x 2 laws = 1.2e5 vehicle-steps > 1
    one_line_error(cli("follow", "--config", str(cfg), "--out", str(out)), 2, "example.toml", "1.2e+05 vehicle-steps",
                   "60000 steps x 2 runs", "max_steps = 1", "dt_s")
    assert not out.exists(), "refused before anything is written"


def test_follow_runaway_mission_refused_with_estimate(cli, one_line_error, tmp_path):
    # issue 22 T10: a hostile mission (tiny steps, a long limit, a fine current grid, 10 000 waypoints) ran
    # for minutes and GBs; now refused by the default [limits] before the current or the loops are built.
    wps = ", ".join(f"[{100.0 * i:g}, 0, 5]" for i in range(10_000))
    m = tmp_path / "big.toml"
    m.write_text(f"[mission]\nwaypoints = [{wps}]\nspeed_mps = 1.5\nduration_limit_s = 1e6\n"
                 "[mission.current]\nkind = \"gauss-markov\"\nsample_dt_s = 1e-9\n"
                 "[mission.autopilot]\ndt_s = 1e-6\n")
    out = tmp_path / "mission"
    # analytic: 1e6 s / 1e-6 s = 1e12 steps x 2 laws = 2e12 vehicle-steps; current 1e15 samples x 96 B
    res = cli("follow", "--mission", str(m), "--out", str(out))
    one_line_error(res, 2, "big.toml", "2e+12 vehicle-steps", "max_steps", "max_trace_mb", "sample_dt_s")
    assert not out.exists()


@pytest.mark.parametrize("cmd, args, mb, hint", [
    # analytic: 1000 samples x 3 laws x 1.7 kB a results row ~ 5.1 MB, + 2 figures at 100 dpi 0.3 MB; the figures
    # are < 10 % of it: the hint names --samples, not --format / --dpi (trial #19: they made no difference)
    ("montecarlo", ["--samples", "1000"], "5.4 MB", "fewer --samples, or raise"),
    # analytic: 2 figures as PNG at 1000 dpi: 2 x 150 kB x 10^2 = 30 MB, + 3000 rows 5.1 MB
    ("montecarlo", ["--samples", "1000", "--dpi", "1000"], "35.1 MB", "--dpi"),
    ("sweep", [], "MB", "--dpi"),
    ("follow", ["--format", "png,svg,pdf", "--dpi", "1200"], "MB", "--dpi"),
])
def test_report_commands_honour_max_output_mb(cli, one_line_error, tmp_path, cmd, args, mb, hint):
    """issue 22 T10 (found again by a new-user trial): montecarlo and sweep wrote 4.9 / 1 MB past
    `max_output_mb = 0.01` (only the logs were estimated), and follow's estimate left out its
    figures (9 MB estimated, 15 MB written at 1200 dpi): the tables and figures count too. The line names the
    key and the value that would let the request through (trial #19)."""
    cfg = _config(tmp_path, extra="\n[limits]\nmax_output_mb = 0.01\n")
    out = tmp_path / "o"
    res = cli(cmd, "--config", str(cfg), "--out", str(out), *args)
    one_line_error(res, 2, "max_output_mb = 0.01", f"output {mb}" if mb != "MB" else "output", hint,
                   "or raise the limit: max_output_mb = ")
    assert not out.exists(), "refused before anything is written"


def test_autopilot_honours_limits(cli, one_line_error, tmp_path):
    cfg = _autopilot_config(tmp_path, "\n[limits]\nmax_steps = 1\n")
    out = tmp_path / "ap"
    one_line_error(cli("autopilot", "--config", str(cfg), "--out", str(out)), 2, "vehicle-steps", "max_steps = 1")
    assert not out.exists()


def test_check_honours_limits(cli, one_line_error, tmp_path):
    # issue 22 T10: `check` flew the [simulation] manoeuvre (eq. 22 on the model) without a guard.
    cfg = _config(tmp_path, extra="\n[limits]\nmax_steps = 1\n")
    # analytic: 200 s / 0.05 s = 4000 steps x 2 paper speeds = 8e3 vehicle-steps > 1
    one_line_error(cli("check", "--config", str(cfg)), 2, "8e+03 vehicle-steps", "max_steps = 1", "--quick")
    assert cli("check", "--quick", "--config", str(cfg)).code in (0, 1), "--quick flies nothing: not refused"


@pytest.mark.parametrize("address, needle", [("bogus", "port"), ("http://127.0.0.1:8787", "dashboard"),
                                             ("tcp://127.0.0.1:0", "1 .. 65535")])
def test_scheduler_address_refused_at_once(tmp_path, address, needle):
    # issue 22 T17: a malformed address was "tried" (timeout), then Client.__del__ printed a traceback.
    pytest.importorskip("distributed")
    r = _run(["montecarlo", "--samples", "3", "--scheduler", address, "--timeout-s", "30", "--out",
              str(tmp_path / "mc")], timeout=120)
    assert r.returncode == 2, r.stderr
    assert r.stdout == "" and r.stderr.count("\n") == 1, r.stderr  # nothing after the one line
    assert "--scheduler" in r.stderr and needle in r.stderr and "no answer" not in r.stderr, r.stderr
    assert list(tmp_path.iterdir()) == []


# ------------------------------------------------------------------ row 13: long --out names


def test_out_name_too_long_is_usage_error(cli, one_line_error, tmp_path):
    one_line_error(cli("simulate", "--speed", "0.75", "--out", str(tmp_path / ("x" * 300))), 2, "--out",
                   "bytes long")
    one_line_error(cli("sweep", "--speeds", "0.75,1.5", "--out", str(tmp_path / ("x" * 300))), 2, "--out",
                   "bytes long")
    assert list(tmp_path.iterdir()) == []


def test_out_name_of_240_chars_works(cli, tmp_path):
    out = tmp_path / ("x" * 236 + ".mcap")
    res = cli("simulate", "--speed", "0.75", "--out", str(out))
    assert res.code == 0, res.stderr
    assert sorted(p.name for p in tmp_path.iterdir()) == [out.name]


# ------------------------------------------------------------------ row 14: poles


def test_huge_distinct_poles_clean_message(cli, one_line_error):
    res = cli("design", "--speed", "1.5", "--poles", "0,-1e308,-1.5e308")
    one_line_error(res, 2, "poles")
    assert "distinct" not in res.stderr, "they are distinct"


def test_linear_plant_fast_poles_no_warnings(cli, tmp_path):
    cfg = _config(tmp_path, replace={"poles": "[0.0, -1000.0, -1001.0]"})
    res = cli("simulate", "--speed", "0.75", "--plant", "linear", "--config", str(cfg))
    assert "Warning" not in res.stderr, res.stderr
    assert res.code == 0 or res.stderr.count("\n") == 1, res.stderr


# ------------------------------------------------------------------ row 17: digits


def test_trim_limit_message_shows_the_excess(cli, one_line_error):
    # regression: 1.885 m/s needs ~1500.04 rpm (vehicle data's limit 1500 rpm)
    res = cli("trim", "--speed", "1.885")
    one_line_error(res, 3, "rpm limit")
    import re

    need, lim = re.search(r"need ([0-9.]+) rpm > ([0-9.]+) rpm", res.stderr).groups()
    assert float(need) > float(lim), res.stderr


# ------------------------------------------------------------------ row 18: odd environments


def test_config_error_with_stderr_closed_still_exit_2(tmp_path):
    f = tmp_path / "bad.toml"
    f.write_text("[nope]\n")
    r = _run(["trim", "--speed", "1", "--config", str(f)], "2>&-")
    assert r.returncode == 2


def test_stdout_closed_is_exit_1(tmp_path):
    r = _run(["trim", "--speed", "1.5"], ">&-")
    assert r.returncode == 1, r.stderr
    assert r.stderr.count("\n") == 1 and "standard output is closed" in r.stderr


def test_empty_config_path_names_the_option(cli, one_line_error):
    one_line_error(cli("trim", "--speed", "1", "--config", ""), 2, "--config")


def test_config_with_utf8_bom_is_accepted(cli, tmp_path):
    plain = _config(tmp_path)
    bom = tmp_path / "bom.toml"
    bom.write_bytes(b"\xef\xbb\xbf" + plain.read_bytes())
    a = cli("trim", "--speed", "1.5", "--json", "--config", str(plain))
    b = cli("trim", "--speed", "1.5", "--json", "--config", str(bom))
    # issue 16, 22: the lines naming the config and its vehicle file only
    assert b.code == 0 and b.stderr.splitlines()[0] == f"auvcli: config: {bom} (named with --config)", b.stderr
    assert b.stderr.count("\n") == 2 and "auvcli: vehicle: " in b.stderr, b.stderr
    assert a.stdout == b.stdout


def test_read_only_home_gives_no_matplotlib_warnings(tmp_path):
    code = ("from auvcli.cli import _writable_config_dirs; _writable_config_dirs()\n"
            "import matplotlib; matplotlib.use('Agg'); import matplotlib.pyplot as plt; "
            "fig = plt.figure(); fig.savefig('/dev/null', format='png')")
    env = {k: v for k, v in _env().items() if k not in ("MPLCONFIGDIR", "XDG_CONFIG_HOME", "XDG_CACHE_HOME")}
    env["HOME"] = "/proc/no-home"  # cannot be created, even by root
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, env=env)
    assert r.returncode == 0, r.stderr
    assert "matplotlib" not in r.stderr.lower() and "warning" not in r.stderr.lower(), r.stderr


@pytest.mark.parametrize("args", [("trim", "--speed", "０.７５"), ("trim", "--speed", "0.75")])
def test_full_width_speed_accepted(cli, args):
    res = cli(*args, "--json")
    assert res.code == 0 and '"speed' in res.stdout, res.stderr


def test_full_width_speed_grid_same_as_ascii():
    from auvcli.cli import normalize_arg
    from auvcli.speedgrid import parse_speed_grid

    assert normalize_arg("0.5:２") == "0.5:2" and normalize_arg("０.７５") == "0.75"
    assert normalize_arg("ｒｅｐｏｒｔ") == "ｒｅｐｏｒｔ", "file names are left alone"
    assert parse_speed_grid("0.5:２").tolist() == parse_speed_grid("0.5:2").tolist()
    assert parse_speed_grid("０.７５，１.５").tolist() == [0.75, 1.5]


def _before_the_handler(err: str) -> bool:
    """True when a traceback shows the signal arrived before auvcli installed its handler: no
    frame of the package's code, except ``auvcli/__init__.py`` above its ``early_signals()`` call
    and ``auvcli/_early.py`` itself (the interpreter's start-up and the import machinery finding
    the package are out of reach of any code of ours)."""
    import re

    import auvcli

    pkg = os.path.dirname(auvcli.__file__)
    init = os.path.join(pkg, "__init__.py")
    with open(init, encoding="utf-8") as fh:
        call = next(i for i, ln in enumerate(fh, 1) if ln.startswith("_early.early_signals()"))
    frames = re.findall(r'File "([^"]+)", line (\d+)', err)
    if not frames:
        return False
    for path, line in frames:
        path = os.path.normpath(path)
        if not path.startswith(pkg + os.sep):
            continue  # the console script, runpy, the standard library
        if path == os.path.join(pkg, "_early.py") or (path == init and int(line) <= call):
            continue
        return False
    return True


def _cpu_s(pid: int) -> float:
    """CPU seconds a running process has used so far (Linux /proc)."""
    fields = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()
    return (int(fields[11]) + int(fields[12])) / os.sysconf("SC_CLK_TCK")


@pytest.mark.parametrize("sig", ["SIGINT", "SIGTERM"])
def test_signal_stops_a_long_compiled_run_at_once(tmp_path, sig):
    """issue 22 T11: a Ctrl-C or SIGTERM while the compiled loop flies was acted on only when the run
    ended (here 1e9 steps, about an hour); the loop now looks at a stop flag every 1024 steps.
    The signal is sent once the run has used more CPU than a whole short `simulate` (imports,
    design, compiled-code load), so it lands in the flight; no time is asserted, the timeout is a
    hang guard (the undisturbed run is ~30x longer)."""
    import resource
    import time

    pytest.importorskip("numba")
    if not Path("/proc/self/stat").exists():
        pytest.skip("needs /proc")
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    ref = subprocess.run([sys.executable, "-m", "auvcli", "simulate", "--speed", "0.75"], capture_output=True,
                         text=True, env=_env(), timeout=600)
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    assert ref.returncode == 0, ref.stderr
    ref_cpu = (after.ru_utime + after.ru_stime) - (before.ru_utime + before.ru_stime)
    # analytic: 1e5 s / 1e-4 s = 1e9 steps (below 5 % of max_steps: no estimate line); log_every keeps the trace small
    cfg = _config(tmp_path, replace={"duration_s": "1e5", "dt_s": "1e-4\nlog_every = 100000"},
                  extra="\n[limits]\nmax_steps = 1e12\n")
    out = tmp_path / "long.mcap"
    p = subprocess.Popen([sys.executable, "-m", "auvcli", "simulate", "--speed", "0.75", "--config", str(cfg),
                          "--out", str(out)], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env=_env())
    try:
        while p.poll() is None and _cpu_s(p.pid) < ref_cpu + 1.0:
            time.sleep(0.05)  # polling for a state (the run is flying), not a timed assertion
        assert p.poll() is None, p.communicate()
        p.send_signal(getattr(signal, sig))
        stdout, stderr = p.communicate(timeout=300)
    finally:
        if p.poll() is None:
            p.kill()
            p.communicate()
    assert p.returncode == 130, stderr[-2000:]
    assert stderr == "auvcli: error: interrupted\n" and stdout == "", (stdout, stderr)
    assert not out.exists() and sorted(x.name for x in tmp_path.iterdir()) == ["c.toml"], "nothing written"


def test_dask_workers_of_the_program_ignore_ctrl_c(tmp_path):
    """issue 22 T23: Ctrl-C reaches the whole process group, and each Dask worker (a spawned process
    that re-imports the program with its argv) printed its own "auvcli: error: interrupted". A
    process the program starts through multiprocessing is not the program: no handler of its own,
    Ctrl-C ignored (the program stops it)."""
    prog = tmp_path / "auvcli"  # the program's name, as the console script
    prog.write_text("import signal\n"
                    "from auvcli import _early\n\n\n"
                    "def probe():\n"
                    "    return _early.PROGRAM, signal.getsignal(signal.SIGINT) == signal.SIG_IGN\n\n\n"
                    "if __name__ == '__main__':\n"
                    "    import multiprocessing as mp\n"
                    "    with mp.get_context('spawn').Pool(1) as pool:\n"
                    "        print(_early.PROGRAM, pool.apply(probe))\n")
    r = subprocess.run([sys.executable, str(prog), "montecarlo"], capture_output=True, text=True, env=_env(),
                       timeout=300)
    assert r.returncode == 0, r.stderr
    # analytic: the parent is the program; the spawned child is not, and ignores SIGINT
    assert r.stdout.split("\n")[0] == "True (False, True)", r.stdout


@pytest.mark.parametrize("prog", ["module", "console-script"])
def test_ctrl_c_at_any_moment_of_loading_exits_130_one_line(prog):
    """Ctrl-C to the real program at moments spread over loading the modules and running: exit 130,
    exactly one line (a KeyboardInterrupt inside a library's import used to print a traceback, or
    end the process by SIGINT after the line). The first ~20 ms of the interpreter's own start-up,
    before auvcli's code runs, are out of reach (not tried)."""
    import shutil
    import time

    exe = shutil.which("auvcli", path=os.path.dirname(sys.executable))
    if prog == "console-script" and exe is None:
        pytest.skip("no auvcli console script next to the interpreter")
    cmd = ([sys.executable, "-m", "auvcli"] if prog == "module" else [exe]) + ["simulate", "--speed", "0.75"]
    interrupted = 0
    for delay in (0.15, 0.3, 0.5, 0.8, 1.2, 1.8):
        p = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env=_env())
        time.sleep(delay)  # not a timed assertion: any moment of the run must give the same outcome
        if p.poll() is not None:
            continue
        p.send_signal(signal.SIGINT)
        out, err = p.communicate(timeout=600)
        if p.returncode != 130 and _before_the_handler(err):
            continue  # a busy machine: the signal came while the interpreter itself started (out of reach)
        if p.returncode == 0 and "final heading error" in out and err.startswith("auvcli: config:"):
            continue  # the command had finished (its output complete): a late signal is ignored, by design
        assert p.returncode == 130, (delay, p.returncode, err[-3000:])
        assert err == "auvcli: error: interrupted\n", (delay, err[-3000:])
        interrupted += 1
    assert interrupted, "no moment interrupted the command"


@pytest.mark.parametrize("sig", ["SIGINT", "SIGTERM"])
def test_signal_after_the_command_finished_keeps_its_status(sig):
    """A Ctrl-C or SIGTERM that lands after the command has finished (its output complete: here in
    the final config line) leaves the status 0 and no traceback (it used to end the process by
    the signal after a complete report)."""
    code = ("import os, signal, sys; sys.argv = ['auvcli', 'trim', '--speed', '0.75']\n"
            "import auvcli.cli as c\n"
            f"c.announce_config = lambda: os.kill(os.getpid(), signal.{sig})\n"
            "c.main(sys.argv[1:])")
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, env=_env())
    assert r.returncode == 0, (r.returncode, r.stderr[-2000:])
    assert r.stderr == "", r.stderr[-2000:]
    assert "0.75" in r.stdout


def test_sigterm_while_loading_exits_130_one_line():
    """SIGTERM to the real program, early (while modules load) or late (while it computes): exit
    130 with one line; a SIGTERM after the command has finished (its output complete) is ignored,
    so the status is the command's own 0 and the output is the whole result.

    The moments are placed from one undisturbed run's length (no timing is asserted): the late
    one at half of it. A host that suddenly runs twice as fast can still let it land after the
    command has finished, which must then be that complete, successful outcome (regression: CI
    saw exactly that at a fixed 4 s and the test called it a failure). At least one of the two
    must interrupt the command, so a SIGTERM that is ignored fails the test.
    """
    import time

    argv = [sys.executable, "-m", "auvcli", "simulate", "--speed", "0.75"]
    t0 = time.monotonic()
    ref = subprocess.run(argv, capture_output=True, text=True, env=_env(), timeout=600)
    length = time.monotonic() - t0
    assert ref.returncode == 0 and ref.stdout, ref.stderr
    interrupted = 0
    for delay in sorted({round(0.5 * length, 2), 0.8, max(1.5, 0.5 * length)}):  # a quick host: mid-run too
        p = subprocess.Popen(argv, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env=_env())
        time.sleep(delay)  # not a timed assertion: any moment of the run must give one of the two outcomes
        if p.poll() is not None:
            p.communicate()
            continue
        p.send_signal(signal.SIGTERM)
        out, err = p.communicate(timeout=600)
        if delay < 1 and p.returncode == -signal.SIGTERM and not err:
            continue  # a very busy machine: SIGTERM came before the interpreter reached auvcli (out of reach)
        if p.returncode == 0:  # the command had finished: the complete result, the config line only
            assert (out, err) == (ref.stdout, ref.stderr), (delay, err)
            continue
        assert p.returncode == 130, (delay, p.returncode, err)
        assert err == "auvcli: error: interrupted\n", err
        assert out == "", out  # nothing half-printed
        interrupted += 1
    assert interrupted >= 1, f"no SIGTERM interrupted the command (an undisturbed run took {length:.1f} s)"


@pytest.mark.parametrize("argv0, orig, expected", [
    ("-m", ["python", "-m", "auvcli", "simulate"], True),  # python -m auvcli, while runpy imports the package
    ("-m", ["python", "-X", "importtime", "-mauvcli"], True),
    ("-m", ["python", "-m", "pytest"], False),
    ("/venv/bin/auvcli", ["/venv/bin/python", "/venv/bin/auvcli", "check"], True),
    ("/work/auvcli/__main__.py", ["python", "-m", "auvcli"], True),
    ("-c", ["python", "-c", "import auvcli"], False),
    ("/x/myscript.py", ["python", "/x/myscript.py"], False),
])
def test_program_detection(monkeypatch, argv0, orig, expected):
    """The early Ctrl-C handler is installed for the program in both forms and never for a
    library user (regression: ``python -m auvcli`` has argv[0] == '-m' while the package loads)."""
    from auvcli import _early

    monkeypatch.setattr(sys, "argv", [argv0, "x"])
    monkeypatch.setattr(sys, "orig_argv", orig)
    assert _early._as_program() is expected


def test_module_run_installs_the_early_handler_before_the_cli_loads():
    """In ``python -m auvcli``, importing the package (before auvcli.cli) already holds Ctrl-C."""
    code = ("import runpy, signal, sys; sys.argv = ['-m']; "
            "sys.orig_argv = [sys.executable, '-m', 'auvcli']; import auvcli, auvcli._early as e; "
            "print(signal.getsignal(signal.SIGINT) is e.early_bye, 'auvcli.cli' in sys.modules)")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, env=_env(), timeout=120)
    assert out.stdout.split() == ["True", "False"], out.stderr


@pytest.mark.parametrize("kind", ["KeyboardInterrupt", "Terminated"])
def test_interrupt_swallowed_by_a_c_callback_still_stops_the_command(kind):
    """A Ctrl-C / SIGTERM whose handler ran inside a C callback (numba's cache loader calls one
    through ctypes: seen as a flaky SIGTERM test, 2 runs in 10) cannot raise out of it; CPython
    printed "Exception ignored on calling ctypes callback function" and the command went on to
    exit 0. The signal now comes again once the callback has returned: exit 130, one line."""
    code = (
        "import ctypes, sys, time\n"
        "sys.argv = ['auvcli', 'trim', '--speed', '0.75']\n"
        "import auvcli.cli as c\n"
        "import auvcli.cli.cmd_trim as ct\n"
        "from auvcli.output.signals import Terminated\n"
        "real = ct.trim\n"
        "def boom():\n"
        f"    raise {kind}('the signal landed inside a C callback')\n"
        "cb = ctypes.CFUNCTYPE(None)(boom)\n"
        "def trim(*a, **k):\n"
        "    cb()  # swallowed by ctypes: the command goes on\n"
        "    for _ in range(1000):\n"
        "        time.sleep(0.01)  # 10 s of work, far longer than the redelivery\n"
        "    return real(*a, **k)\n"
        "ct.trim = trim\n"
        "c.main(sys.argv[1:])\n")
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, env=_env(), timeout=600)
    assert r.returncode == 130, (r.returncode, r.stderr[-2000:])
    assert r.stderr == "auvcli: error: interrupted\n", r.stderr[-2000:]
    assert r.stdout == ""
