# mcap_trace.py - a run's trace as an MCAP file (Foxglove, PlotJuggler)
"""Write a run's trace as MCAP: one channel per group of trace columns, JSON messages with a
JSON schema each, timestamps in robot time.

``ctl run --trace run.mcap`` picks this writer by the file's extension. The channels are built
from the trace's own column names (:attr:`Trace.columns`), grouped by what the names say, so a
spatial trace (``x y z ax ay az``, ``fx … mz``, ``q1…q6``) gets the same channels as a planar one
without this module knowing either list:

================================  =============================================================
``/pose``                         measured tool pose, world: the direction columns ``x y z ax ay az``
``/task_frame``                   task-frame pose, world: ``tf_*``
``/wrench``                       measured wrench in the task frame: ``fx fy fz mx my mz``
``/twist/commanded``              commanded tool twist in the task frame: ``vx vy vz wx wy wz``
``/twist/measured``               measured tool twist in the task frame: ``mv*``, ``mw*``
``/setpoints``                    each direction's setpoint: ``sp_*`` (null when tracked)
``/commanded_position``           the position setpoint the backend integrated: ``cmd_*``
``/joints``                       joint angles ``q1…`` on an arm
``/run``                          every other numeric column (``move``, ``line``, ``theta``, …)
``/tool_pose``, ``/frame_pose``   ``foxglove.PoseInFrame`` of the tool and the task frame (in
                                  metres, as Foxglove's 3-D panel wants), for the 3-D view
``/events``                       move start and end: the `until` line that fired, the outcome,
                                  the fail message or the cause of a safe stop
``/log``                          the same events as ``foxglove.Log`` lines (Foxglove's Log
                                  panel): info, a fail as an error, a safe stop as a warning
================================  =============================================================

Every numeric message carries ``t`` (robot time, s) besides the log time (robot time, ns), and
its fields keep the trace's column names, so a curve in PlotJuggler is named as in the CSV.
Values are in the trace's canonical units (mm, N, N*mm, s, rad); a NaN (a tracked direction's
setpoint) is written as null, since JSON has no NaN.
"""

from __future__ import annotations

import json
import math
import re
from typing import Iterable, Optional

from ..space import SPATIAL

__all__ = ["write_mcap", "channel_groups", "read_mcap_columns"]

# The direction names of the planar and spatial spaces: pose columns are named by them.
_POSE = SPATIAL.directions
_WRENCH = tuple(SPATIAL.wrench_column(d) for d in SPATIAL.directions)
_TWIST = tuple(SPATIAL.twist_column(d) for d in SPATIAL.directions)

# (topic, rule): the first rule a column matches places it. Order matters: `mvx` must reach the
# measured twist before anything else claims it.
_RULES = (
    ("/pose", lambda c: c in _POSE),
    ("/task_frame", lambda c: c.startswith("tf_")),
    ("/wrench", lambda c: c in _WRENCH),
    ("/twist/commanded", lambda c: c in _TWIST),
    ("/twist/measured", lambda c: re.fullmatch(r"m[vw][a-z]", c) is not None),
    ("/setpoints", lambda c: c.startswith("sp_")),
    ("/commanded_position", lambda c: c.startswith("cmd_")),
    ("/joints", lambda c: re.fullmatch(r"q\d+", c) is not None),
)
_OTHER = "/run"
_TIME = "t"
_OUTCOME = "outcome"


def channel_groups(columns: Iterable[str]) -> dict[str, list[str]]:
    """Which numeric trace columns go to which topic (the time and outcome columns excluded)."""
    groups: dict[str, list[str]] = {}
    for col in columns:
        if col in (_TIME, _OUTCOME):
            continue
        topic = next((t for t, rule in _RULES if rule(col)), _OTHER)
        groups.setdefault(topic, []).append(col)
    return groups


def _numeric_schema(title: str, fields: list[str]) -> bytes:
    props = {_TIME: {"type": "number", "description": "robot time, s"}}
    for f in fields:
        props[f] = {"type": ["number", "null"]}
    return json.dumps({"title": title, "type": "object", "properties": props,
                       "required": [_TIME, *fields]}).encode()


_EVENT_SCHEMA = {
    "title": "ctl_lang.Event", "type": "object",
    "properties": {
        "t": {"type": "number", "description": "robot time, s"},
        "kind": {"type": "string", "enum": ["move_start", "move_end", "run_end"]},
        "move": {"type": ["integer", "null"]}, "task": {"type": ["string", "null"]},
        "line": {"type": ["integer", "null"]}, "fired_line": {"type": ["integer", "null"]},
        "fired": {"type": ["string", "null"]}, "outcome": {"type": ["string", "null"]},
        "message": {"type": ["string", "null"]}, "cause": {"type": ["string", "null"]},
        "text": {"type": "string", "description": "the event in one readable line"},
    },
}

# foxglove.Log: a line of Foxglove's Log panel (level 1 debug ... 5 fatal).
_LOG_SCHEMA = {
    "title": "foxglove.Log", "type": "object",
    "properties": {
        "timestamp": {"type": "object", "properties": {"sec": {"type": "integer"},
                                                       "nsec": {"type": "integer"}}},
        "level": {"type": "integer", "minimum": 0, "maximum": 5}, "message": {"type": "string"},
        "name": {"type": "string"}, "file": {"type": "string"}, "line": {"type": "integer"},
    },
}

# foxglove.PoseInFrame as Foxglove's JSON schema describes it (positions in metres).
_XYZ = {"type": "object", "properties": {k: {"type": "number"} for k in "xyz"}}
_POSE_IN_FRAME_SCHEMA = {
    "title": "foxglove.PoseInFrame", "type": "object",
    "properties": {
        "timestamp": {"type": "object", "properties": {"sec": {"type": "integer"},
                                                       "nsec": {"type": "integer"}}},
        "frame_id": {"type": "string"},
        "pose": {"type": "object", "properties": {
            "position": _XYZ,
            "orientation": {"type": "object",
                            "properties": {k: {"type": "number"} for k in "xyzw"}}}},
    },
}


def _ns(t: float) -> int:
    return max(0, int(round(t * 1e9)))


def _json_number(v: float) -> str:
    """A float as JSON: its repr (as json.dumps writes it), or null for a NaN or an infinity."""
    return repr(v) if math.isfinite(v) else "null"


def _quaternion(ax: float, ay: float, az: float) -> dict:
    """Quaternion of R = Rz(az)·Ry(ay)·Rx(ax) (the fixed-axis angles of the protocol)."""
    cx, sx = math.cos(ax / 2), math.sin(ax / 2)
    cy, sy = math.cos(ay / 2), math.sin(ay / 2)
    cz, sz = math.cos(az / 2), math.sin(az / 2)
    return {"x": sx * cy * cz - cx * sy * sz, "y": cx * sy * cz + sx * cy * sz,
            "z": cx * cy * sz - sx * sy * cz, "w": cx * cy * cz + sx * sy * sz}


def _pose_in_frame(t: float, get, prefix: str) -> dict:
    """A foxglove.PoseInFrame from the pose columns ``prefix + x``, … (mm → m)."""
    ns = _ns(t)

    def val(name):
        v = get(prefix + name)
        return 0.0 if v is None or not math.isfinite(v) else v
    return {"timestamp": {"sec": ns // 1_000_000_000, "nsec": ns % 1_000_000_000},
            "frame_id": "world",
            "pose": {"position": {"x": val("x") / 1000.0, "y": val("y") / 1000.0,
                                  "z": val("z") / 1000.0},
                     "orientation": _quaternion(val("ax"), val("ay"), val("az"))}}


def _events(result) -> list[dict]:
    """Move start/end and run end events from a RunResult (empty without one)."""
    if result is None:
        return []
    out = []
    for m in result.moves:
        out.append({"t": m.t_start, "kind": "move_start", "move": m.index, "task": m.task,
                    "line": m.line, "fired_line": None, "fired": None, "outcome": None,
                    "message": None, "cause": None,
                    "text": f"move {m.index + 1} (task {m.task}, line {m.line}) starts"})
        if m.fired_line is not None:
            why = f"line {m.fired_line} fired: {m.fired_text}"
        else:
            why = m.message or "no `until` line fired"
        msg = f' "{m.message}"' if m.outcome == "fail" and m.message else ""
        out.append({"t": m.t_end, "kind": "move_end", "move": m.index, "task": m.task,
                    "line": m.line, "fired_line": m.fired_line, "fired": m.fired_text,
                    "outcome": m.outcome, "message": m.message,
                    "cause": result.cause if m.outcome == "stopped" else None,
                    "text": f"move {m.index + 1} ends {m.outcome}{msg}: {why}"})
    t_end = result.moves[-1].t_end if result.moves else 0.0
    out.append({"t": t_end, "kind": "run_end", "move": None, "task": None, "line": None,
                "fired_line": None, "fired": None, "outcome": result.outcome,
                "message": result.message, "cause": result.cause,
                "text": f"run ends {result.outcome}: {result.message}"})
    return out


def write_mcap(trace, path: str, result=None, metadata: Optional[dict] = None) -> str:
    """Write ``trace`` (a :class:`~ctl_lang.runtime.trace.Trace`) to ``path`` as MCAP.

    ``result`` (the RunResult) adds the ``/events`` channel; ``metadata`` (str → str) is stored
    as the file's ``ctl_lang`` metadata record (program, world, backend, version, seed).
    Returns ``path``.
    """
    from mcap.writer import Writer

    columns = [c for c in trace.columns if c != _OUTCOME]
    groups = channel_groups(columns)
    data = {c: trace[c].tolist() for c in columns}
    times = data[_TIME]
    with open(path, "wb") as stream:
        writer = Writer(stream)
        writer.start(profile="", library="ctl_lang")
        if metadata:
            writer.add_metadata("ctl_lang", {str(k): str(v) for k, v in metadata.items()})
        channels = []
        for topic, fields in groups.items():
            sid = writer.register_schema(name=f"ctl_lang{topic.replace('/', '.')}",
                                         encoding="jsonschema",
                                         data=_numeric_schema(topic, fields))
            channels.append((writer.register_channel(topic=topic, message_encoding="json",
                                                     schema_id=sid), fields, f'{{"{_TIME}":'))
        pose_sid = writer.register_schema(name="foxglove.PoseInFrame", encoding="jsonschema",
                                          data=json.dumps(_POSE_IN_FRAME_SCHEMA).encode())
        pose_channels = []
        if "x" in data:
            pose_channels.append((writer.register_channel("/tool_pose", "json", pose_sid), ""))
        if "tf_x" in data:
            pose_channels.append((writer.register_channel("/frame_pose", "json", pose_sid), "tf_"))
        event_sid = writer.register_schema(name="ctl_lang.Event", encoding="jsonschema",
                                           data=json.dumps(_EVENT_SCHEMA).encode())
        event_ch = writer.register_channel("/events", "json", event_sid)
        log_sid = writer.register_schema(name="foxglove.Log", encoding="jsonschema",
                                         data=json.dumps(_LOG_SCHEMA).encode())
        event_ch = (event_ch, writer.register_channel("/log", "json", log_sid),
                    str((metadata or {}).get("program", "ctl_lang")))

        # Messages in time order, events interleaved where they happened.
        events = sorted(_events(result), key=lambda e: e["t"])
        k = 0
        for i, t in enumerate(times):
            while k < len(events) and events[k]["t"] <= t and events[k]["kind"] == "move_start":
                _add(writer, event_ch, events[k], k)
                k += 1
            ns = _ns(t)
            for ch, fields, head in channels:
                # the JSON text json.dumps would write (floats by repr, NaN as null), built
                # directly: a long run has tens of thousands of messages per channel
                body = head + repr(t) + "".join(f',"{f}":{_json_number(data[f][i])}' for f in fields)
                writer.add_message(ch, ns, (body + "}").encode(), ns, i)
            for ch, prefix in pose_channels:
                msg = _pose_in_frame(t, lambda n, i=i: data[n][i] if n in data else None, prefix)
                writer.add_message(ch, ns, json.dumps(msg).encode(), ns, i)
            while k < len(events) and events[k]["t"] <= t:
                _add(writer, event_ch, events[k], k)
                k += 1
        for j in range(k, len(events)):
            _add(writer, event_ch, events[j], j)
        writer.finish()
    return path


def _add(writer, channels: tuple, event: dict, seq: int) -> None:
    """An event on /events, and as a foxglove.Log line on /log."""
    events_ch, log_ch, name = channels
    ns = _ns(event["t"])
    writer.add_message(events_ch, ns, json.dumps(event).encode(), ns, seq)
    level = {"fail": 4, "stopped": 3}.get(event.get("outcome"), 2)  # ERROR, WARNING, INFO
    log = {"timestamp": {"sec": ns // 1_000_000_000, "nsec": ns % 1_000_000_000}, "level": level,
           "message": event["text"], "name": name, "file": name, "line": event.get("fired_line") or event.get("line") or 0}
    writer.add_message(log_ch, ns, json.dumps(log).encode(), ns, seq)


def read_mcap_columns(path: str) -> tuple[dict[str, list], list[dict]]:
    """Read an MCAP trace written by :func:`write_mcap` back: ``(columns, events)``.

    ``columns`` maps each trace column name (``t`` included) to its values in time order (None
    for a null); ``events`` is the ``/events`` channel's messages. Used by ``ctl identify`` and
    the tests; raises ValueError for a file that is not such a trace.
    """
    from mcap.exceptions import McapError
    from mcap.reader import make_reader

    per_topic: dict[str, list[dict]] = {}
    events: list[dict] = []
    try:
        with open(path, "rb") as stream:
            for _schema, channel, message in make_reader(stream).iter_messages(log_time_order=True):
                if channel.message_encoding != "json":
                    continue
                body = json.loads(message.data)
                if channel.topic == "/events":
                    events.append(body)
                elif channel.topic not in ("/tool_pose", "/frame_pose", "/log"):
                    per_topic.setdefault(channel.topic, []).append(body)
    except (McapError, ValueError, EOFError, OSError) as exc:
        raise ValueError(f"{path}: not a readable MCAP trace ({exc})") from None
    columns: dict[str, list] = {}
    for topic, messages in per_topic.items():
        if _TIME not in columns:
            columns[_TIME] = [m[_TIME] for m in messages]
        for name in messages[0]:
            if name != _TIME:
                columns[name] = [m.get(name) for m in messages]
    if _TIME not in columns:
        raise ValueError(f"{path}: no trace channels in this MCAP file")
    return columns, events
