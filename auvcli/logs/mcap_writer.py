"""The one MCAP writer of every auvcli log: messages in file order, chunked and indexed as
:class:`mcap.writer.Writer` writes them (the same bytes, tested), built from packed arrays instead
of one Python call per message.
"""

from __future__ import annotations

import dataclasses
import struct
from collections.abc import Sequence
from typing import TYPE_CHECKING

import numpy as np

if TYPE_CHECKING:
    from auvcli.logs.foxglove import Topic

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
