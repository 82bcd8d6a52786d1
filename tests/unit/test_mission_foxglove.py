"""Foxglove MCAP topics: schema names, epoch timestamps, messages valid against the schemas, frames."""

from __future__ import annotations

import json

import numpy as np
import pytest
from mcap.reader import make_reader

from auvcli.logs.foxglove import NED_IN_ENU, SCHEMAS, euler_to_quaternion, foxglove_topics, write_topics
from auvcli.mission.spec import epoch_ns

EPOCH = epoch_ns("2026-06-01T08:00:00Z")


def validate(msg, schema, path="$"):
    """Minimal JSON-Schema check: type, required, properties, items, integer bounds."""
    ty = schema.get("type")
    if ty == "object":
        assert isinstance(msg, dict), path
        for r in schema.get("required", []):
            assert r in msg, f"{path}: required field {r!r} missing"
        for k, sub in schema.get("properties", {}).items():
            if k in msg:
                validate(msg[k], sub, f"{path}.{k}")
    elif ty == "array":
        assert isinstance(msg, list), path
        for i, m in enumerate(msg):
            validate(m, schema["items"], f"{path}[{i}]")
    elif ty == "number":
        assert isinstance(msg, (int, float)) and not isinstance(msg, bool), path
    elif ty == "integer":
        assert isinstance(msg, int) and not isinstance(msg, bool), path
        assert msg >= schema.get("minimum", msg) and msg <= schema.get("maximum", msg), path
    elif ty == "string":
        assert isinstance(msg, str), path


def rot(q):
    x, y, z, w = q
    return np.array([[1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
                     [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
                     [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)]])


@pytest.fixture
def run():
    t = np.arange(0, 5.0 + 1e-9, 0.5)
    st = np.zeros((len(t), 12))
    st[:, 6] = 1.5 * t
    st[:, 7] = 0.1 * t
    st[:, 8] = 5.0 + 0.2 * t
    st[:, 9], st[:, 10], st[:, 11] = 0.05, -0.1, 0.3
    wp = np.array([[0.0, 0.0, 5.0], [100.0, 0.0, 5.0], [100.0, 100.0, 20.0]])
    return t, st, wp


def test_write_and_read_back(run, tmp_path):
    t, st, wp = run
    p = write_topics(tmp_path / "fox.mcap", foxglove_topics(t, st, wp, EPOCH), {"mission": {"legs": 2}})
    with open(p, "rb") as fh:
        reader = make_reader(fh)
        summary = reader.get_summary()
        names = {c.topic: summary.schemas[c.schema_id].name for c in summary.channels.values()}
        assert names == {"/tf": "foxglove.FrameTransform", "/vehicle/pose": "foxglove.PoseInFrame",
                         "/mission/path": "foxglove.PosesInFrame"}
        assert {c.message_encoding for c in summary.channels.values()} == {"json"}
        assert {s.encoding for s in summary.schemas.values()} == {"jsonschema"}
        msgs = {}
        times = []
        for schema, channel, message in reader.iter_messages(log_time_order=True):
            body = json.loads(message.data)
            validate(body, json.loads(schema.data))
            ts = body["timestamp"]
            assert ts["sec"] * 10**9 + ts["nsec"] == message.log_time == message.publish_time
            msgs.setdefault(channel.topic, []).append(body)
            times.append(message.log_time)
    # analytic: timestamps start at the configured epoch (2026-06-01T08:00:00Z), not 1970, step 0.5 s
    assert min(times) == EPOCH and max(times) == EPOCH + 5 * 10**9
    assert times == sorted(times)
    poses = msgs["/vehicle/pose"]
    assert len(poses) == len(t) and poses[3]["frame_id"] == "ned"
    assert poses[3]["pose"]["position"] == {"x": st[3, 6], "y": st[3, 7], "z": st[3, 8]}
    path = msgs["/mission/path"]
    assert len(path) == 1 and [[q["position"][k] for k in "xyz"] for q in path[0]["poses"]] == wp.tolist()
    static = [m for m in msgs["/tf"] if m["child_frame_id"] == "ned"]
    assert len(static) == 1 and static[0]["parent_frame_id"] == "world"


def test_frames_ned_to_enu_and_body_quaternion():
    # analytic: the world (ENU) <- ned rotation maps (n, e, d) to (e, n, -d)
    assert np.allclose(rot(NED_IN_ENU) @ [1.0, 2.0, 3.0], [2.0, 1.0, -3.0], atol=1e-15)
    # analytic: the body x axis in NED is (cos psi cos theta, sin psi cos theta, -sin theta)
    phi, theta, psi = 0.2, -0.3, 2.5
    R = rot(euler_to_quaternion(phi, theta, psi))
    assert np.allclose(R[:, 0], [np.cos(psi) * np.cos(theta), np.sin(psi) * np.cos(theta), -np.sin(theta)])
    assert np.isclose(np.linalg.det(R), 1.0)


def test_bytes_are_deterministic_and_schemas_match_official_structure(run, tmp_path):
    t, st, wp = run
    a = write_topics(tmp_path / "a.mcap", foxglove_topics(t, st, wp, EPOCH)).read_bytes()
    b = write_topics(tmp_path / "b.mcap", foxglove_topics(t, st, wp, EPOCH)).read_bytes()
    assert a == b
    # the required lists of the official foxglove-sdk JSON Schemas
    assert SCHEMAS["foxglove.PoseInFrame"]["required"] == ["timestamp", "frame_id", "pose"]
    assert SCHEMAS["foxglove.PosesInFrame"]["required"] == ["timestamp", "frame_id", "poses"]
    assert SCHEMAS["foxglove.FrameTransform"]["required"] == ["timestamp", "parent_frame_id", "child_frame_id",
                                                              "translation", "rotation"]
    with pytest.raises(ValueError, match="non-finite"):
        foxglove_topics(t, st * np.nan, wp, EPOCH)


def test_bulk_messages_equal_one_dump_per_message(run):
    """regression: the per-sample /tf and /vehicle/pose messages, formatted in bulk from one template, are byte for
    byte json.dumps of each message (as they were written one at a time), for awkward floats too."""
    from auvcli.logs.foxglove import _dump, _stamp

    t, st, wp = run
    st = st.copy()
    st[0, 6], st[1, 7], st[2, 8], st[3, 11] = -0.0, 1e-300, 123456789012.5, -np.pi
    tf, pose, path = foxglove_topics(t, st, wp, EPOCH + 7)
    ns = (EPOCH + 7 + np.rint(t * 1e9).astype(np.int64)).tolist()
    quat = euler_to_quaternion(st[:, 9], st[:, 10], st[:, 11]) + 0.0
    for k, tk in enumerate(ns):
        p = {"x": float(st[k, 6]), "y": float(st[k, 7]), "z": float(st[k, 8])}
        q = dict(zip("xyzw", map(float, quat[k]), strict=True))
        assert tf.messages[k + 1] == _dump({"timestamp": _stamp(tk), "parent_frame_id": "ned", "child_frame_id": "auv",
                                            "translation": p, "rotation": q}), k
        assert pose.messages[k] == _dump({"timestamp": _stamp(tk), "frame_id": "ned",
                                          "pose": {"position": p, "orientation": q}}), k
    assert tf.times_ns == (ns[0], *ns) and pose.times_ns == tuple(ns) and path.times_ns == (ns[0],)
    assert [x.topic for x in foxglove_topics(t, st, None, EPOCH)] == ["/tf", "/vehicle/pose"]


def test_body_quaternion_is_the_zyx_rotation_for_every_axis():
    """analytic (Fossen 2021, eq. 2.18): the logged orientation of the body in ``ned`` is
    R = Rz(psi) Ry(theta) Rx(phi), all three axes, built here from the elementary rotations, for
    attitudes all over the envelope (the x-axis check above cannot see an error in roll)."""
    def elementary(phi, theta, psi):
        c, s = np.cos, np.sin
        rx = np.array([[1, 0, 0], [0, c(phi), -s(phi)], [0, s(phi), c(phi)]])
        ry = np.array([[c(theta), 0, s(theta)], [0, 1, 0], [-s(theta), 0, c(theta)]])
        rz = np.array([[c(psi), -s(psi), 0], [s(psi), c(psi), 0], [0, 0, 1]])
        return rz @ ry @ rx

    rng = np.random.default_rng(3)
    for phi, theta, psi in rng.uniform([-np.pi, -1.5, -np.pi], [np.pi, 1.5, np.pi], size=(50, 3)):
        q = euler_to_quaternion(phi, theta, psi)
        assert np.isclose(np.linalg.norm(q), 1.0, atol=1e-14)
        np.testing.assert_allclose(rot(q), elementary(phi, theta, psi), atol=1e-12)
