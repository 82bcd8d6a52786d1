"""MCAP run logs: exact round trip of every sample, schemas, nanosecond times, metadata, atomic write."""

from __future__ import annotations

import json

import numpy as np
import pytest
from _yaw import fly, yaw_runs
from mcap.reader import make_reader

from auvcli.control import smc
from auvcli.logs import read_run, write_run
from auvcli.logs.epoch import DEFAULT_EPOCH_NS, epoch_ns
from auvcli.logs.foxglove import Topic
from auvcli.logs.mcap_log import CONTROL_FIELDS, REFERENCE_FIELDS, json_rows, json_topic
from auvcli.paper.published import paper_design_spec
from auvcli.simulate import CourseProfile, DisturbanceProfile
from auvcli.vehicle.dynamics import STATE_NAMES


@pytest.fixture(scope="module")
def result(params, model, trim_paper, yaw_numeric):
    law = smc.design(yaw_numeric, paper_design_spec())
    b = yaw_runs(params, trim_paper, law, ["sign", "tanh"], course=CourseProfile.from_degrees([(1.0, 20.0)]),
                    disturbance=DisturbanceProfile("sinusoid", 4.0, 10.0))
    return fly(b, duration=8.0, dt=0.05, trace=True, model=model)


def test_round_trip_preserves_every_sample(result, tmp_path):
    # analytic: shortest-repr JSON floats round-trip exactly; times are k * dt in integer ns
    p = write_run(tmp_path / "run.mcap", result, 1, {"config": {"simulation": {"dt_s": 0.05}}})
    run = read_run(p)
    tr, i = result.trace, 1
    n = len(tr.t)
    assert set(run.topics) == {"/state", "/control", "/reference", "/tf", "/vehicle/pose"}
    st = run["/state"]
    assert list(st.columns[1:]) == list(STATE_NAMES) and len(st) == n
    assert np.array_equal(st[list(STATE_NAMES)].to_numpy(), tr.state[:, i, :]), "state samples changed"
    ctl = run["/control"]
    for col, arr in (("rudder_command", tr.rudder_command), ("rudder_actual", tr.rudder_actual),
                     ("sigma", tr.sigma), ("sat", tr.switching), ("heading_error", tr.heading_error)):
        assert np.array_equal(ctl[col].to_numpy(), arr[:, i]), f"/control.{col} changed in the round trip"
    assert np.array_equal(run["/reference"]["heading_command"].to_numpy(), tr.heading_command[:, i])
    # analytic: stamped from the documented default epoch 2026-01-01T00:00:00Z, not 1970
    ns = DEFAULT_EPOCH_NS + np.rint(tr.t * 1e9).astype(np.int64)
    assert DEFAULT_EPOCH_NS == 1_767_225_600 * 10**9
    for name in ("/state", "/control", "/reference", "/vehicle/pose"):
        assert np.array_equal(run[name]["log_time_ns"].to_numpy(), ns), name
    pose = run["/vehicle/pose"]
    assert [p["position"]["x"] for p in pose["pose"]] == tr.state[:, i, STATE_NAMES.index("x")].tolist()
    assert pose["timestamp"].iloc[0] == {"sec": 1_767_225_600, "nsec": 0}
    assert len(run["/tf"]) == n + 1 and run["/tf"]["child_frame_id"].iloc[0] == "ned"
    assert run.metadata["config"] == {"simulation": {"dt_s": 0.05}}
    assert run.metadata["run"]["switching"] == "tanh"
    assert run.metadata["run"]["rudder_total_variation_rad"] == pytest.approx(
        result.metrics["rudder_total_variation_rad"][i], rel=1e-15)


def test_file_has_json_schemas_and_no_temporary_left(result, tmp_path):
    p = write_run(tmp_path / "run.mcap", result, 0)
    assert [q.name for q in tmp_path.iterdir()] == ["run.mcap"], "temporary sibling left behind"
    with open(p, "rb") as fh:
        summary = make_reader(fh).get_summary()
    enc = {c.topic: (c.message_encoding, summary.schemas[c.schema_id].encoding) for c in summary.channels.values()}
    assert enc == {t: ("json", "jsonschema") for t in ("/state", "/control", "/reference", "/tf", "/vehicle/pose")}, enc
    schema = json.loads(next(s for s in summary.schemas.values() if s.name == "auvcli.State").data)
    assert list(schema["properties"]) == list(STATE_NAMES)
    assert summary.statistics.message_count == 5 * len(result.trace.t) + 1  # /tf: world -> ned once, + each sample


def test_write_needs_trace_and_existing_folder(result, tmp_path):
    import dataclasses

    from auvcli.errors import UsageError
    from auvcli.simulate.result import SimResult

    no_trace: SimResult = dataclasses.replace(result, trace=None)
    with pytest.raises(ValueError):
        write_run(tmp_path / "x.mcap", no_trace)
    with pytest.raises(UsageError):
        write_run(tmp_path / "missing" / "x.mcap", result)
    assert not (tmp_path / "x.mcap").exists()


def test_state_and_control_schema_fields_have_units(result, tmp_path):
    """Every /state and /control field carries a description naming its unit and frame (Foxglove shows it)."""
    p = write_run(tmp_path / "run.mcap", result, 0)
    with open(p, "rb") as fh:
        summary = make_reader(fh).get_summary()
    schemas = {s.name: json.loads(s.data) for s in summary.schemas.values()}
    want = {"u": ("m/s", "body"), "v": ("m/s", "body"), "w": ("m/s", "body"), "p": ("rad/s", "body"),
            "q": ("rad/s", "body"), "r": ("rad/s", "body"), "x": ("m", "NED"), "y": ("m", "NED"),
            "z": ("m", "NED"), "phi": ("rad",), "theta": ("rad",), "psi": ("rad",)}
    props = schemas["auvcli.State"]["properties"]
    for name, needles in want.items():
        d = props[name].get("description", "")
        assert all(n in d for n in needles), f"/state.{name}: description {d!r} lacks {needles}"
    for name in CONTROL_FIELDS:
        d = schemas["auvcli.Control"]["properties"][name].get("description", "")
        assert ("rad" in d) or ("dimensionless" in d), f"/control.{name}: no unit in {d!r}"
    for name in REFERENCE_FIELDS:
        assert "rad" in schemas["auvcli.Reference"]["properties"][name]["description"]


def test_json_rows_equal_json_dumps_bytewise():
    """Analytic: the bulk formatter gives exactly json.dumps' bytes (shortest round-trip floats), row by row."""
    rng = np.random.default_rng(7)
    v = rng.standard_normal((50, 3)) * 10.0 ** rng.integers(-300, 300, (50, 3))
    v[0] = [-0.0, 0.0, 5e-324]
    v[1] = [1e16, 123456789.0, -1.7976931348623157e308]
    fields = ("a", "b\"c", "psi")
    got = json_rows(fields, v)
    want = [json.dumps(dict(zip(fields, r, strict=True)), separators=(",", ":")).encode() for r in v.tolist()]
    assert got == want, next((g, w) for g, w in zip(got, want, strict=True) if g != w)
    assert all(np.array_equal(list(json.loads(g).values()), r) for g, r in zip(got, v.tolist(), strict=True))
    assert json_rows(fields, np.empty((0, 3))) == []


def test_float_tokens_are_pythons_repr_everywhere():
    """Analytic (the definition): every token is ``repr(float)``, across the whole double range and at the
    edges of Python's exponent form (1e-4 and 1e16, one ulp either side), where orjson writes otherwise."""
    from auvcli.logs.foxglove import float_tokens

    rng = np.random.default_rng(26)
    wide = rng.standard_normal(20_000) * 10.0 ** rng.integers(-320, 308, 20_000)
    edges = []
    with np.errstate(over="ignore"):  # one ulp above the largest double is inf (dropped below)
        for x in (1e-4, 1e-5, 1e15, 1e16, 1e17, 1e21, 1e22, 1.0, 0.1, 5e-324, 2.2250738585072014e-308,
                  1.7976931348623157e308, 9007199254740993.0, 123456.789):
            edges += [x, np.nextafter(x, 0.0), np.nextafter(x, np.inf)]
    edges = [x for x in edges if np.isfinite(x)]
    v = np.concatenate([wide, edges, -np.asarray(edges), [0.0, -0.0, 100.0, 1e-4 * 3, 12345678901234567.0]])
    assert float_tokens(v) == [repr(x) for x in v.tolist()]
    assert float_tokens(v.reshape(-1, 1)[::2]) == [repr(x) for x in v[::2].tolist()]  # a strided view
    assert float_tokens(np.empty(0)) == []
    with pytest.raises(ValueError, match="non-finite"):
        float_tokens(np.array([1.0, np.inf]))


def test_json_rows_rejects_non_finite():
    v = np.zeros((3, 2))
    v[2, 1] = np.nan
    with pytest.raises(ValueError, match=r"'q'.*sample 2"):
        json_rows(("p", "q"), v)


def _reference_mcap(fh, topics, metadata, chunk_size):
    """The same file through mcap's own Writer, one add_message per message (the layout write_interleaved documents).

    Schemas registered once per name, in topic order with their channels; messages by log time,
    then topic, then message order (what the mission logs were written with before the bulk writer).
    """
    from mcap.writer import CompressionType, Writer

    w = Writer(fh, chunk_size=chunk_size, compression=CompressionType.ZSTD)
    w.start(profile="", library="auvcli")
    sids: dict = {}
    cids = []
    for tp in topics:
        if tp.schema_name not in sids:
            sids[tp.schema_name] = w.register_schema(tp.schema_name, "jsonschema", tp.schema)
        cids.append(w.register_channel(tp.topic, "json", sids[tp.schema_name]))
    for tns, i, k in sorted((tns, i, k) for i, tp in enumerate(topics) for k, tns in enumerate(tp.times_ns)):
        w.add_message(cids[i], log_time=tns, data=topics[i].messages[k], publish_time=tns, sequence=k)
    for name, value in metadata:
        w.add_metadata(name, value)
    w.finish()


def _same_times_topics(n=300):
    rng = np.random.default_rng(3)
    v = rng.standard_normal((n, 4)) * 10.0 ** rng.integers(-8, 8, (n, 4))
    times = tuple((np.arange(n, dtype=np.int64) * 50_000_000 + 7).tolist())
    return [Topic("/a", "auvcli.A", b'{"type":"object"}', times, tuple(json_rows(("a", "b", "c"), v[:, :3]))),
            Topic("/d", "auvcli.D", b'{"title":"d"}', times, tuple(json_rows(("d",), v[:, 3:])))]


def _mixed_topics():
    """Topics of different lengths and times, a shared schema name and one-message topics (like a mission log)."""
    from auvcli.logs.foxglove import foxglove_topics

    t = np.arange(0, 60.0 + 1e-9, 0.25)
    st = np.zeros((len(t), 12))
    st[:, 6], st[:, 7], st[:, 8], st[:, 11] = 1.5 * t, np.sin(t), 5.0 + 0.1 * t, 0.01 * t
    wp = np.array([[0.0, 0.0, 5.0], [90.0, 0.0, 5.0], [90.0, 60.0, 12.0]])
    ep = 1_767_225_600_000_000_000
    own = json_topic("/state", "auvcli.State", STATE_NAMES, st, t, ep)
    also = Topic("/state2", "auvcli.State", own.schema, own.times_ns[::3], own.messages[::3])
    return [own, *foxglove_topics(t, st, wp, ep), also]


@pytest.mark.parametrize("chunk_size", [1024 * 1024, 4096, 1000, 1, 10**9])
@pytest.mark.parametrize("kind", ["same_times", "mixed"])
def test_bulk_writer_is_byte_identical_to_mcap_writer(chunk_size, kind):
    """Regression against mcap's Writer: one chunk, many chunks (incl. a chunk closed on the last message), tiny;
    topics sharing every sample time, and topics of their own lengths and times (the mission and simulate logs)."""
    import io

    from auvcli.logs.mcap_writer import write_interleaved

    topics = _same_times_topics() if kind == "same_times" else _mixed_topics()
    meta = [("run", {"json": '{"x": 1}'}), ("config", {"json": "[]"})]
    want, got = io.BytesIO(), io.BytesIO()
    _reference_mcap(want, topics, meta, chunk_size)
    write_interleaved(got, topics, meta, chunk_size=chunk_size)
    assert got.getvalue() == want.getvalue()


def test_bulk_writer_chunk_closed_exactly_on_the_last_message():
    """Regression: the chunk boundary falls on the last message, so no chunk is open when the metadata comes."""
    import io

    from auvcli.logs.mcap_writer import write_interleaved

    topics = [Topic("/a", "auvcli.A", b"{}", tuple(range(40)), tuple(b'{"a":%d}' % k for k in range(40)))]
    for chunk_size in range(200, 1400, 37):
        want, got = io.BytesIO(), io.BytesIO()
        _reference_mcap(want, topics, [("run", {"json": "1"})], chunk_size)
        write_interleaved(got, topics, [("run", {"json": "1"})], chunk_size=chunk_size)
        assert got.getvalue() == want.getvalue(), chunk_size


def test_write_run_file_equals_mcap_writer_file(result, tmp_path):
    """Regression: write_run's file is the one mcap's Writer gives for the same topics and records."""
    import io

    from auvcli.logs.mcap_log import _records

    p = write_run(tmp_path / "run.mcap", result, 1, {"config": {"simulation": {"dt_s": 0.05}}})
    topics, meta = _records(result, 1, {"config": {"simulation": {"dt_s": 0.05}}}, None)
    assert [tp.topic for tp in topics] == ["/state", "/control", "/reference", "/tf", "/vehicle/pose"]
    want = io.BytesIO()
    _reference_mcap(want, topics, meta, 1024 * 1024)
    assert p.read_bytes() == want.getvalue()


def test_run_bytes_are_the_bytes_write_run_writes(result, tmp_path):
    """analytic: run_bytes (what a worker process sends back) is byte for byte the file write_run writes."""
    from auvcli.logs.mcap_log import run_bytes, write_run

    meta = {"config": {"name": "paper", "rho": 1000.0}}
    for i in range(result.speed.shape[0]):
        path = write_run(tmp_path / f"r{i}.mcap", result, i, metadata=meta)
        assert run_bytes(result, i, meta) == path.read_bytes(), i


def test_epoch_moves_every_log_time(result, tmp_path):
    """analytic: a configured epoch is added to every log time and Foxglove timestamp (the same bytes each time)."""
    ep = epoch_ns("2030-05-06T07:08:09.5Z")
    p = write_run(tmp_path / "run.mcap", result, 0, epoch_ns=ep)
    run = read_run(p)
    ns = ep + np.rint(result.trace.t * 1e9).astype(np.int64)
    assert np.array_equal(run["/state"]["log_time_ns"].to_numpy(), ns)
    assert run["/vehicle/pose"]["timestamp"].iloc[0] == {"sec": ep // 10**9, "nsec": 500_000_000}
    assert write_run(tmp_path / "again.mcap", result, 0, epoch_ns=ep).read_bytes() == p.read_bytes()


def test_linear_plant_log_has_no_pose_topics(params, model, trim_paper, yaw_numeric, tmp_path):
    """The linear yaw model has no position: its log keeps the three auvcli topics only (still epoch-stamped)."""
    law = smc.design(yaw_numeric, paper_design_spec())
    b = yaw_runs(params, trim_paper, law, ["sign", "tanh"], course=CourseProfile.from_degrees([(1.0, 20.0)]))
    res = fly(b, duration=2.0, dt=0.05, trace=True, model=model, plant="linear")
    run = read_run(write_run(tmp_path / "lin.mcap", res, 0))
    assert set(run.topics) == {"/state", "/control", "/reference"}
    assert run["/state"]["log_time_ns"].iloc[0] == DEFAULT_EPOCH_NS
