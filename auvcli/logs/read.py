"""Read any auvcli run log (MCAP, JSON messages) back as one time-series table: :func:`read_log`.

The one reader of auvcli's logs for ``auvcli plot``, ``simulate --out FOLDER`` and the tests.
It knows the two kinds auvcli writes (both through :func:`auvcli.logs.mcap_writer.write_interleaved`):

==========  ===============================================  ===========================================
kind        written by                                       topics read (fields)
==========  ===============================================  ===========================================
simulate    ``simulate --out``, ``reproduce-paper`` logs     ``/state`` (12 states, or v r psi),
                                                             ``/control`` (rudder command and actual,
                                                             sigma, sat, heading error), ``/reference``
                                                             (heading command)
mission     ``follow`` (``<law>.mcap``)                      ``/state``, ``/control`` (rudder, stern
                                                             plane, propeller, yaw and depth errors),
                                                             ``/reference`` (commands, track errors,
                                                             current), ``/mission/path`` (waypoints)
==========  ===============================================  ===========================================

Every value is given back bit for bit (the logs hold shortest round-trip floats), in SI. Time
is the log time minus the first sample's, in s. A ``simulate`` log holds the stern plane and
the propeller at trim; when the log records them (metadata ``held_inputs``) they are columns too.
The Foxglove topics (``/tf``, ``/vehicle/pose``) are not decoded.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

if TYPE_CHECKING:
    import pandas as pd

import dataclasses
import io
import json
import os
from collections.abc import Iterable
from pathlib import Path
from typing import Any

import numpy as np

from auvcli.errors import UsageError

#: The auvcli topics of a run log, in table order.
TOPICS = ("/state", "/control", "/reference")
#: The waypoint topic of a mission log.
PATH_TOPIC = "/mission/path"
#: Unit suffix of each known field in the table's column names (``u`` -> ``u_mps``). A field not listed
#: keeps its name: ``sat`` = sat(sigma/phi) and ``leg`` (an index) are dimensionless; ``sigma`` = S^T e is in
#: the surface's own units ("sigma-units": S, of norm 1, weighs errors in m/s, rad/s and rad; the design
#: record gives S), so no single SI suffix fits it.
UNITS: dict[str, str] = {
    **dict.fromkeys(("u", "v", "w", "current_north", "current_east", "current_down"), "mps"),
    **dict.fromkeys(("p", "q", "r"), "radps"),
    **dict.fromkeys(("x", "y", "z", "cross_track", "vertical_track", "along_track", "depth_command"), "m"),
    **dict.fromkeys(("phi", "theta", "psi", "rudder_command", "rudder_actual", "stern_plane_actual",
                     "heading_error", "heading_command", "pitch_command", "yaw_error", "beta_hat", "alpha_hat"),
                    "rad"),
    "propeller_actual": "radps",
}
#: The first bytes of every MCAP file.
MCAP_MAGIC = b"\x89MCAP0\r\n"
#: Metadata record of a ``simulate`` log naming the inputs held constant (field -> value, SI).
HELD_INPUTS = "held_inputs"
#: Metadata record of a log whose fins are clipped: ``{"fin_limit_rad": limit}`` (the actuator figure's lines).
ACTUATOR_LIMITS = "actuator_limits"
#: Metadata record naming the vehicle flown: ``{"title": its file's [source] name}`` (the plots' titles).
VEHICLE = "vehicle"


def plot_records(*, held: Iterable[float] | None = None, fin_limit: float | None = None,
                 vehicle: str | None = None) -> dict:
    """The metadata records that let a log's plots show what its topics do not (every writer uses these).

    Parameters
    ----------
    held : sequence of 3 float, optional
        The inputs (rudder rad, stern plane rad, propeller rad/s) of a 6-DOF yaw run: its stern plane and
        propeller are held there (at trim) and are not in its topics.
    fin_limit : float, optional
        The fin saturation, rad, when the run clips its fins.
    vehicle : str, optional
        The vehicle flown: its title (its file's ``[source] name``), named in the plots' titles.

    Returns
    -------
    dict
        ``{HELD_INPUTS: {...}}``, ``{ACTUATOR_LIMITS: {"fin_limit_rad": ...}}`` and/or ``{VEHICLE: {...}}``
        (empty: none).
    """
    out: dict[str, dict[str, Any]] = {}
    if vehicle:
        out[VEHICLE] = {"title": str(vehicle)}
    if held is not None:
        u = [float(x) for x in held]
        out[HELD_INPUTS] = {"stern_plane_actual": u[1], "propeller_actual": u[2]}
    if fin_limit is not None:
        out[ACTUATOR_LIMITS] = {"fin_limit_rad": float(fin_limit)}
    return out


@dataclasses.dataclass(frozen=True)
class RunLog:
    """One run read back from an auvcli MCAP log.

    Attributes
    ----------
    source : str
        The file read (as given).
    kind : str
        ``"simulate"`` or ``"mission"`` (see the module table).
    t : ndarray, (n,)
        Sample times from the first sample, s.
    fields : dict of str -> ndarray (n,)
        Every field of ``/state``, ``/control`` and ``/reference`` (in that order, SI), then the held
        inputs of a ``simulate`` log.
    state_names : tuple of str
        The fields of ``/state``.
    metadata : dict
        The log's metadata records, JSON-decoded.
    waypoints : ndarray (k, 3) or None
        Mission waypoints, NED, m (``/mission/path``; None in a ``simulate`` log).
    """

    source: str
    kind: str
    t: np.ndarray
    fields: dict
    state_names: tuple
    metadata: dict
    waypoints: np.ndarray | None = None

    def has(self, *names: str) -> bool:
        """Whether every field in ``names`` is in the log."""
        return all(n in self.fields for n in names)

    def unit(self, name: str) -> str:
        """The unit suffix of field ``name`` (``""``: dimensionless); the depth error's from the law that flew."""
        if name == "depth_error":  # SMC tracks z - z_d (m), PID theta - theta_d (rad)
            design = self.metadata.get("design") or {}
            return "m" if "depth" in design else "rad" if "pitch" in design else ""
        return UNITS.get(name, "")

    def column(self, name: str) -> str:
        """The table's column name of field ``name``: the name and its unit (``psi_rad``)."""
        u = self.unit(name)
        return f"{name}_{u}" if u else name

    def table(self) -> pd.DataFrame:
        """The run as a :class:`pandas.DataFrame`: ``t_s`` then one column per field with its unit in the name."""
        import pandas as pd

        cols = {"t_s": self.t}
        cols.update({self.column(k): v for k, v in self.fields.items()})
        return pd.DataFrame(cols)


def decoded_topics(source: str | os.PathLike[str] | bytes, topics: Iterable[str] | None = None
                   ) -> tuple[dict[str, tuple[np.ndarray, list]], dict[str, Any], dict[str, dict]]:
    """The JSON messages of an MCAP file, decoded, by topic (in log-time order), and its metadata.

    Parameters
    ----------
    source : path or bytes
        The file, or its bytes.
    topics : iterable of str, optional
        Topics to decode (default: all).

    Returns
    -------
    (messages, metadata, schemas)
        ``messages[topic] = (log times ns int64 (n,), list of n decoded messages)``; ``metadata[name]`` the
        record's ``json`` value decoded (else the record as a dict); ``schemas[topic]`` the decoded JSON
        Schema of the topic's channel.

    Raises
    ------
    mcap.exceptions.McapError, OSError, ValueError
        An unreadable or damaged file (callers turn them into one line).
    """
    from mcap.reader import make_reader

    fh = io.BytesIO(source) if isinstance(source, bytes) else open(source, "rb")  # noqa: SIM115
    with fh:
        reader = make_reader(fh)
        summary = reader.get_summary()
        chans = summary.channels.values() if summary is not None else ()
        schemas = {c.topic: json.loads(summary.schemas[c.schema_id].data) for c in chans
                   if c.schema_id in summary.schemas and summary.schemas[c.schema_id].encoding == "jsonschema"}
        data: dict[str, list[bytes]] = {}
        times: dict[str, list[int]] = {}
        wanted = None if topics is None else list(topics)
        for _, channel, message in reader.iter_messages(topics=wanted, log_time_order=True):
            data.setdefault(channel.topic, []).append(message.data)
            times.setdefault(channel.topic, []).append(message.log_time)
        meta = {m.name: json.loads(m.metadata["json"]) if "json" in m.metadata else dict(m.metadata)
                for m in reader.iter_metadata()}
    # one json.loads of all a topic's messages as one array (the same values as one call per message)
    out = {tp: (np.array(times[tp], dtype=np.int64), json.loads(b"[" + b",".join(d) + b"]"))
           for tp, d in data.items()}
    return out, meta, schemas


def read_log(source: str | os.PathLike[str] | bytes, *, name: str | None = None) -> RunLog:
    """Read an auvcli run log (``simulate``, ``reproduce-paper`` or ``follow``) into a :class:`RunLog`.

    Parameters
    ----------
    source : path or bytes
        The MCAP file, or its bytes.
    name : str, optional
        How messages name the log (default: the path as given).

    Returns
    -------
    RunLog

    Raises
    ------
    UsageError
        One line naming the file: missing, a folder, not a regular file (a FIFO), unreadable, not an MCAP file,
        or not an auvcli run log.
    """
    shown = name or (str(source) if not isinstance(source, bytes) else "the log")
    if not isinstance(source, bytes):
        p = Path(source)
        if not p.exists():
            raise UsageError(f"{shown}: no such file; name an MCAP log written by auvcli "
                             "(simulate --out, follow, reproduce-paper)")
        if p.is_dir():
            raise UsageError(f"{shown}: is a folder; name an MCAP log file (e.g. {shown.rstrip('/')}/run.mcap)")
        if not p.is_file():  # a FIFO, a socket or a device: reading it would block or never end
            raise UsageError(f"{shown}: not a regular file (a FIFO, socket or device); name an MCAP log file "
                             "written by auvcli")
    head = source[:8] if isinstance(source, bytes) else _head(source)
    if head != MCAP_MAGIC:
        raise UsageError(f"{shown}: not an MCAP file (it does not start with the MCAP magic bytes); name an MCAP "
                         "log written by auvcli")
    try:
        msgs, meta, schemas = decoded_topics(source, (*TOPICS, PATH_TOPIC))
    except OSError as exc:
        raise UsageError(f"{shown}: cannot read it: {exc.strerror or exc}") from None
    except Exception as exc:  # noqa: BLE001 - the mcap package's errors have no common base worth naming
        raise UsageError(f"{shown}: a damaged MCAP file ({type(exc).__name__}: {str(exc)[:80]}); "
                         "name a complete MCAP log written by auvcli") from None
    return _run_log(shown, msgs, meta, schemas)


def _head(path: str | os.PathLike[str]) -> bytes:
    """The first 8 bytes of a file; a :class:`UsageError` naming it when it cannot be read."""
    try:
        with open(path, "rb") as fh:
            return fh.read(8)
    except OSError as exc:
        raise UsageError(f"{path}: cannot read it: {exc.strerror or exc}") from None


def _run_log(shown: str, msgs: dict, meta: dict, schemas: dict) -> RunLog:
    """The :class:`RunLog` of decoded topics; a :class:`UsageError` when they are not an auvcli run log."""
    missing = [tp for tp in TOPICS if tp not in msgs]
    titles = {tp: str((schemas.get(tp) or {}).get("title", "")) for tp in TOPICS}
    if missing or not all(t.startswith("auvcli.") for t in titles.values()):
        what = f"no {', '.join(missing)} topic" if missing else "its topics are not in auvcli schemas"
        raise UsageError(f"{shown}: not an auvcli run log ({what}); auvcli plot reads the logs of "
                         "simulate --out, follow and reproduce-paper")
    t_ns = msgs["/state"][0]
    if len(t_ns) == 0:
        raise UsageError(f"{shown}: the log has no samples")
    fields: dict[str, np.ndarray] = {}
    state_names: tuple = ()
    for tp in TOPICS:
        ns, rows = msgs[tp]
        names = [str(f) for f in schemas[tp].get("required") or (rows[0].keys() if rows else ())]
        if len(ns) != len(t_ns) or np.any(ns != t_ns):
            raise UsageError(f"{shown}: not an auvcli run log (topic {tp} is not sampled with /state)")
        try:
            values = np.array([[r[f] for f in names] for r in rows], dtype=float).reshape(len(rows), len(names))
        except (KeyError, TypeError, ValueError):
            raise UsageError(f"{shown}: not an auvcli run log (a {tp} message lacks a number of its "
                             "schema)") from None
        if tp == "/state":
            state_names = tuple(names)
        fields.update({f: values[:, j] for j, f in enumerate(names)})
    held = meta.get(HELD_INPUTS) or {}
    fields.update({str(k): np.full(len(t_ns), float(v)) for k, v in held.items() if str(k) not in fields})
    waypoints = None
    if PATH_TOPIC in msgs and msgs[PATH_TOPIC][1]:
        poses = msgs[PATH_TOPIC][1][0].get("poses") or []
        waypoints = np.array([[p["position"][k] for k in "xyz"] for p in poses], dtype=float).reshape(-1, 3)
    kind = "mission" if titles["/control"] == "auvcli.MissionControl" else "simulate"
    t = (t_ns - t_ns[0]) / 1e9
    return RunLog(shown, kind, t, fields, state_names, meta, waypoints)
