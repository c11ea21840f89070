# test_repl.py - scripted `ctl repl` sessions: definitions, moves, errors, :save replayed by `ctl run`
import io
import json
import re
import subprocess
import sys

import pytest

from ctl_lang.repl import Session, main
from ctl_lang.repl.input import needs_more
from ctl_lang.syntax import ast, parse

# a wall 5 mm away; the approach under force control, then a slide along the wall
DEFS = """\
world wall { gap = 5 mm }
param press = 10 N
frame f {
    origin at tool
    orientation fixed to tool
}
"""
APPROACH = """\
move compliantly in f {
    x:  velocity 0 mm/s
    y:  force press using PI
    az: velocity 0 rad/s
} until y force > 9 N for 0.2 s
"""
SLIDE = """\
move compliantly in f {
    x: velocity 5 mm/s
    y: force press
    az: velocity 0 rad/s
} until {
    time > 0.6 s        => next
    y force < 0.5 N     => fail "lost contact"
}
"""


def run_session(script: str, *args, json_lines: bool = True):
    """Run a scripted session in-process; (exit code, stdout, stderr)."""
    out, err = io.StringIO(), io.StringIO()
    kwargs = dict(json_lines=json_lines, interactive=False, stdin=io.StringIO(script), stdout=out,
                  stderr=err)
    for a in args:
        kwargs.update(a)
    code = main(**kwargs)
    return code, out.getvalue(), err.getvalue()


def records(stdout: str) -> list[dict]:
    return [json.loads(line) for line in stdout.splitlines() if line.strip()]


def ctl(*argv, cwd, **kw):
    """The real CLI in a subprocess, in ``cwd`` (where `ctl run` writes its default trace)."""
    return subprocess.run([sys.executable, "-m", "ctl_lang", *argv], capture_output=True, text=True,
                          timeout=120, cwd=cwd, **kw)


def fired_index(program_text: str, fired_line: int) -> int:
    """Which line of its move's `until` a `ctl run` fired_line is (layout-independent)."""
    for node in ast.walk(parse(program_text)):
        if isinstance(node, ast.MoveStmt) and node.until:
            for i, u in enumerate(node.until.lines):
                if u.span.line == fired_line or (not node.until.block and node.until.span.line == fired_line):
                    return i
    raise AssertionError(f"no until line at line {fired_line}")


def assert_same_outcomes(repl_moves: list[dict], run_json: dict, saved_text: str):
    assert len(repl_moves) == len(run_json["moves"])
    for a, b in zip(repl_moves, run_json["moves"]):
        assert a["outcome"] == b["outcome"]
        assert a["fired_index"] == fired_index(saved_text, b["fired_line"])
        assert a["t_start"] == pytest.approx(b["t_start"], abs=1e-9)
        assert a["t_end"] == pytest.approx(b["t_end"], abs=1e-9)
        for k in ("fx", "fy", "mz", "x", "y", "az"):
            assert a["final"][k] == pytest.approx(b["final"][k], abs=1e-6), k


# ---- multi-line entry ------------------------------------------------------------------------

@pytest.mark.parametrize("text, more", [
    ("param a = 1 mm/s", False),
    ("param a =", True),
    ("move compliantly in f {", True),
    ("move compliantly in f {\n    x: velocity 0 mm/s", True),
    ("move compliantly in f { x: velocity 0 mm/s } until", True),
    ("move compliantly in f { x: velocity 0 mm/s } until {\n  time > 1 s => done", True),
    ("move compliantly in f { x: velocity 0 mm/s } until time > 1 s", False),
    # a move without `until` waits for one more line (the until usually follows the brace)
    ("move compliantly in f { x: velocity 0 mm/s }", True),
    ("move compliantly in f { x: velocity 0 mm/s }\n", False),
    ("move compliantly in f { x: velocity 0 mm/s }\nuntil time > 1 s", False),
    ("task t {\n\n", True),  # empty lines inside a block do not end it
    ("param a = 1 mm/s 3", False),  # a syntax error is complete: it gets reported
    (":save out.ctl", False),
    # an unterminated string is an error at once (a string ends on its line); waiting for more
    # made every later line, `:list` included, part of the string
    ('move compliantly in f { x: velocity 0 mm/s } until { time > 1 s => fail "open', False),
])
def test_needs_more(text, more):
    assert needs_more(text) is more


# ---- the scripted session of the issue ----------------------------------------------------------

def test_scripted_session_survives_errors_and_saves_a_program_that_replays(tmp_path):
    saved = tmp_path / "session.ctl"
    script = (DEFS + APPROACH
              + "y: force 10 mm/s\n"                       # a syntax error: not a statement
              + "move compliantly in f { x: velocity 0 mm/s  y: force 10 mm/s  az: velocity 0 rad/s }"
                " until time > 1 s\n"                    # a unit error inside a move
              + SLIDE
              + f":save {saved}\n")
    code, out, err = run_session(script)
    assert code == 0
    recs = records(out)
    errors = [r for r in recs if "error" in r]
    runs = [r for r in recs if "moves" in r]
    assert len(errors) == 2 and len(runs) == 2  # both errors shown, both moves ran
    # the errors name the entry and carry the caret in the text as it was typed
    assert "<in 5>:1:1:" in err and "<in 6>:1:" in err
    unit_error = next(e for e in errors if e["input"] == 6)["error"][0]
    assert unit_error["file"] == "<in 6>" and unit_error["line"] == 1
    caret_line = err.splitlines()[[i for i, l in enumerate(err.splitlines()) if "<in 6>" in l][0] + 2]
    assert caret_line.strip().startswith("^")
    # the approach ends on its force condition, the slide on its time (not on lost contact)
    assert runs[0]["moves"][0]["fired_text"] == "y force > 9 N for 0.2 s"
    assert runs[1]["moves"][0]["fired_index"] == 0 and runs[1]["moves"][0]["outcome"] == "next"
    # the slide started where the approach ended: the world state carried over
    assert runs[1]["moves"][0]["t_start"] > runs[0]["moves"][0]["t_end"]
    assert runs[1]["moves"][0]["final"]["fy"] > 5
    # the saved program replays to the same outcomes through the real CLI
    text = saved.read_text()
    assert "world wall" in text and text.count("move compliantly") == 2
    result = ctl("run", str(saved), "--json", "--trace", str(tmp_path / "t.csv"), cwd=tmp_path)
    assert result.returncode == 0, result.stderr
    assert_same_outcomes([m for r in runs for m in r["moves"]], json.loads(result.stdout), text)


def test_a_redefined_param_keeps_its_old_value_for_the_moves_that_used_it(tmp_path):
    saved = tmp_path / "redef.ctl"
    hold = "move compliantly in f { x: velocity 0 mm/s  y: force press  az: velocity 0 rad/s } until time > 0.4 s\n"
    script = DEFS + APPROACH + hold + "param press = 15 N\n" + hold + f":save {saved}\n"
    code, out, err = run_session(script)
    runs = [r for r in records(out) if "moves" in r]
    assert len(runs) == 3
    # the force followed the redefinition in the session
    assert runs[1]["moves"][0]["final"]["fy"] < 12 < runs[2]["moves"][0]["final"]["fy"]
    text = saved.read_text()
    program = parse(text)
    params = {s.name: s for s in program.statements if isinstance(s, ast.ParamStmt)}
    assert set(params) == {"press", "press_2"}
    assert params["press"].value.value == 15 and params["press_2"].value.value == 10
    moves = [s for s in program.statements if isinstance(s, ast.MoveStmt)]
    forces = [next(d for d in m.items if d.direction == "y").value.id for m in moves]
    assert forces == ["press_2", "press_2", "press"]
    result = ctl("run", str(saved), "--json", cwd=tmp_path)
    assert result.returncode == 0, result.stderr
    assert_same_outcomes([m for r in runs for m in r["moves"]], json.loads(result.stdout), text)


def test_a_task_defined_then_run_twice_with_arguments(tmp_path):
    saved = tmp_path / "task.ctl"
    script = DEFS + """\
task press_on(f = press) {
    move compliantly in f {
        x: velocity 0 mm/s
        y: force f
        az: velocity 0 rad/s
    } until y force > 0.9 * f for 0.2 s
    move compliantly in f {
        x: velocity 2 mm/s
        y: force f
        az: velocity 0 rad/s
    } until time > 0.3 s
}
run press_on
run press_on(f = 20 N)
""" + f":save {saved}\n"
    code, out, err = run_session(script)
    runs = [r for r in records(out) if "moves" in r]
    assert [len(r["moves"]) for r in runs] == [2, 2]
    assert all(m["task"] == "press_on" for r in runs for m in r["moves"])
    assert runs[1]["moves"][0]["fired_text"] == "y force > 0.9 * f for 0.2 s"
    text = saved.read_text()
    assert "run press_on\nrun press_on(f = 20 N)" in text
    result = ctl("run", str(saved), "--json", cwd=tmp_path)
    assert result.returncode == 0, result.stderr
    assert_same_outcomes([m for r in runs for m in r["moves"]], json.loads(result.stdout), text)


def test_done_in_a_bare_move_does_not_swallow_the_next_move_on_replay(tmp_path):
    saved = tmp_path / "done.ctl"
    done = APPROACH.replace("until y force > 9 N for 0.2 s", "until y force > 9 N for 0.2 s => done")
    hold = "move compliantly in f { x: velocity 1 mm/s  y: force press  az: velocity 0 rad/s } until time > 0.2 s\n"
    code, out, err = run_session(DEFS + done + hold + f":save {saved}\n")
    runs = [r for r in records(out) if "moves" in r]
    assert [r["moves"][0]["outcome"] for r in runs] == ["done", "next"]
    text = saved.read_text()
    result = ctl("run", str(saved), "--json", cwd=tmp_path)
    assert result.returncode == 0, result.stderr
    assert_same_outcomes([m for r in runs for m in r["moves"]], json.loads(result.stdout), text)


# ---- commands ------------------------------------------------------------------------------

def _session():
    lines: list[str] = []
    s = Session("wall", out=lines.append, err=lines.append)
    return s, lines


def test_undo_of_a_move_replays_the_world_without_it():
    s, lines = _session()
    for text in (DEFS, APPROACH):
        assert s.submit(text)
    after_approach = s.backend.read()
    assert s.submit(SLIDE)
    moved = s.backend.read()
    assert moved.pose.x > after_approach.pose.x + 1  # the slide went along x
    assert s.submit(":undo")
    back = s.backend.read()
    assert back.t == pytest.approx(after_approach.t)
    assert back.pose == pytest.approx(after_approach.pose)
    assert back.wrench == pytest.approx(after_approach.wrench)
    assert [r.entry.number for r in s.episode()] == [2]
    assert any("replayed" in l for l in lines)


def test_undo_of_a_definition_brings_the_old_one_back():
    s, lines = _session()
    assert s.submit("param press = 10 N")
    assert s.submit("param press = 15 N")
    assert s.submit(":undo")
    assert s.defs()[("param", "press")].text == "param press = 10 N"
    assert s.submit(":undo")
    assert ("param", "press") not in s.defs()
    assert s.submit(":undo") and lines[-1] == "nothing to undo"


def test_world_and_reset_put_the_world_in_its_start_state():
    s, lines = _session()
    assert s.submit(DEFS) and s.submit(APPROACH)
    assert s.backend.read().t > 0
    assert s.submit(":reset")
    assert s.backend.read().t == 0 and s.episode() == []
    assert s.submit(APPROACH) and len(s.episode()) == 1
    assert s.submit(":world contour")
    assert s.defs()[("world",)].text == "world contour" and s.episode() == []
    assert s.backend.read().t == 0
    assert not s.submit(":world nowhere")  # an unknown world is an error, the session goes on
    assert s.defs()[("world",)].text == "world contour"


def test_state_plan_trace_and_help(tmp_path):
    s, lines = _session()
    assert s.submit(":plan") and "no move has run yet" in lines[-1]
    assert s.submit(DEFS) and s.submit(APPROACH)
    assert s.submit(":state")
    state = lines[-1]
    assert "world wall { gap = 5 mm }" in state and "since the start state: 1 execution" in state
    assert "params       press" in state and "frames       f" in state
    assert s.submit(":plan")
    plan = lines[-1]  # the table and prediction lines of `ctl compile`, with units
    assert re.search(r"\by +force +10 N +PI kp 1, ki 11 /s \(designed\) +3\.52 mm/\(s\*N\)", plan)
    assert "y: approach 35.2 mm/s" in plan and "stable (gain margin" in plan
    assert "True" not in plan and "stable_with_one_more_tick" not in plan
    csv = tmp_path / "t.csv"
    assert s.submit(f":trace {csv}")
    header = csv.read_text().splitlines()[0].split(",")
    assert {"t", "x", "y", "fx", "fy"} <= set(header)
    assert len(csv.read_text().splitlines()) > 10
    assert s.submit(":help") and ":save FILE" in lines[-1]
    assert not s.submit(":svae x.ctl")
    assert "did you mean :save?" in lines[-1]


def test_load_enters_a_file_and_reports_errors_at_its_lines(tmp_path):
    good = tmp_path / "good.ctl"
    good.write_text(DEFS + APPROACH)
    bad = tmp_path / "bad.ctl"
    bad.write_text("param a = 1 N\n\nframe g {\n    origin at nowhere\n}\n")
    s, lines = _session()
    assert s.submit(f":load {good}")
    assert len(s.episode()) == 1 and ("frame", "f") in s.defs()
    assert not s.submit(f":load {bad}")
    assert any(l.startswith(f"{bad}:4:") for l in lines)
    assert not s.submit(":load /no/such/file.ctl")
    assert "no such file" in lines[-1]


def test_strict_mode_stops_at_the_first_rejected_entry():
    code, out, err = run_session("param a = 1 N\nparam b = \n\n:quit\n", json_lines=False)
    # an unfinished statement at the end of input is reported, the session still ends with 0
    code, out, err = run_session("param a = 1 N\nparam b = 2 N 3\nparam c = 1 N\n", json_lines=False)
    assert code == 0 and "param c = 1 N (defined)" in out
    code, out, err = run_session("param a = 1 N\nparam b = 2 N 3\nparam c = 1 N\n", {"strict": True},
                                 json_lines=False)
    assert code == 2 and "param c" not in out


def test_ctl_repl_reads_stdin_when_it_is_not_a_terminal(tmp_path):
    saved = tmp_path / "cli.ctl"
    script = DEFS + APPROACH + f":save {saved}\n:quit\nparam never = 1 N\n"
    result = ctl("repl", input=script, cwd=tmp_path)
    assert result.returncode == 0, result.stderr
    assert "[4] move → next" in result.stdout
    assert "fired  y force > 9 N for 0.2 s" in result.stdout
    assert "param never" not in result.stdout  # :quit ended the session
    assert saved.exists()


def test_history_file_can_be_moved_with_an_environment_variable(tmp_path, monkeypatch):
    from ctl_lang.repl.terminal import history_path
    monkeypatch.setenv("CTL_REPL_HISTORY", str(tmp_path / "h"))
    assert history_path() == tmp_path / "h"
    monkeypatch.delenv("CTL_REPL_HISTORY")
    monkeypatch.setenv("XDG_DATA_HOME", str(tmp_path / "data"))
    assert history_path() == tmp_path / "data" / "ctl_lang" / "repl_history"


def test_ctl_repl_file_enters_the_program_first(tmp_path):
    program = tmp_path / "p.ctl"
    program.write_text(DEFS + APPROACH)
    result = ctl("repl", str(program), "--json", input=":state\n", cwd=tmp_path)
    assert result.returncode == 0, result.stderr
    runs = [r for r in records(result.stdout) if "moves" in r]
    assert len(runs) == 1 and runs[0]["moves"][0]["file"] == str(program)
    assert runs[0]["moves"][0]["line"] == 7  # the move's line in the file
    assert "since the start state: 1 execution" in result.stderr  # --json: messages on stderr


def test_plot_writes_a_png(tmp_path):
    pytest.importorskip("ctl_lang.runtime.plot")
    s, lines = _session()
    assert s.submit(DEFS) and s.submit(APPROACH)
    png = tmp_path / "p.png"
    assert s.submit(f":plot {png}")
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_max_time_stops_a_move_that_never_ends():
    hold = "move compliantly in f { x: velocity 1 mm/s  y: force press  az: velocity 0 rad/s }\n\n"
    code, out, err = run_session(DEFS + hold + hold, {"max_time": 0.5})
    runs = [r for r in records(out) if "moves" in r]
    assert [r["outcome"] for r in runs] == ["stopped", "stopped"]
    assert all(r["interrupted"] for r in runs)
    assert runs[1]["moves"][0]["t_end"] - runs[1]["moves"][0]["t_start"] == pytest.approx(0.5, abs=0.05)
    assert "never ends by itself" in err  # the checker's warning was shown
