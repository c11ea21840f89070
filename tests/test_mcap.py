# test_mcap.py - `ctl run --trace run.mcap`: the MCAP trace holds what the CSV holds, plus events
import json
import math

import numpy as np
import pytest

pytest.importorskip("pymunk")
pytest.importorskip("mcap")

from mcap.reader import make_reader  # noqa: E402

from ctl_lang.cli import main  # noqa: E402
from ctl_lang.runtime import read_csv  # noqa: E402
from ctl_lang.runtime.mcap_trace import channel_groups, read_mcap_columns  # noqa: E402

PROGRAM = """\
world wall
frame f { origin at tool  orientation fixed to tool }
move compliantly in f {
    x:  velocity 0 mm/s
    y:  force 10 N using PI
    az: velocity 0 rad/s
} until y force > 9 N for 0.2 s
move compliantly in f {
    x:  velocity 5 mm/s
    y:  force 10 N using PI
    az: velocity 0 rad/s
} until time > 0.5 s => done
"""


def _run(tmp_path, source, trace, capsys, *extra):
    prog = tmp_path / "p.ctl"
    prog.write_text(source, encoding="utf-8")
    code = main(["run", str(prog), "--json", "--trace", str(tmp_path / trace), *extra])
    return code, json.loads(capsys.readouterr().out)


def test_mcap_trace_holds_the_csv_columns_and_the_events(tmp_path, capsys):
    code_csv, summary_csv = _run(tmp_path, PROGRAM, "run.csv", capsys)
    code_mcap, summary = _run(tmp_path, PROGRAM, "run.mcap", capsys)
    assert code_csv == code_mcap == 0
    assert summary["trace"] == str(tmp_path / "run.mcap")

    csv = read_csv(str(tmp_path / "run.csv"))
    columns, events = read_mcap_columns(str(tmp_path / "run.mcap"))
    assert set(columns) == set(csv.columns) - {"outcome"}
    for name in columns:
        got = np.array([math.nan if v is None else v for v in columns[name]], dtype=float)
        np.testing.assert_allclose(got, csv[name], rtol=1e-9, atol=1e-9, equal_nan=True,
                                   err_msg=name)

    # one start and one end event per move, then the run's end; they agree with --json
    ends = [e for e in events if e["kind"] == "move_end"]
    assert [e["kind"] for e in events].count("move_start") == len(summary["moves"]) == 2
    for end, move in zip(ends, summary["moves"]):
        assert (end["fired_line"], end["outcome"], end["t"]) == \
               (move["fired_line"], move["outcome"], move["t_end"])
        assert end["fired"] == move["fired"]
    assert events[-1]["kind"] == "run_end" and events[-1]["outcome"] == "done"


def test_mcap_channels_have_json_schemas_and_robot_time(tmp_path, capsys):
    _run(tmp_path, PROGRAM, "run.mcap", capsys)
    csv_t = None
    with open(tmp_path / "run.mcap", "rb") as f:
        reader = make_reader(f)
        summary = reader.get_summary()
        topics = {c.topic: c for c in summary.channels.values()}
        for want in ("/pose", "/twist/commanded", "/twist/measured", "/wrench", "/setpoints",
                     "/task_frame", "/commanded_position", "/events", "/log", "/tool_pose"):
            assert want in topics, want
        for channel in topics.values():
            schema = summary.schemas[channel.schema_id]
            assert schema.encoding == "jsonschema" and channel.message_encoding == "json"
            assert json.loads(schema.data)["type"] == "object"
        metadata = {m.name: m.metadata for m in reader.iter_metadata()}
        assert metadata["ctl_lang"]["world"] == "wall"
        for _schema, channel, message in reader.iter_messages(topics=["/wrench"]):
            body = json.loads(message.data)
            assert message.log_time == round(body["t"] * 1e9)  # robot time, not wall clock
            assert set(body) == {"t", "fx", "fy", "mz"}
            csv_t = body["t"]
    assert csv_t is not None and csv_t > 0.5


def test_a_safe_stop_is_an_event_with_its_cause(tmp_path, capsys):
    source = PROGRAM.replace("world wall\n", "world wall\nrobot { limit force 5 N }\n")
    code, summary = _run(tmp_path, source, "stop.mcap", capsys)
    assert code == 3 and summary["outcome"] == "stopped"
    _, events = read_mcap_columns(str(tmp_path / "stop.mcap"))
    end = events[-1]
    assert end["kind"] == "run_end" and end["cause"] == "force limit"
    assert "force limit" in end["message"]
    stopped = [e for e in events if e["kind"] == "move_end"][-1]
    assert stopped["outcome"] == "stopped" and stopped["cause"] == "force limit"
    with open(tmp_path / "stop.mcap", "rb") as f:  # the same events as Foxglove Log lines
        logs = [json.loads(m.data) for _s, _c, m in make_reader(f).iter_messages(topics=["/log"])]
    assert [log["message"] for log in logs] == [e["text"] for e in events]
    assert logs[-1]["level"] == 3 and logs[0]["level"] == 2  # a safe stop is a warning


def test_channels_follow_the_traces_own_column_names():
    spatial = ("t", "move", "line", "x", "y", "z", "ax", "ay", "az", "tf_x", "tf_az", "fx", "fz",
               "mx", "vx", "wz", "mvz", "mwx", "sp_z", "cmd_z", "q1", "q6", "theta", "novel",
               "outcome")
    groups = channel_groups(spatial)
    assert groups["/pose"] == ["x", "y", "z", "ax", "ay", "az"]
    assert groups["/wrench"] == ["fx", "fz", "mx"]
    assert groups["/twist/measured"] == ["mvz", "mwx"]
    assert groups["/joints"] == ["q1", "q6"]
    assert groups["/run"] == ["move", "line", "theta", "novel"]  # nothing is dropped
    placed = [c for cols in groups.values() for c in cols]
    assert sorted(placed) == sorted(set(spatial) - {"t", "outcome"})


def test_csv_follows_plotjugglers_rules(tmp_path, capsys):
    _run(tmp_path, PROGRAM, "run.csv", capsys)
    lines = (tmp_path / "run.csv").read_text(encoding="utf-8").splitlines()
    header = lines[0].split(",")
    assert len(header) == len(set(header)) and all(h and h.strip() == h for h in header)
    t = np.array([float(line.split(",")[0]) for line in lines[1:]])
    assert header[0] == "t" and len(t) > 50 and np.all(np.diff(t) > 0)  # across the move change


def test_a_file_that_is_not_mcap_is_refused(tmp_path):
    bad = tmp_path / "bad.mcap"
    bad.write_bytes(b"not an mcap file at all")
    with pytest.raises(ValueError, match="not a readable MCAP trace"):
        read_mcap_columns(str(bad))


def test_a_spatial_run_gets_the_same_channels_from_its_own_columns(tmp_path, capsys):
    pytest.importorskip("mujoco")
    from pathlib import Path
    program = Path(__file__).resolve().parents[1] / "programs" / "press3d.ctl"
    for name in ("s.csv", "s.mcap"):
        assert main(["run", str(program), "--json", "--trace", str(tmp_path / name)]) == 0
        capsys.readouterr()
    csv = read_csv(str(tmp_path / "s.csv"))
    columns, events = read_mcap_columns(str(tmp_path / "s.mcap"))
    assert {"z", "ax", "fz", "mx", "wz", "sp_z", "tf_z"} <= set(columns)
    assert set(columns) == set(csv.columns) - {"outcome"}
    for name in ("z", "fz", "q1"):
        if name in columns:
            np.testing.assert_allclose(np.array(columns[name], dtype=float), csv[name], rtol=1e-9, atol=1e-9)
    assert events[-1]["outcome"] == "done"
