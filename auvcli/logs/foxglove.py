"""MCAP topics in Foxglove's standard schemas (JSON encoding) for the 3D panel: vehicle pose, path, frames.

Frames (Foxglove's 3D panel works in right-handed frames; it has no notion of "down")

========= ====================================================================================
frame     meaning
========= ====================================================================================
``world`` root, ENU: x east, y north, z up (what the 3D panel shows upright)
``ned``   the simulation's frame: x north, y east, z down. A static ``foxglove.FrameTransform``
          world -> ned with zero translation and the rotation q = (x, y, z, w) =
          (sqrt(1/2), sqrt(1/2), 0, 0) (pi about (1, 1, 0)/sqrt(2)) maps a point (n, e, d) of
          ``ned`` to (e, n, -d) in ``world``
``auv``   the body frame (x forward, y starboard, z down): ned -> auv at every sample, the
          translation the NED position and the rotation the zyx-Euler quaternion of (phi,
          theta, psi)
========= ====================================================================================

Topics written by :func:`foxglove_topics`

=================== ========================= ==================================================
topic               schema                    content
=================== ========================= ==================================================
``/tf``             ``foxglove.FrameTransform`` world -> ned (once, at the first sample), ned -> auv
                                              (every sample)
``/vehicle/pose``   ``foxglove.PoseInFrame``  vehicle pose in ``ned`` (every sample; enable the
                                              panel's pose history to see the trajectory)
``/mission/path``   ``foxglove.PosesInFrame`` the waypoints in ``ned`` (once), each oriented
                                              along its leg (shown as a line by the 3D panel)
=================== ========================= ==================================================

Timestamps (the message ``timestamp`` {sec, nsec}, and the MCAP log and publish times) are the
configured epoch plus the sample time: ``epoch_ns + round(t * 1e9)`` (``[mission]
log_epoch_utc`` for ``follow``, ``[simulation] log_epoch_utc`` for ``simulate`` and
``reproduce-paper``; :mod:`auvcli.logs.epoch`), not 1970. The JSON Schemas follow the official ones of
https://github.com/foxglove/foxglove-sdk (``schemas/jsonschema``: same titles, properties and
``required`` lists; descriptions shortened). Messages are compact JSON with Python's shortest
round-trip floats (:func:`float_tokens`), written in time order, so the same inputs give byte-identical files, which
are written atomically (as :mod:`auvcli.logs.mcap_log`).
"""

from __future__ import annotations

import dataclasses
import json
import os
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from auvcli.output.atomic import atomic_file

#: The state names the pose topics need (NED position and zyx Euler angles).
POSE_STATES = ("x", "y", "z", "phi", "theta", "psi")
#: Rotation world (ENU) -> ned as a quaternion (x, y, z, w).
NED_IN_ENU = (float(np.sqrt(0.5)), float(np.sqrt(0.5)), 0.0, 0.0)
WORLD_FRAME, NED_FRAME, BODY_FRAME = "world", "ned", "auv"


def _time_schema(what: str) -> dict:
    return {"type": "object", "title": "time", "description": f"Timestamp of {what}",
            "properties": {"sec": {"type": "integer", "minimum": 0},
                           "nsec": {"type": "integer", "minimum": 0, "maximum": 999999999}}}


def _vec3(desc: str) -> dict:
    return {"title": "foxglove.Vector3", "description": desc, "type": "object",
            "properties": {k: {"type": "number", "description": f"{k} component"} for k in "xyz"},
            "required": ["x", "y", "z"]}


def _quat(desc: str) -> dict:
    return {"title": "foxglove.Quaternion", "description": desc, "type": "object",
            "properties": {k: {"type": "number", "description": f"{k} value"} for k in "xyzw"},
            "required": ["x", "y", "z", "w"]}


def _pose(desc: str) -> dict:
    return {"title": "foxglove.Pose", "description": desc, "type": "object",
            "properties": {"position": _vec3("Point denoting position in 3D space"),
                           "orientation": _quat("Quaternion denoting orientation in 3D space")},
            "required": ["position", "orientation"]}


#: JSON Schemas by schema name (structure of the official foxglove-sdk schemas).
SCHEMAS: dict[str, dict] = {
    "foxglove.FrameTransform": {
        "title": "foxglove.FrameTransform", "description": "A transform between two reference frames in 3D space",
        "type": "object",
        "properties": {"timestamp": _time_schema("transform"),
                       "parent_frame_id": {"type": "string", "description": "Name of the parent frame"},
                       "child_frame_id": {"type": "string", "description": "Name of the child frame"},
                       "translation": _vec3("Position of the child frame's origin in the parent frame"),
                       "rotation": _quat("Orientation of the child frame in the parent frame")},
        "required": ["timestamp", "parent_frame_id", "child_frame_id", "translation", "rotation"],
    },
    "foxglove.PoseInFrame": {
        "title": "foxglove.PoseInFrame",
        "description": "A timestamped pose for an object or reference frame in 3D space",
        "type": "object",
        "properties": {"timestamp": _time_schema("pose"),
                       "frame_id": {"type": "string", "description": "Frame of reference for pose position and "
                                                                     "orientation"},
                       "pose": _pose("Pose in 3D space")},
        "required": ["timestamp", "frame_id", "pose"],
    },
    "foxglove.PosesInFrame": {
        "title": "foxglove.PosesInFrame",
        "description": "An array of timestamped poses for an object or reference frame in 3D space",
        "type": "object",
        "properties": {"timestamp": _time_schema("pose"),
                       "frame_id": {"type": "string", "description": "Frame of reference for pose position and "
                                                                     "orientation"},
                       "poses": {"type": "array", "items": _pose("A position and orientation in 3D space"),
                                 "description": "Poses in 3D space"}},
        "required": ["timestamp", "frame_id", "poses"],
    },
}


@dataclasses.dataclass(frozen=True)
class Topic:
    """One MCAP channel: its schema and its messages (JSON bytes) with their log times.

    Attributes
    ----------
    topic : str
    schema_name : str
        E.g. ``foxglove.PoseInFrame``.
    schema : bytes
        JSON Schema text.
    times_ns : tuple of int
        Log (= publish) time of every message, ns since 1970.
    messages : tuple of bytes
    """

    topic: str
    schema_name: str
    schema: bytes
    times_ns: tuple[int, ...]
    messages: tuple[bytes, ...]


def euler_to_quaternion(phi: np.ndarray, theta: np.ndarray, psi: np.ndarray) -> np.ndarray:
    """Quaternion (x, y, z, w) of the zyx Euler angles (roll phi, pitch theta, yaw psi), body -> NED.

    Parameters
    ----------
    phi, theta, psi : ndarray
        Angles, rad (any common shape).

    Returns
    -------
    ndarray, (..., 4)
    """
    cr, sr = np.cos(np.asarray(phi) / 2), np.sin(np.asarray(phi) / 2)
    cp, sp = np.cos(np.asarray(theta) / 2), np.sin(np.asarray(theta) / 2)
    cy, sy = np.cos(np.asarray(psi) / 2), np.sin(np.asarray(psi) / 2)
    return np.stack([sr * cp * cy - cr * sp * sy, cr * sp * cy + sr * cp * sy,
                     cr * cp * sy - sr * sp * cy, cr * cp * cy + sr * sp * sy], -1)


def _stamp(ns: int) -> dict:
    return {"sec": ns // 1_000_000_000, "nsec": ns % 1_000_000_000}


def _xyz(v) -> dict:
    return {"x": float(v[0]), "y": float(v[1]), "z": float(v[2])}


def _xyzw(q) -> dict:
    return {"x": float(q[0]), "y": float(q[1]), "z": float(q[2]), "w": float(q[3])}


def _dump(obj: Any) -> bytes:
    return json.dumps(obj, separators=(",", ":"), allow_nan=False).encode()


def _template(obj: Any) -> str:
    """``_dump(obj)`` as a ``%`` template: each int value ``j`` of ``obj`` (the j-th field) becomes ``%s``.

    The values must be numbered 0, 1, ... in the order they appear in the text.
    """
    def mark(o: Any) -> Any:
        if isinstance(o, dict):
            return {k: mark(v) for k, v in o.items()}
        return f"@@{o}@@" if isinstance(o, int) else o

    text = _dump(mark(obj)).decode().replace("%", "%%")
    parts = text.split('"@@')
    out = [parts[0]]
    for j, part in enumerate(parts[1:]):
        num, rest = part.split('@@"', 1)
        if int(num) != j:
            raise ValueError("template fields out of order")
        out.append("%s" + rest)
    return "".join(out)


#: Magnitudes outside [1e-4, 1e16) (zero excepted) Python's ``repr`` writes in exponent form
#: (``1e-05``, ``1.5e+16``); orjson writes some of those otherwise (``1e-5``, ``0.00001``).
_REPR_EXPONENT_BELOW, _REPR_EXPONENT_FROM = 1e-4, 1e16


def float_tokens(a: np.ndarray) -> list[str]:
    """JSON text of each float, in order: Python's shortest round-trip ``repr``, as ``json.dumps`` writes it.

    The digits come from orjson (a shortest round-trip formatter ~7x faster than ``repr``:
    the same shortest digits, closest to the value); the values Python writes in exponent form
    (magnitude below 1e-4 or from 1e16; ~18 % of a paper run's log) are written by ``repr``,
    so every token is the text ``repr`` gives (tested on edge cases and random values over the
    whole range, ``tests/unit/test_mcap_log.py``).

    Parameters
    ----------
    a : array_like
        Finite floats (any shape; flattened in C order).

    Returns
    -------
    list of str

    Raises
    ------
    ValueError
        A NaN or infinity (JSON cannot hold it).
    """
    import orjson

    v = np.ascontiguousarray(np.asarray(a, dtype=np.float64).ravel())
    if not v.size:
        return []
    if not np.isfinite(v).all():
        raise ValueError("non-finite value: JSON cannot hold it")
    tokens = orjson.dumps(v, option=orjson.OPT_SERIALIZE_NUMPY).decode()[1:-1].split(",")
    mag = np.abs(v)
    odd = np.flatnonzero(((mag < _REPR_EXPONENT_BELOW) & (mag != 0.0)) | (mag >= _REPR_EXPONENT_FROM))
    for j, text in zip(odd.tolist(), repr(v[odd].tolist())[1:-1].split(", ") if odd.size else [], strict=True):
        tokens[j] = text
    return tokens


def _fill(template: str, n: int, values: tuple) -> list[bytes]:
    """``n`` messages: ``template`` filled row by row from the flat ``values``."""
    if n == 0:
        return []
    return ("\n".join([template] * n) % values).encode().split(b"\n")


def _schema_bytes(name: str) -> bytes:
    return json.dumps(SCHEMAS[name], separators=(",", ":")).encode()


def foxglove_topics(t: np.ndarray, state: np.ndarray, waypoints: np.ndarray | None, epoch_ns: int, *,
                    state_names: Sequence[str] = ("u", "v", "w", "p", "q", "r", "x", "y", "z", "phi", "theta",
                                                  "psi")) -> list[Topic]:
    """The Foxglove topics of one run (table in the module docstring).

    Parameters
    ----------
    t : ndarray, (T,)
        Sample times from 0, s.
    state : ndarray, (T, 12)
        Plant states (names ``state_names``; positions x, y, z NED and angles phi, theta, psi).
    waypoints : ndarray, (N, 3), or None
        Mission waypoints, NED, m (``None``: no ``/mission/path``, e.g. a ``simulate`` run).
    epoch_ns : int
        Time of t = 0, ns since 1970 (``MissionSpec.epoch_ns``, ``SimulationSection.epoch_ns``).
    state_names : sequence of str
        Column names of ``state``.

    Returns
    -------
    list of Topic
        ``/tf``, ``/vehicle/pose``, ``/mission/path`` (with waypoints).
    """
    t = np.asarray(t, float)
    st = np.asarray(state, float)
    if not np.isfinite(st).all() or not np.isfinite(t).all():
        raise ValueError("non-finite time or state: JSON cannot hold it")
    col = {n: i for i, n in enumerate(state_names)}
    pos = st[:, [col["x"], col["y"], col["z"]]]
    quat = euler_to_quaternion(st[:, col["phi"]], st[:, col["theta"]], st[:, col["psi"]]) + 0.0
    ns = (int(epoch_ns) + np.rint(t * 1e9).astype(np.int64)).tolist()
    first_tf = _dump({"timestamp": _stamp(ns[0]), "parent_frame_id": WORLD_FRAME, "child_frame_id": NED_FRAME,
                      "translation": _xyz((0.0, 0.0, 0.0)), "rotation": _xyzw(NED_IN_ENU)})
    # every sample's message in bulk: one template (json.dumps of the message with %s in place of
    # each value, so the bytes are those of _dump) filled with the values' JSON tokens
    stamp = {"sec": 0, "nsec": 1}
    p, q = {k: 2 + j for j, k in enumerate("xyz")}, {k: 5 + j for j, k in enumerate("xyzw")}
    tf_tpl = _template({"timestamp": stamp, "parent_frame_id": NED_FRAME, "child_frame_id": BODY_FRAME,
                        "translation": p, "rotation": q})
    pose_tpl = _template({"timestamp": stamp, "frame_id": NED_FRAME, "pose": {"position": p, "orientation": q}})
    cols = [[str(v // 1_000_000_000) for v in ns], [str(v % 1_000_000_000) for v in ns],
            *(float_tokens(pos[:, j]) for j in range(3)), *(float_tokens(quat[:, j]) for j in range(4))]
    values = tuple(v for row in zip(*cols, strict=True) for v in row)
    tf_times = [ns[0], *ns]
    tf_msgs = [first_tf, *_fill(tf_tpl, len(ns), values)]
    pose_msgs = _fill(pose_tpl, len(ns), values)
    topics = [
        Topic("/tf", "foxglove.FrameTransform", _schema_bytes("foxglove.FrameTransform"), tuple(tf_times),
              tuple(tf_msgs)),
        Topic("/vehicle/pose", "foxglove.PoseInFrame", _schema_bytes("foxglove.PoseInFrame"), tuple(ns),
              tuple(pose_msgs)),
    ]
    if waypoints is None:
        return topics
    wp = np.asarray(waypoints, float)
    d = np.diff(wp, axis=0)
    d = np.concatenate([d, d[-1:]], axis=0)
    az = np.arctan2(d[:, 1], d[:, 0])
    el = np.arctan2(-d[:, 2], np.hypot(d[:, 0], d[:, 1]))
    wq = euler_to_quaternion(np.zeros(len(wp)), el, az) + 0.0
    path = _dump({"timestamp": _stamp(ns[0]), "frame_id": NED_FRAME,
                  "poses": [{"position": _xyz(w), "orientation": _xyzw(q)} for w, q in zip(wp, wq, strict=True)]})
    return [*topics, Topic("/mission/path", "foxglove.PosesInFrame", _schema_bytes("foxglove.PosesInFrame"),
                           (ns[0],), (path,))]


def write_topics(path: str | os.PathLike[str], topics: Sequence[Topic],
                 metadata: Mapping[str, Any] | None = None) -> Path:
    """Write topics to an MCAP file in log-time order (ties: topic order, then message order).

    Parameters
    ----------
    path : str or PathLike
        Output file (its folder must exist); replaced atomically.
    topics : sequence of Topic
        E.g. :func:`foxglove_topics` plus the run's own topics.
    metadata : mapping of str -> JSON-serialisable, optional
        Metadata records, each stored as JSON text under the key ``"json"``.

    Returns
    -------
    Path
    """
    from auvcli.logs.mcap_writer import write_interleaved  # the one MCAP writer

    target = Path(path)
    meta = [(str(name), {"json": json.dumps(value, allow_nan=False, sort_keys=True)})
            for name, value in (metadata or {}).items()]
    with atomic_file(target, "wb") as fh:
        write_interleaved(fh, list(topics), meta)
    return target
