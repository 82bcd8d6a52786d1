"""Resource guards: estimate a request's size before any work, print it when large, refuse it past the limits.

A command computes an :class:`Estimate` (vehicle-steps, trace memory, output size) from its
config and options and passes it to :func:`check`, with the ``[limits]`` section
(:mod:`auvcli.config.sections.limits`) and a hint naming the options that lower it. Above a
limit the request is refused (:class:`~auvcli.errors.UsageError`, exit 2) with the estimate;
above 5 % of a limit the estimate is printed on stderr and the work starts.

The per-sample sizes below are upper bounds of the recorded trace (state, controls,
reference and time, float64, with the engine's working copies), and measured sizes (with ~10 % to
spare) of what auvcli writes: an MCAP log per recorded sample (compressed chunks), a run's CSV
table per row, a Monte Carlo results.csv row.
"""

from __future__ import annotations

import dataclasses
import math
import sys

from auvcli.errors import UsageError

#: Bytes of trace memory per recorded sample and run (24 float64 values).
TRACE_BYTES_PER_SAMPLE = 24 * 8
#: Bytes of a run's MCAP log per recorded sample (five JSON messages in compressed chunks: /state, /control,
#: /reference, /tf, /vehicle/pose; measured 301 B on a 20000 s 6-DOF simulate log, 354-362 B on the
#: paper's 200 s logs with their metadata).
LOG_BYTES_PER_SAMPLE = 400
#: Bytes of a run's CSV table (simulate --out FOLDER: run.csv) per row (measured 422 B, 6-DOF, 23 columns).
CSV_BYTES_PER_ROW = 470
#: Bytes per step and run of a mission's full-rate probe (5 float64), held twice while joined.
MISSION_PROBE_BYTES = 2 * 5 * 8
#: Bytes of a mission's MCAP log per recorded sample (more topics' fields; measured 496 B on the example mission).
MISSION_LOG_BYTES_PER_SAMPLE = 550
#: Bytes per sample and mission of a current series with its working arrays (12 float64).
CURRENT_BYTES_PER_SAMPLE = 12 * 8
#: A request above this share of a limit is printed before the work starts.
NOTICE_FRACTION = 0.05


@dataclasses.dataclass(frozen=True)
class Estimate:
    """Size of a request, before any work.

    Attributes
    ----------
    steps : float
        Vehicle-steps: RK4 steps per run times runs.
    trace_bytes : float
        Memory of the recorded trace (0 without one).
    output_bytes : float
        Size of the logs / files written (0 when nothing is written).
    detail : str
        How the numbers arise, e.g. ``"200 s / dt 0.05 s = 4000 steps x 4 runs"``.
    figure_bytes : float
        The figures' part of ``output_bytes`` (a hint names --format / --dpi only where they matter).
    """

    steps: float
    trace_bytes: float = 0.0
    output_bytes: float = 0.0
    detail: str = ""
    figure_bytes: float = 0.0

    def text(self) -> str:
        """One phrase: ``"4e+03 vehicle-steps (...), trace 1.2 MB, output 3 MB"``."""
        parts = [f"{self.steps:.3g} vehicle-steps" + (f" ({self.detail})" if self.detail else "")]
        if self.trace_bytes:
            parts.append(f"trace {_mb(self.trace_bytes)}")
        if self.output_bytes:
            parts.append(f"output {_mb(self.output_bytes)}")
        return ", ".join(parts)


def _mb(n: float) -> str:
    return f"{n / 1e9:.3g} GB" if n >= 1e9 else f"{n / 1e6:.3g} MB"


def steps_per_run(duration: float, dt: float) -> float:
    """RK4 steps of one run of ``duration`` s at step ``dt`` s (a float: may be astronomically large)."""
    return float(math.ceil(duration / dt - 1e-9)) if duration / dt < 1e18 else duration / dt


def run_estimate(duration: float, dt: float, runs: int, *, every: float = 1, trace: bool = False, logs: int = 0,
                 log_bytes_per_sample: float = LOG_BYTES_PER_SAMPLE, full_rate_bytes: float = 0.0,
                 extra_bytes: float = 0.0, dt_key: str = "dt_s", tables: int = 0) -> Estimate:
    """The size of ``runs`` closed-loop runs of ``duration`` s at step ``dt`` s (every command's estimate).

    Parameters
    ----------
    duration, dt : float
        Length and step of each run, s.
    runs : int
        Vehicles simulated.
    every : float
        The trace and the logs keep every ``every``-th sample.
    trace : bool
        Whether a trace is recorded (every ``every``-th sample of every run).
    logs : int
        MCAP logs written (one run each).
    log_bytes_per_sample : float
        Bytes of one log per recorded sample.
    full_rate_bytes : float
        Memory per step and run of what is kept at every step (e.g. a mission's error probe).
    extra_bytes : float
        Further memory of the request (e.g. a current series), bytes.
    dt_key : str
        Name of the step's config key in the detail.
    tables : int
        Per-sample CSV tables written (one run each, :data:`CSV_BYTES_PER_ROW` a row).

    Returns
    -------
    Estimate
    """
    n = steps_per_run(duration, dt)
    samples = n / max(1.0, float(every)) + 1
    detail = f"{duration:g} s / {dt_key} {dt:g} = {n:.6g} steps x {runs} run{'s' if runs != 1 else ''}"
    mem = (samples * TRACE_BYTES_PER_SAMPLE if trace else 0.0) * runs + (n + 1) * runs * full_rate_bytes
    out = samples * (logs * log_bytes_per_sample + tables * CSV_BYTES_PER_ROW)
    return Estimate(steps=n * runs, trace_bytes=mem + extra_bytes, output_bytes=out, detail=detail)


#: Bytes of one figure per format at 100 dpi (measured on the shipped reports: PNG 45-135 kB);
#: a PNG grows with the square of the dpi, vector formats do not.
FIGURE_BYTES = {"png": 150e3, "svg": 400e3, "pdf": 150e3}
#: Bytes of one row of a per-run table (Monte Carlo results.csv: measured 1.55-1.6 kB a row, 115 columns).
TABLE_ROW_BYTES = 1700.0


def with_report(est: Estimate, *, rows: int = 0, figures: int = 0, formats: tuple[str, ...] | list[str] = ("png",),
                dpi: float | None = None) -> Estimate:
    """``est`` plus the report a command writes: per-run table rows and figures in ``formats``.

    Parameters
    ----------
    est : Estimate
        The flight's estimate.
    rows : int
        Rows of the per-run tables.
    figures : int
        Figures drawn, each written once per format.
    formats : sequence of str
        ``png``, ``svg``, ``pdf``.
    dpi : float, optional
        PNG resolution (default 100).

    Returns
    -------
    Estimate
    """
    scale = (float(dpi or 100.0) / 100.0) ** 2
    per_figure = sum(FIGURE_BYTES.get(f, 400e3) * (scale if f == "png" else 1.0) for f in formats)
    return dataclasses.replace(est, output_bytes=est.output_bytes + rows * TABLE_ROW_BYTES + figures * per_figure,
                               figure_bytes=est.figure_bytes + figures * per_figure)


def simulation_estimate(sim, runs: int, *, trace: bool = False, logs: int = 0, tables: int = 0) -> Estimate:
    """The size of ``runs`` closed-loop runs of a ``[simulation]`` section.

    Parameters
    ----------
    sim : SimulationSection
        Duration, step and ``log_every`` of the runs.
    runs : int
        Vehicles simulated (the batch).
    trace : bool
        Whether a trace is recorded (every ``log_every``-th sample of every run).
    logs : int
        MCAP logs written (one run each).
    tables : int
        CSV tables of the logged samples written (one run each).

    Returns
    -------
    Estimate
    """
    return run_estimate(sim.duration, sim.dt, runs, every=int(getattr(sim, "log_every", 1)), trace=trace, logs=logs,
                        tables=tables)


def mission_estimate(missions, laws: int) -> Estimate:
    """The size of ``auvcli follow``: every mission flown by each of ``laws`` autopilots.

    Counts the full-rate mission probe (cross-track, vertical-track, leg and both fins per step,
    held twice while the laws' results are joined), the decimated trace, the current series of
    every mission (on its ``sample_dt_s`` grid, with the random walk's working arrays) and one
    MCAP log per law (the auvcli and the Foxglove topics).

    Parameters
    ----------
    missions : sequence of MissionSpec
        One batch (they share ``[mission.autopilot]``).
    laws : int
        Autopilots flown over the batch.

    Returns
    -------
    Estimate
    """
    ap = missions[0].autopilot
    duration = max(m.duration_limit for m in missions)
    samples_cur = duration / min(m.current.sample_dt for m in missions) + 2
    return run_estimate(duration, ap.dt, len(missions) * laws, every=ap.record_every / ap.dt, trace=True, logs=laws,
                        log_bytes_per_sample=MISSION_LOG_BYTES_PER_SAMPLE, full_rate_bytes=MISSION_PROBE_BYTES,
                        extra_bytes=samples_cur * len(missions) * CURRENT_BYTES_PER_SAMPLE,
                        dt_key="[mission.autopilot] dt_s")


def check(est: Estimate, limits, *, lower: str, where: str = "") -> None:
    """Refuse ``est`` past ``limits`` (exit 2), print it when large; return quietly otherwise.

    Parameters
    ----------
    est : Estimate
        The request's size.
    limits : LimitsSection
        The ``[limits]`` section.
    lower : str
        What lowers the request, e.g. ``"a larger [simulation] dt_s, a shorter duration_s"``.
    where : str
        Prefix naming the config file or command, e.g. ``"configs/paper.toml: "``.

    Raises
    ------
    UsageError
        When an estimate is above its limit.
    """
    over, keys = [], []
    if est.steps > limits.max_steps:
        over.append(f"{est.steps:.3g} vehicle-steps > [limits] max_steps = {limits.max_steps:.3g}")
        keys.append(f"max_steps = {_above(est.steps):g}")
    if est.trace_bytes > limits.max_trace_bytes:
        over.append(f"trace {_mb(est.trace_bytes)} > [limits] max_trace_mb = {limits.max_trace_bytes / 1e6:g}")
        keys.append(f"max_trace_mb = {_above(est.trace_bytes / 1e6):g}")
    if est.output_bytes > limits.max_output_bytes:
        over.append(f"output {_mb(est.output_bytes)} > [limits] max_output_mb = {limits.max_output_bytes / 1e6:g}")
        keys.append(f"max_output_mb = {_above(est.output_bytes / 1e6):g}")
    if over:
        raise UsageError(f"{where}request too large: {'; '.join(over)} (estimate: {est.text()}); lower it with "
                         f"{lower}, or raise the limit: {', '.join(keys)} in a [limits] section of the config")
    big = (est.steps > NOTICE_FRACTION * limits.max_steps
           or est.trace_bytes > NOTICE_FRACTION * limits.max_trace_bytes
           or est.output_bytes > NOTICE_FRACTION * limits.max_output_bytes)
    if big:
        try:
            sys.stderr.write(f"auvcli: large request: {est.text()}\n")
            sys.stderr.flush()
        except (OSError, ValueError, AttributeError):
            pass


def figures_matter(est: Estimate) -> bool:
    """Whether the figures are a tenth or more of ``est``'s output (else --format / --dpi change little)."""
    return est.figure_bytes >= 0.1 * est.output_bytes > 0


def _above(x: float) -> float:
    """``x`` rounded up to 3 significant digits (a limit that lets the estimate through)."""
    e = 10.0 ** (math.floor(math.log10(x)) - 2) if x > 0 else 1.0
    return math.ceil(x / e) * e


# --- argument checks shared by the CLI options and the Python API (one message for both) ---


def check_speed(value: float, name: str = "--speed") -> float:
    """A speed in m/s: a finite number > 0, else a usage error naming ``name``.

    Parameters
    ----------
    value : float
    name : str
        The option or argument, e.g. ``--speed`` (CLI) or ``speed`` (API).

    Returns
    -------
    float
    """
    try:
        v = float(value)
    except (TypeError, ValueError):
        v = math.nan
    if isinstance(value, bool) or not math.isfinite(v) or v <= 0:
        raise UsageError(f"{name}: value {value!r} not allowed: must be a finite number > 0 (m/s)")
    return v


def check_choice(value: str, name: str, choices: tuple[str, ...]) -> str:
    """A string that must be one of ``choices``, else a usage error naming ``name``.

    Parameters
    ----------
    value : str
    name : str
        The option or argument.
    choices : tuple of str

    Returns
    -------
    str
    """
    if not isinstance(value, str) or value not in choices:
        raise UsageError(f"{name}: value {value!r} not allowed: choose one of {', '.join(choices)}")
    return value


def check_int(value: int, name: str, lo: int, hi: int, *, hi_text: str | None = None) -> int:
    """An integer in ``lo .. hi`` (a bool or a float such as 2.5 is refused, never truncated).

    Parameters
    ----------
    value : int
    name : str
        The option or argument, e.g. ``--samples`` or ``samples``.
    lo, hi : int
        Allowed range, inclusive.
    hi_text : str, optional
        How ``hi`` is written in the message (e.g. ``"2**63 - 1"``).

    Returns
    -------
    int
    """
    import numbers

    allowed = f"{lo} .. {hi if hi_text is None else hi_text}"
    if isinstance(value, bool) or not isinstance(value, numbers.Integral):
        raise UsageError(f"{name}: value {value!r} not allowed: must be an integer {allowed}")
    if not lo <= int(value) <= hi:
        raise UsageError(f"{name}: value {value} not allowed: must be {allowed}")
    return int(value)
