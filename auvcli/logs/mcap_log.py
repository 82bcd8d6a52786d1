"""Write and read one simulated run as an MCAP file (JSON encoding, JSON Schemas).

Layout of a file (one run):

============== ==========================================================================
topic          message fields (SI; rad, m/s, rad/s, m)
============== ==========================================================================
/state         the plant state by name (u v w p q r x y z phi theta psi; v r psi for the
               linear yaw model)
/control       rudder_command (law output before saturation), rudder_actual (applied), sigma,
               sat (sat(sigma/phi): tanh, sign, or 0 for the linear law), heading_error
/reference     heading_command (psi_d)
/tf            Foxglove frame transforms world -> ned -> auv (:mod:`auvcli.logs.foxglove`;
               the 6-DOF plant only: the linear yaw model has no position)
/vehicle/pose  Foxglove pose of the vehicle in ``ned`` (6-DOF plant only)
============== ==========================================================================

Every message has ``log_time = publish_time`` = the configured epoch plus the sample time,
in integer nanoseconds since 1970 (``[simulation] log_epoch_utc``, default
``2026-01-01T00:00:00Z``: the same config gives the same bytes), and its index in its topic
as ``sequence``. Floats are written with Python's shortest round-trip representation, so
:func:`read_run` gives back every sample bit for bit. The resolved configuration and the
run's metrics are stored as MCAP metadata records (each value a JSON text). The file is
written to a temporary sibling and renamed into place at the end (nothing half-written). It
opens in Foxglove (plot ``/control.rudder_actual`` etc.; the 3D panel shows the vehicle).
:func:`auvcli.logs.mcap_writer.write_interleaved` is the one MCAP writer of every auvcli log
(these runs and the mission logs of :mod:`auvcli.report.mission_report`).
"""

from __future__ import annotations

import dataclasses
import datetime as _dt
import json
import os
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from auvcli.logs.foxglove import Topic, float_tokens
from auvcli.logs.mcap_writer import write_interleaved
from auvcli.output.atomic import atomic_file
from auvcli.simulate.result import SimResult

CONTROL_FIELDS = ("rudder_command", "rudder_actual", "sigma", "sat", "heading_error")
REFERENCE_FIELDS = ("heading_command",)
#: JSON Schema ``description`` of every field: meaning, unit and frame (shown by Foxglove).
FIELD_DESCRIPTIONS: dict[str, str] = {
    "u": "surge velocity relative to the ground, m/s, body frame (x forward)",
    "v": "sway velocity, m/s, body frame (y starboard); relative to the ground (the yaw feedback may use "
         "the velocity relative to the water, see [simulation] sway_reference)",
    "w": "heave velocity relative to the ground, m/s, body frame (z down)",
    "p": "roll rate, rad/s, body frame",
    "q": "pitch rate, rad/s, body frame",
    "r": "yaw rate, rad/s, body frame",
    "x": "north position, m, NED frame",
    "y": "east position, m, NED frame",
    "z": "down position (depth), m, NED frame",
    "phi": "roll angle (Euler, zyx), rad",
    "theta": "pitch angle (Euler, zyx), rad",
    "psi": "heading / yaw angle (Euler, zyx) from north, rad",
    "rudder_command": "rudder command of the law before saturation, rad (positive per the vehicle data file)",
    "rudder_actual": "rudder deflection applied to the plant (after saturation and lag), rad",
    "sigma": "sliding variable S^T x_err, dimensionless combination of (v m/s, r rad/s, psi rad) with unit S",
    "sat": "switching function sat(sigma/phi): tanh(sigma/phi), sign(sigma) or 0; dimensionless",
    "heading_error": "wrap(psi - psi_d) to (-pi, pi], rad",
    "heading_command": "commanded heading psi_d from north, rad",
    # mission runs (auvcli follow)
    "stern_plane_actual": "stern-plane deflection applied to the plant (after saturation), rad",
    "propeller_actual": "propeller speed applied to the plant, rad/s",
    "yaw_error": "heading error of the yaw channel, wrap(psi - psi_d), rad",
    "depth_error": "tracked error of the depth channel (SMC: z - z_d in m; PID: theta - theta_d in rad)",
    "pitch_command": "commanded pitch theta_d of the guidance, rad (nose up positive)",
    "depth_command": "commanded depth z_d of the guidance (along the path), m (down)",
    "cross_track": "cross-track error y_e, m (positive to starboard of the path)",
    "vertical_track": "vertical-track error z_e, m (positive below the path)",
    "along_track": "along-track distance x_e on the active leg, m",
    "leg": "active leg index k (from waypoint k to k + 1)",
    "beta_hat": "ALOS estimate of the horizontal crab angle, rad",
    "alpha_hat": "ALOS estimate of the vertical crab angle, rad",
    "current_north": "ocean current, north component, m/s (NED)",
    "current_east": "ocean current, east component, m/s (NED)",
    "current_down": "ocean current, down component, m/s (NED)",
}


@dataclasses.dataclass(frozen=True)
class McapRun:
    """A run read back from an MCAP file.

    Attributes
    ----------
    topics : dict of str -> DataFrame
        One frame per topic, indexed by time in s (``t_s``), with a ``log_time_ns`` column.
    metadata : dict of str -> dict
        Metadata records by name, each JSON-decoded.
    """

    topics: dict
    metadata: dict

    def __getitem__(self, topic: str) -> pd.DataFrame:
        return self.topics[topic]


def _schema(title: str, fields: tuple[str, ...]) -> bytes:
    props = {f: {"type": "number", **({"description": FIELD_DESCRIPTIONS[f]} if f in FIELD_DESCRIPTIONS else {})}
             for f in fields}
    return json.dumps({"title": title, "type": "object", "properties": props, "required": list(fields)}).encode()


def json_rows(fields: tuple[str, ...], values: np.ndarray) -> list[bytes]:
    """One compact JSON object per row of ``values`` (N, F), keys ``fields``, as UTF-8 bytes.

    Byte for byte what ``json.dumps(dict(zip(fields, row)), separators=(",", ":"))`` gives,
    i.e. every float in Python's shortest round-trip ``repr``, but formatted in bulk
    (:func:`auvcli.logs.foxglove.float_tokens` of the whole array and one ``%`` of a template)
    instead of one ``json.dumps`` per message.

    Raises
    ------
    ValueError
        When a value is NaN or infinite (not representable in JSON).
    """
    v = np.asarray(values, dtype=float)
    n, f = v.shape
    if f != len(fields):
        raise ValueError(f"{len(fields)} field names for {f} columns")
    if not np.isfinite(v).all():
        bad = np.argwhere(~np.isfinite(v))[0]
        raise ValueError(f"non-finite value {v[tuple(bad)]!r} in field {fields[bad[1]]!r} at sample {bad[0]}; "
                         "JSON cannot hold it")
    if n == 0:
        return []
    row = "{" + ",".join(f"{json.dumps(name)}:%s" for name in fields) + "}"
    # the floats' shortest round-trip reprs (the text json.dumps uses for finite floats); "%"
    # only inserts the tokens
    tokens = float_tokens(v)
    return ("\n".join([row] * n) % tuple(tokens)).encode().split(b"\n")


def write_run(path: str | os.PathLike[str], result: SimResult, i: int = 0,
              metadata: Mapping[str, Any] | None = None, *, force: bool | None = None,
              epoch_ns: int | None = None) -> Path:
    """Write run ``i`` of ``result`` (which must carry a trace) to the MCAP file ``path``.

    Parameters
    ----------
    path : str or PathLike
        Output file (its folder must exist); replaced atomically.
    result : SimResult
        Simulated batch with a trace.
    i : int
        Run index.
    metadata : mapping of str -> JSON-serialisable, optional
        Extra metadata records (e.g. ``{"config": resolved_config}``); each value is stored
        as JSON text under the key ``"json"``. A record ``"run"`` with the run's label,
        settings and metrics is always added.
    force : bool or None
        ``None``: an existing regular file is replaced (inside an output folder being built).
        ``False``/``True``: a user's output file, checked by
        :func:`auvcli.output.paths.check_file_target` (an existing file only with ``True``; a
        device, FIFO, socket or input in use never).
    epoch_ns : int, optional
        Time of t = 0, ns since 1970 (``[simulation] log_epoch_utc``:
        ``SimulationSection.epoch_ns``); default :data:`auvcli.logs.epoch.DEFAULT_LOG_EPOCH_UTC`.

    Returns
    -------
    Path
    """
    target = Path(path)
    records = _records(result, i, metadata, epoch_ns)
    with atomic_file(target, "wb", force=force, option="--out") as fh:
        write_interleaved(fh, *records)
    return target


def run_bytes(result: SimResult, i: int = 0, metadata: Mapping[str, Any] | None = None, *,
              epoch_ns: int | None = None) -> bytes:
    """The bytes :func:`write_run` writes for run ``i`` of ``result`` (nothing written).

    Parameters
    ----------
    result : SimResult
        Simulated batch with a trace.
    i : int
        Run index.
    metadata : mapping of str -> JSON-serialisable, optional
        As for :func:`write_run`.
    epoch_ns : int
        As for :func:`write_run`.

    Returns
    -------
    bytes
    """
    import io

    buf = io.BytesIO()
    write_interleaved(buf, *_records(result, i, metadata, epoch_ns))
    return buf.getvalue()


def _records(result: SimResult, i: int, metadata: Mapping[str, Any] | None, epoch_ns: int | None) -> tuple:
    """The arguments of :func:`write_interleaved` (after ``fh``) for run ``i``: its topics and metadata."""
    from auvcli.logs.epoch import DEFAULT_EPOCH_NS
    from auvcli.logs.foxglove import POSE_STATES, foxglove_topics

    tr = result.trace
    if tr is None:
        raise ValueError("write_run needs a SimResult with a trace (simulate(..., trace=True))")
    ep = DEFAULT_EPOCH_NS if epoch_ns is None else int(epoch_ns)
    names = tuple(tr.state_names)
    ctl = np.stack([tr.rudder_command[:, i], tr.rudder_actual[:, i], tr.sigma[:, i], tr.switching[:, i],
                    tr.heading_error[:, i]], -1)
    topics = [json_topic("/state", "auvcli.State", names, tr.state[:, i, :], tr.t, ep),
              json_topic("/control", "auvcli.Control", CONTROL_FIELDS, ctl, tr.t, ep),
              json_topic("/reference", "auvcli.Reference", REFERENCE_FIELDS, tr.heading_command[:, i, None], tr.t,
                         ep)]
    if set(POSE_STATES) <= set(names):  # the 6-DOF plant (the linear yaw model has no position)
        topics += foxglove_topics(tr.t, tr.state[:, i, :], None, ep, state_names=names)
    meta = [("run", {"json": json.dumps(result.record(i), allow_nan=False)})]
    meta += [(str(name), {"json": json.dumps(value, default=_json_default, allow_nan=False)})
             for name, value in (metadata or {}).items()]
    return topics, meta


def json_topic(topic: str, title: str, fields: tuple[str, ...], values: np.ndarray, t: np.ndarray,
               epoch_ns: int = 0) -> Topic:
    """A topic of flat numeric messages in an ``auvcli.*`` JSON Schema (same form as :func:`write_run`).

    For :func:`auvcli.logs.foxglove.write_topics` (alongside the Foxglove topics).

    Parameters
    ----------
    topic : str
        E.g. ``/state``.
    title : str
        Schema title, e.g. ``auvcli.State``.
    fields : tuple of str
        Field names (described by :data:`FIELD_DESCRIPTIONS` when known).
    values : ndarray, (T, F)
    t : ndarray, (T,)
        Sample times from 0, s.
    epoch_ns : int
        Time of t = 0, ns since 1970.

    Returns
    -------
    auvcli.logs.foxglove.Topic
    """
    times = tuple((int(epoch_ns) + np.rint(np.asarray(t, float) * 1e9).astype(np.int64)).tolist())
    return Topic(topic, title, _schema(title, tuple(fields)), times, tuple(json_rows(tuple(fields), values)))


def _json_default(o: Any) -> Any:
    if isinstance(o, np.ndarray):
        return o.tolist()
    if isinstance(o, (np.floating, np.integer, np.bool_)):
        return o.item()
    if isinstance(o, Path):
        return str(o)
    if dataclasses.is_dataclass(o):
        return dataclasses.asdict(o)
    if isinstance(o, (_dt.date, _dt.time)):  # a TOML date-time in the recorded config, as written (ISO 8601)
        return o.isoformat()
    raise TypeError(f"not JSON serialisable: {type(o).__name__}")


def read_run(path: str | os.PathLike[str]) -> McapRun:
    """Read an MCAP run log written by :func:`write_run` into one DataFrame per topic.

    Parameters
    ----------
    path : str or PathLike

    Returns
    -------
    McapRun
    """
    from auvcli.logs.read import decoded_topics  # the one reader of the logs' messages

    msgs, meta, _ = decoded_topics(path)
    topics = {}
    for topic, (ns, r) in msgs.items():
        df = pd.DataFrame(r, index=pd.Index(ns / 1e9, name="t_s"))
        df.insert(0, "log_time_ns", ns)
        topics[topic] = df
    return McapRun(topics, meta)
