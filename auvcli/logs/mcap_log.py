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
:func:`write_interleaved` is the one MCAP writer of every auvcli log (these runs and the
mission logs of :mod:`auvcli.report.mission_report`).
"""

from __future__ import annotations

import dataclasses
import datetime as _dt
import json
import os
import struct
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd
from mcap.reader import make_reader

from auvcli.logs.foxglove import Topic, float_tokens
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


#: Chunk size of :class:`mcap.writer.Writer` (its default), bytes of uncompressed records.
CHUNK_SIZE = 1024 * 1024
#: Packed header of an MCAP Message record: opcode, record length, channel id, sequence, log and
#: publish time (little endian, 31 bytes), followed by the message data.
_MESSAGE_HEADER = np.dtype([("op", "u1"), ("length", "<u8"), ("channel", "<u2"), ("sequence", "<u4"),
                            ("log_time", "<u8"), ("publish_time", "<u8")])


@dataclasses.dataclass(frozen=True)
class _Messages:
    """Every message record of a file in file order, packed: ``records[start[j]:end[j]]`` is message ``j``.

    Attributes
    ----------
    records : bytes
        The Message records back to back (header and data).
    start, end : ndarray of int64
        Offset of each record's first byte and one past its last, in ``records``.
    times : ndarray of int64
        Log time of each message, ns.
    channel : ndarray of int64
        Channel id of each message (1, 2, ... in topic order).
    """

    records: bytes
    start: np.ndarray
    end: np.ndarray
    times: np.ndarray
    channel: np.ndarray

    @classmethod
    def of(cls, topics: Sequence[Topic]) -> _Messages:
        """The records of ``topics`` ordered by log time, then topic, then message (headers in one NumPy array)."""
        if any(len(tp.times_ns) != len(tp.messages) for tp in topics):
            raise ValueError("write_interleaved needs one log time per message")
        counts = [len(tp.messages) for tp in topics]
        tt = np.array([t for tp in topics for t in tp.times_ns], dtype=np.int64)
        if tt.size == 0 or np.any(tt < 0):
            raise ValueError("write_interleaved needs >= 1 message and log times >= 0")
        ch = np.repeat(np.arange(len(topics)), counts)
        k = np.concatenate([np.arange(n) for n in counts])
        order = np.lexsort((k, ch, tt))
        flat = [m for tp in topics for m in tp.messages]
        data = [flat[j] for j in order.tolist()]
        size = np.fromiter(map(len, data), dtype=np.int64, count=len(data))
        from mcap.opcode import Opcode

        w = _MESSAGE_HEADER.itemsize
        hdr = np.zeros(len(data), _MESSAGE_HEADER)
        hdr["op"], hdr["length"], hdr["channel"] = int(Opcode.MESSAGE), size + (w - 9), ch[order] + 1
        hdr["sequence"], hdr["log_time"], hdr["publish_time"] = k[order], tt[order], tt[order]
        end = np.cumsum(size + w)
        start = end - (size + w)
        hb = hdr.tobytes()
        parts = [b""] * (2 * len(data))
        parts[0::2] = [hb[j:j + w] for j in range(0, len(hb), w)]
        parts[1::2] = data
        return cls(b"".join(parts), start, end, tt[order], ch[order] + 1)

    def chunks(self, head_len: int, chunk_size: int) -> list[tuple[int, int, bool]]:
        """(first, one past the last message, closed) per chunk: Writer closes a chunk right after the message
        that takes it past ``chunk_size`` (the first chunk opens with ``head_len`` bytes of schemas and channels);
        the last one, if not closed, is still open when the metadata is added (written by ``finish``)."""
        out, a, n = [], 0, len(self.start)
        while a < n:
            over = np.flatnonzero(self.end[a:] - self.start[a] + head_len > chunk_size)
            b = a + int(over[0]) + 1 if over.size else n
            out.append((a, b, bool(over.size)))
            a, head_len = b, 0
        return out


def _first_seen(ids: np.ndarray) -> list[int]:
    """Distinct ids in order of first appearance (the order of Writer's dicts)."""
    _, first = np.unique(ids, return_index=True)
    return ids[np.sort(first)].tolist()


class _Sink:
    """The output file and its position; records are built in :attr:`out` and written by :meth:`flush`."""

    def __init__(self, fh) -> None:
        from mcap.data_stream import RecordBuilder

        self.fh, self.pos, self.out = fh, 0, RecordBuilder()

    def raw(self, b: bytes) -> None:
        self.fh.write(b)
        self.pos += len(b)

    def flush(self) -> None:
        self.raw(self.out.end())


def _write_chunk(sink: _Sink, msgs: _Messages, a: int, b: int, head: bytes):
    """Messages ``a .. b - 1`` (file order) as one ZSTD chunk and its message indexes; returns its ChunkIndex."""
    import zlib

    import zstandard
    from mcap.opcode import Opcode
    from mcap.records import Chunk, ChunkIndex

    raw = head + msgs.records[msgs.start[a]:msgs.end[b - 1]]
    comp = zstandard.compress(raw)
    ts = msgs.times[a:b]
    t0, t1 = int(ts.min()), int(ts.max())
    start = sink.pos
    Chunk(compression="zstd", data=comp, message_start_time=t0, message_end_time=t1,
          uncompressed_crc=zlib.crc32(raw), uncompressed_size=len(raw)).write(sink.out)
    length = sink.out.count
    sink.flush()
    ci = ChunkIndex(message_start_time=t0, message_end_time=t1, chunk_start_offset=start, chunk_length=length,
                    message_index_offsets={}, message_index_length=0, compression="zstd",
                    compressed_size=len(comp), uncompressed_size=len(raw))
    offs = msgs.start[a:b] - msgs.start[a] + len(head)
    ch_of = msgs.channel[a:b]
    for cid in _first_seen(ch_of):  # channels in order of their first message in the chunk
        ci.message_index_offsets[cid] = sink.pos + sink.out.count
        entries = np.stack([ts[ch_of == cid], offs[ch_of == cid]], -1).astype("<u8")
        sink.out.start_record(Opcode.MESSAGE_INDEX)  # = MessageIndex(cid, records).write(out), in bulk
        sink.out.write(struct.pack("<HI", cid, entries.nbytes))
        sink.out.write(entries.tobytes())
        sink.out.finish_record()
    ci.message_index_length = sink.out.count
    sink.flush()
    return ci


def _write_summary(sink: _Sink, groups: list) -> None:
    """The summary section (``(opcode, records)`` groups, then their SummaryOffsets), the Footer and the magic."""
    import zlib

    from mcap.data_stream import RecordBuilder
    from mcap.opcode import Opcode
    from mcap.records import Footer, SummaryOffset
    from mcap.writer import MCAP0_MAGIC

    summary_start = sink.pos
    sb = RecordBuilder()
    offsets = []
    for op, records in groups:
        g = sb.count
        for r in records:
            r.write(sb)
        offsets.append(SummaryOffset(group_opcode=op, group_start=summary_start + g, group_length=sb.count - g))
    summary_offset_start = summary_start + sb.count
    for o in offsets:
        o.write(sb)
    summary = sb.end()
    crc = zlib.crc32(struct.pack("<BQQQ", Opcode.FOOTER, 8 + 8 + 4, summary_start, summary_offset_start),
                     zlib.crc32(summary))
    sink.raw(summary)
    Footer(summary_start=summary_start, summary_offset_start=summary_offset_start, summary_crc=crc).write(sink.out)
    sink.flush()
    sink.raw(MCAP0_MAGIC)


def write_interleaved(fh, topics: Sequence[Topic], metadata: list, chunk_size: int = CHUNK_SIZE) -> None:
    """Write ``topics`` (JSON channels, any number of messages each) as one MCAP file: the one writer of every log.

    Byte for byte the file that :class:`mcap.writer.Writer` (ZSTD chunks, all indexes,
    statistics, summary offsets, CRCs) writes for: ``start(profile="", library="auvcli")``; per
    topic in order, ``register_schema`` (once per schema name) and ``register_channel``; then
    every message by log time (ties: topic order, then message order) with ``add_message``
    (``log_time = publish_time``, ``sequence`` = the message's index in its topic); then
    ``add_metadata`` for each record and ``finish``; tested equal by ``tests/unit/test_mcap_log.py``.
    The message records are packed in bulk (:class:`_Messages`: one NumPy array of headers, one
    join) instead of one Python call chain per message; every other record is written by the
    ``mcap`` package's own classes.

    Parameters
    ----------
    fh : binary file
        Open for writing, positioned at 0.
    topics : sequence of Topic
        One channel per topic (ids 1, 2, ... in order; JSON messages, JSON Schema); times ns >= 0.
    metadata : list of (name, dict of str -> str)
        Metadata records in order.
    chunk_size : int
        Uncompressed chunk size at which a chunk is closed (as ``Writer(chunk_size=...)``).
    """
    from mcap.data_stream import RecordBuilder
    from mcap.opcode import Opcode
    from mcap.records import Channel, DataEnd, Header, Metadata, MetadataIndex, Schema, Statistics
    from mcap.writer import MCAP0_MAGIC

    msgs = _Messages.of(topics)
    sink = _Sink(fh)
    sink.raw(MCAP0_MAGIC)
    Header("", "auvcli").write(sink.out)
    sink.flush()
    schema_ids: dict[str, int] = {}
    schemas, channels, lead = [], [], RecordBuilder()  # schemas and channels open the first chunk
    for j, tp in enumerate(topics):
        if tp.schema_name not in schema_ids:
            schema_ids[tp.schema_name] = len(schemas) + 1
            schemas.append(Schema(id=len(schemas) + 1, data=tp.schema, encoding="jsonschema", name=tp.schema_name))
            schemas[-1].write(lead)
        channels.append(Channel(id=j + 1, topic=tp.topic, message_encoding="json",
                                schema_id=schema_ids[tp.schema_name], metadata={}))
        channels[-1].write(lead)
    lead_bytes = lead.end()
    bounds = msgs.chunks(len(lead_bytes), chunk_size)
    chunk_indices = [_write_chunk(sink, msgs, a, b, lead_bytes if k == 0 else b"")
                     for k, (a, b, closed) in enumerate(bounds) if closed]
    metadata_indices = []
    for name, value in metadata:
        start = sink.pos
        Metadata(name=name, metadata=value).write(sink.out)
        metadata_indices.append(MetadataIndex(offset=start, length=sink.out.count, name=name))
        sink.flush()
    if not bounds[-1][2]:  # the chunk still open when the metadata was added
        chunk_indices.append(_write_chunk(sink, msgs, *bounds[-1][:2], lead_bytes if len(bounds) == 1 else b""))
    DataEnd(0).write(sink.out)
    sink.flush()
    mch, mt = msgs.channel, msgs.times
    stats = Statistics(attachment_count=0, channel_count=len(topics),
                       channel_message_counts={cid: int(np.count_nonzero(mch == cid)) for cid in _first_seen(mch)},
                       chunk_count=len(chunk_indices), message_count=len(mch), metadata_count=len(metadata),
                       message_start_time=int(mt.min()), message_end_time=int(mt.max()), schema_count=len(schemas))
    _write_summary(sink, [(Opcode.SCHEMA, schemas), (Opcode.CHANNEL, channels), (Opcode.STATISTICS, [stats]),
                          (Opcode.CHUNK_INDEX, chunk_indices), (Opcode.ATTACHMENT_INDEX, []),
                          (Opcode.METADATA_INDEX, metadata_indices)])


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
    rows: dict[str, list[dict]] = {}
    times: dict[str, list[int]] = {}
    meta: dict[str, Any] = {}
    with open(path, "rb") as fh:
        reader = make_reader(fh)
        for _, channel, message in reader.iter_messages(log_time_order=True):
            rows.setdefault(channel.topic, []).append(json.loads(message.data))
            times.setdefault(channel.topic, []).append(message.log_time)
        for m in reader.iter_metadata():
            meta[m.name] = json.loads(m.metadata["json"]) if "json" in m.metadata else dict(m.metadata)
    topics = {}
    for topic, r in rows.items():
        ns = np.array(times[topic], dtype=np.int64)
        df = pd.DataFrame(r, index=pd.Index(ns / 1e9, name="t_s"))
        df.insert(0, "log_time_ns", ns)
        topics[topic] = df
    return McapRun(topics, meta)
