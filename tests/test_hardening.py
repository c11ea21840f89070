# test_hardening.py - every class of hostile input, fault or signal ends in a clean error or a safe stop
"""One test (or a few) per class of issue 11.

Front-end classes run in-process (parse → check → lower); what a user sees at the command line
(exit codes, messages, traces) runs the real CLI in a subprocess. Nothing here may ever end
with exit 4 (internal error) or a signal.
"""

from __future__ import annotations

import json
import math
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from ctl_lang.check import check
from ctl_lang.compiler import lower
from ctl_lang.errors import CtlError, CtlSyntaxError, Diagnostic, render
from ctl_lang.runtime import execute, read_csv
from ctl_lang.syntax import parse

from runtime_fakes import SpringWall, expr, force, move, plan, until, vel

HEAD = """world wall
robot { limit force 60 N }
frame f {
    origin at tool
    orientation fixed to tool
}
"""
QUIET = "x: velocity 0 mm/s  y: force 5 N  az: velocity 0 rad/s"


def a_move(directions: str = QUIET, until_text: str = "time > 0.2 s") -> str:
    return f"move compliantly in f {{ {directions} }} until {until_text}\n"


def compile_text(text: str, path: str = "h.ctl"):
    program = parse(text, path)
    return lower(check(program, text, path))


def rejected(text: str) -> list[Diagnostic]:
    """The diagnostics of a program that must be rejected by the front end (a CtlError)."""
    with pytest.raises(CtlError) as info:
        compile_text(text)
    assert info.value.render(text)  # renders without trouble
    return info.value.diagnostics


def ctl(*argv, cwd, timeout=120, env=None, **kw):
    env = dict(env or os.environ, PYTHONUNBUFFERED="1")
    result = subprocess.run([sys.executable, "-m", "ctl_lang", *map(str, argv)], cwd=cwd, env=env,
                            capture_output=True, text=True, timeout=timeout, **kw)
    assert result.returncode not in (4,) and result.returncode >= 0, result.stderr
    return result


# ---- arithmetic: division by zero, overflow, NaN at check and at run time ----------------------

@pytest.mark.parametrize("text, words", [
    ("param n = 1e999 N - 1e999 N\n", "`1e999` is too large"),
    ("param n = 1e200 N * 1e200 * 1e200\n", "no finite value"),
    ("param n = 1 N / (2 mm - 2 mm)\n", "division by zero"),
    ("param n = 3.7 N * sin(1e309)\n", "`1e309` is too large"),
    ("param n = 3.7 N * sin(1e300 * 1e300)\n", "no finite value"),
    (HEAD + a_move("x: velocity 0 mm/s  y: force 1e309 N  az: velocity 0 rad/s"), "`1e309` is too large"),
    (HEAD + a_move(QUIET, "time > 0.1 s for 1e999 s"), "`1e999` is too large"),
    ("world wall\nrobot { limit force 1e400 N }\n", "`1e400` is too large"),
])
def test_non_finite_values_are_check_errors(text, words):
    diagnostics = rejected(text)
    assert any(words in d.message for d in diagnostics), [d.message for d in diagnostics]
    assert all(d.line > 0 for d in diagnostics)


def test_an_undefined_until_value_is_a_safe_stop_naming_the_line(tmp_path):
    # `x force / y force` before any contact: 0 / 0 in the tick loop
    backend = SpringWall(wall=20.0)
    p = plan(move([vel("x", 0.0), force("y", 5.0), vel("az", 0.0)],
                  until(("x force / y force > 0.3", "fail"), ("time > 1 s", "done"), line0=7)))
    path = str(tmp_path / "t.csv")
    r = execute(p, backend, trace_path=path)
    assert r.outcome == "stopped" and r.exit_code == 3 and r.cause == "undefined value"
    # the line is the expression's own (the CLI test below checks it against a file)
    assert "line 1: `x force / y force`" in r.message and "division by zero" in r.message
    assert tuple(backend.commands[-1]) == (0.0, 0.0, 0.0)
    on_disk = read_csv(path)
    assert len(on_disk) == 1 and on_disk.marks[0] == "stopped"  # the tick's row is kept


def test_an_undefined_setpoint_is_a_safe_stop_too(tmp_path):
    backend = SpringWall(wall=2.0)
    p = plan(move([vel("x", 0.0), force("y", 5.0, setpoint_expr=expr("5 N / (1 - ramp(1, 1, 1 s))")),
                   vel("az", 0.0)], until(("time > 1 s", "done"))))
    r = execute(p, backend, trace_path=str(tmp_path / "t.csv"))
    assert r.outcome == "stopped" and r.cause == "undefined value", r.message


def test_division_by_a_measurement_in_ctl_run(tmp_path):
    prog = tmp_path / "div.ctl"
    prog.write_text(HEAD + a_move(QUIET, '{\n    x force / y force > 0.3 => fail "slip"\n'
                                         "    time > 1 s => done\n}"))
    r = ctl("run", prog, "--trace", tmp_path / "t.csv", cwd=tmp_path)
    assert r.returncode == 3
    assert "line 8" in r.stderr and "division by zero" in r.stderr
    assert read_csv(str(tmp_path / "t.csv")).marks[0] == "stopped"


# ---- sane ranges for physical quantities -------------------------------------------------------

@pytest.mark.parametrize("setting, words", [
    ("compliance 1e-320 mm/N", "between 1e-06 and 100 mm/N"),
    ("rate 1e5 Hz", "between 0.1 and 10000 Hz"),
    ("rate 90 kHz", "between 0.1 and 10000 Hz"),
    ("position_loop omega = 1e200 rad/s", "between 0.01 and 1000 rad/s"),
    ("position_loop omega = 11 rad/s, zeta = 1e-9", "between 0.01 and 100"),
    ("compliance { x: 0.2 mm/N  y: 0.2 mm/N  az: 1e-30 rad/(N*mm) }", "between 1e-10 and 1 rad/(N*mm)"),
    ("limit velocity 1e9 mm/s", "between 0.001 and 100000 mm/s"),
])
def test_robot_quantities_have_sane_ranges(setting, words):
    text = f"world wall\nrobot {{ {setting} }}\n" + "\n".join(HEAD.splitlines()[2:]) + "\n" + a_move()
    diagnostics = rejected(text)
    (d,) = [d for d in diagnostics if "must be between" in d.message]
    assert words in d.message and d.line == 2


def test_a_tiny_compliance_no_longer_kills_the_process(tmp_path):
    prog = tmp_path / "c.ctl"
    prog.write_text("world wall\nrobot { compliance 1e-320 mm/N }\n" + "\n".join(HEAD.splitlines()[2:])
                    + "\n" + a_move())
    r = ctl("run", prog, cwd=tmp_path)
    assert r.returncode == 2 and "the compliance must be between" in r.stderr


# ---- output files ------------------------------------------------------------------------------

@pytest.fixture
def quick(tmp_path) -> Path:
    prog = tmp_path / "q.ctl"
    prog.write_text(HEAD + a_move())
    return prog


@pytest.mark.parametrize("target, words", [
    ("{tmp}", "is a folder"),
    ("/nonexistent/x.csv", "does not exist"),
])
def test_a_trace_that_cannot_be_opened_is_a_usage_error(quick, tmp_path, target, words):
    r = ctl("run", quick, "--trace", target.format(tmp=tmp_path), cwd=tmp_path)
    assert r.returncode == 2 and words in r.stderr


@pytest.mark.skipif(not os.path.exists("/dev/full"), reason="needs /dev/full")
def test_a_trace_that_fails_mid_run_is_a_safe_stop(quick, tmp_path):
    r = ctl("run", quick, "--trace", "/dev/full", cwd=tmp_path)
    assert r.returncode == 3 and "cannot write the trace /dev/full" in r.stderr


def test_a_full_disk_mid_run_keeps_the_rows_in_memory_and_stops(tmp_path):
    class FullFile:  # the trace file of a disk that fills up
        def write(self, text):
            raise OSError(28, "No space left on device")

        def flush(self):
            raise OSError(28, "No space left on device")

        def close(self):
            raise OSError(28, "No space left on device")

    backend = SpringWall(wall=2.0)
    p = plan(move([vel("x", 0.0), force("y", 5.0), vel("az", 0.0)], until(("time > 200 s", "done"))))
    from ctl_lang.runtime import executor
    real = executor.TraceWriter

    def writer(path, *columns):
        w = real(None, *columns)
        w.path, w._file = path, FullFile()
        return w
    executor.TraceWriter = writer
    try:
        r = execute(p, backend, trace_path="full.csv")
    finally:
        executor.TraceWriter = real
    assert r.outcome == "stopped" and r.cause == "trace error"
    assert "cannot write the trace full.csv: No space left on device" in r.message
    # the first block could not be written: its rows are kept in memory, the robot stopped
    assert len(r.trace) >= 4096 and tuple(backend.commands[-1]) == (0.0, 0.0, 0.0)


def test_plot_without_extension_prints_the_file_written(quick, tmp_path):
    r = ctl("run", quick, "--plot", tmp_path / "noext", cwd=tmp_path, timeout=300)
    assert r.returncode == 0
    assert f"plot:  {tmp_path / 'noext.png'}" in r.stdout and (tmp_path / "noext.png").is_file()


# ---- options -----------------------------------------------------------------------------------

@pytest.mark.parametrize("option, words", [
    (["--seed", "-1"], "--seed: must be between 0 and 4294967295"),
    (["--seed", "1e3"], "--seed: not a whole number"),
    (["--max-time", "nan"], "--max-time: must be a positive number"),
    (["--max-time", "-5"], "--max-time: must be a positive number"),
    (["--backend", "os:system"], "names the Python standard library"),
    (["--backend", "os:abort"], "names the Python standard library"),
    (["--backend", "a b:c"], "bad backend"),
])
def test_bad_options_are_usage_errors(quick, tmp_path, option, words):
    r = ctl("run", quick, *option, cwd=tmp_path)
    assert r.returncode == 2 and words in r.stderr, r.stderr


def test_a_backend_factory_that_fails_or_gives_no_backend_is_a_clean_error(quick, tmp_path):
    (tmp_path / "mybackends.py").write_text("def broken():\n    raise ValueError('no robot')\n"
                                            "def nothing():\n    return 42\n")
    r = ctl("run", quick, "--backend", "mybackends:broken", cwd=tmp_path)
    assert r.returncode == 2 and "cannot create backend" in r.stderr and "no robot" in r.stderr
    r = ctl("run", quick, "--backend", "mybackends:nothing", cwd=tmp_path)
    assert r.returncode == 2 and "did not give a backend" in r.stderr


def test_ctl_run_has_a_default_time_limit():
    from ctl_lang.cli import build_parser
    from ctl_lang.commands.run import DEFAULT_MAX_TIME
    args = build_parser().parse_args(["run", "p.ctl"])
    assert args.max_time == DEFAULT_MAX_TIME == 600.0
    assert math.isinf(build_parser().parse_args(["run", "p.ctl", "--max-time", "inf"]).max_time)


def test_a_run_that_never_ends_stops_at_its_time_limit(tmp_path):
    prog = tmp_path / "forever.ctl"
    prog.write_text(HEAD + a_move(QUIET, "time > 1e9 s"))
    r = ctl("run", prog, "--max-time", "2", "--json", cwd=tmp_path)
    out = json.loads(r.stdout)
    assert r.returncode == 3 and out["outcome"] == "stopped" and "time limit of 2 s" in out["message"]


# ---- default supervision limits ---------------------------------------------------------------

def test_a_velocity_move_into_the_wall_stops_at_the_default_force_limit(tmp_path):
    prog = tmp_path / "ram.ctl"
    prog.write_text("world wall\nframe f {\n    origin at tool\n    orientation fixed to tool\n}\n"
                    + a_move("x: velocity 0 mm/s  y: velocity 100 mm/s  az: velocity 0 rad/s", "time > 3 s"))
    r = ctl("run", prog, "--json", cwd=tmp_path)
    out = json.loads(r.stdout)
    assert r.returncode == 3 and "force limit exceeded" in out["message"] and "> 200 N" in out["message"]
    assert max(abs(m["final"]["fy"]) for m in out["moves"]) < 400.0  # was 28,069 N at 10 m/s


def test_the_compiler_warns_when_a_program_relies_on_a_default_limit():
    plan_ = compile_text("world wall\nframe f {\n    origin at tool\n    orientation fixed to tool\n}\n"
                         + a_move("x: velocity 0 mm/s  y: velocity 10000 mm/s  az: velocity 0 rad/s"))
    (w,) = [w for w in plan_.warnings if "default velocity limit of 500 mm/s" in w.message]
    assert w.line == 6
    assert plan_.robot.limits == {"force": None, "torque": None, "velocity": None}  # JSON unchanged
    assert plan_.robot.supervision_limits() == {"force": 200.0, "torque": 20000.0, "velocity": 500.0}
    own = compile_text(HEAD.replace("limit force 60 N", "limit force 60 N  limit velocity 20000 mm/s")
                       + a_move("x: velocity 0 mm/s  y: velocity 10000 mm/s  az: velocity 0 rad/s"))
    assert not [w for w in own.warnings if "velocity limit" in w.message]


# ---- strict JSON -------------------------------------------------------------------------------

def test_json_output_is_strict():
    from ctl_lang.commands.common import strict_json
    data = {"a": math.nan, "b": [math.inf, -math.inf, 1.5], "c": {"d": (2.0, math.nan)}}
    assert strict_json(data) == {"a": None, "b": [None, None, 1.5], "c": {"d": [2.0, None]}}


def test_run_json_parses_with_a_strict_parser(quick, tmp_path):
    r = ctl("run", quick, "--json", cwd=tmp_path)

    def no_constants(name):
        raise AssertionError(f"non-standard JSON constant {name}")
    json.loads(r.stdout, parse_constant=no_constants)


# ---- deep nesting, huge and odd files ----------------------------------------------------------

def test_task_chains_too_deep_are_an_error_not_a_crash():
    chain = "".join(f"task t{i} {{ run t{i + 1} }}\n" for i in range(950))
    text = HEAD + chain + "task t950 { " + a_move() + "}\nrun t0\n"
    (d,) = rejected(text)
    assert "951 levels deep" in d.message and "at most 100" in d.message


def test_a_chain_of_100_tasks_still_runs():
    chain = "".join(f"task t{i} {{ run t{i + 1} }}\n" for i in range(99))
    plan_ = compile_text(HEAD + chain + "task t99 { " + a_move() + "}\nrun t0\n")
    assert len(plan_.sequence) == 1


@pytest.mark.parametrize("make, words", [
    (lambda d: "/dev/zero", "not a regular file"),
    (lambda d: str(d), "is a folder"),
    (lambda d: _write(d / "bin.ctl", b"world wall\nparam a = 1 N \xff\n"), "2:15: not UTF-8 text"),
    (lambda d: _write(d / "big.ctl", b"#" * (64 * 1024 * 1024 + 10)), "larger than 64 MB"),
])
def test_program_files_of_any_kind_get_a_clean_message(tmp_path, make, words):
    target = make(tmp_path)
    r = ctl("check", target, cwd=tmp_path)
    assert r.returncode == 2 and words in r.stderr


def test_check_json_answers_for_an_unreadable_file(tmp_path):
    r = ctl("check", "--json", tmp_path / "missing.ctl", cwd=tmp_path)
    out = json.loads(r.stdout)
    assert r.returncode == 2 and out["ok"] is False and "no such file" in out["errors"][0]["message"]


def test_a_byte_order_mark_is_accepted(tmp_path):
    prog = _write(tmp_path / "bom.ctl", "\ufeff".encode() + (HEAD + a_move()).encode())
    assert ctl("check", prog, cwd=tmp_path).returncode == 0


def _write(path: Path, data: bytes) -> str:
    path.write_bytes(data)
    return str(path)


def _world(tmp_path, text: str) -> Path:
    (tmp_path / "w.toml").write_text(text)
    prog = tmp_path / "w.ctl"
    prog.write_text('world "w.toml"\n' + "\n".join(HEAD.splitlines()[1:]) + "\n" + a_move())
    return prog


@pytest.mark.parametrize("world, words", [
    ("a = " + "[" * 5000 + "]" * 5000 + "\n", "nested too deeply"),
    ('name = "t"\n[[path]]\nstart = [0, 10]\nsteps = [{ line = 10.0 }, { arc = 20.0, turn = "36000000 deg" }]\n',
     "at most 720 deg"),
    ('name = "t"\n[[segment]]\na = [0, 10]\nb = [1e300, 10]\n', "beyond the 10 km"),
])
def test_hostile_world_files_are_clean_errors(tmp_path, world, words):
    r = ctl("run", _world(tmp_path, world), cwd=tmp_path)
    assert r.returncode == 2 and words in r.stderr


def test_a_world_file_error_never_shows_the_file(tmp_path):
    secret = "TOKEN=hunter2-do-not-print"
    r = ctl("run", _world(tmp_path, f"{secret}\n"), cwd=tmp_path)
    assert r.returncode == 2 and "not valid TOML" in r.stderr and "hunter2" not in r.stderr


@pytest.mark.skipif(not os.path.exists("/proc/self/environ"), reason="needs /proc")
def test_proc_files_are_not_world_files(tmp_path):
    prog = tmp_path / "e.ctl"
    prog.write_text('world "/proc/self/environ"\n' + "\n".join(HEAD.splitlines()[1:]) + "\n" + a_move())
    r = ctl("run", prog, cwd=tmp_path, env=dict(os.environ, CTL_SECRET="s3cr3t-value"))
    assert r.returncode == 2 and "must be a regular file" in r.stderr and "s3cr3t" not in r.stderr


# ---- caches ------------------------------------------------------------------------------------

def test_caches_live_only_in_a_private_folder(tmp_path, monkeypatch):
    from ctl_lang import units
    from ctl_lang.syntax import parser
    shared = tmp_path / "shared"
    shared.mkdir()
    shared.chmod(0o777)
    monkeypatch.setenv("XDG_CACHE_HOME", str(shared))
    (shared / "ctl_lang").mkdir()
    (shared / "ctl_lang").chmod(0o777)  # anyone could plant a pickle here
    assert units.private_cache_dir() is None and parser._cache_path() is False
    (shared / "ctl_lang").chmod(0o700)
    assert parser._cache_path().startswith(str(shared / "ctl_lang"))
    assert not parser._cache_path().startswith(("/tmp/.lark", "/var/tmp"))


def test_a_tampered_units_memo_is_ignored(tmp_path):
    folder = tmp_path / "ctl_lang"
    folder.mkdir(mode=0o700)
    code = ("from ctl_lang.units import unit_info; print(unit_info('N').factor, unit_info('kN').factor)")
    env = dict(os.environ, XDG_CACHE_HOME=str(tmp_path))
    run = lambda: subprocess.run([sys.executable, "-c", code], env=env, capture_output=True, text=True,  # noqa: E731
                                 check=True).stdout.split()
    assert run() == ["1.0", "1000.0"]
    memo = json.loads((folder / "units.json").read_text())
    assert memo["version"] == 2 and "checksum" in memo
    # N scaled by 10: with the old checksum, then with a fresh one (the base units still catch it)
    memo["units"]["N"][0] = 10.0
    (folder / "units.json").write_text(json.dumps(memo))
    assert run()[0] == "1.0"
    from ctl_lang.units import _checksum
    memo["checksum"] = _checksum(memo["units"])
    (folder / "units.json").write_text(json.dumps(memo))
    assert run()[0] == "1.0"
    (folder / "units.json").write_text("{not json")
    assert run() == ["1.0", "1000.0"]


# ---- acceptance: keywords, shadowing, ramps ----------------------------------------------------

@pytest.mark.parametrize("text, word", [
    ("task go { }\ntaskgo { }\n", "taskgo"),
    ("task go { }\nrungo\n", "rungo"),
    ("world wall\nrobot { limitforce 60 N }\n", "limitforce"),
    ("paramspeed = 10 mm/s\n", "paramspeed"),
    (HEAD + "move compliantly in f { x: velocity 0 mm/s  y: force 5 N  az: velocity 0 rad/s } untiltime > 1 s\n",
     "untiltime"),
])
def test_keywords_need_a_word_boundary(text, word):
    with pytest.raises(CtlSyntaxError) as info:
        parse(text, "g.ctl")
    (d,) = info.value.diagnostics
    assert d.message == f"unknown word `{word}`" and "whole word" in d.hint


def test_names_that_start_with_a_keyword_are_still_names():
    program = parse("param taskgo = 1 N\nparam running = taskgo * 2\nframe tool_frame { origin at tool }\n")
    assert [s.name for s in program.statements] == ["taskgo", "running", "tool_frame"]


@pytest.mark.parametrize("text, words", [
    ("param time = 5 s\n", "a param cannot be named `time`"),
    ("param distance = 5 mm\n", "a param cannot be named `distance`"),
    (HEAD + "task t(time = 1 s) { " + a_move() + "}\n", "a task parameter cannot be named `time`"),
    (HEAD + a_move("x: velocity 0 mm/s  y: force ramp(5 N, 40 N, -1 s)  az: velocity 0 rad/s"),
     "the duration of `ramp` must be positive"),
])
def test_shadowed_measurements_and_negative_ramps_are_errors(text, words):
    assert any(words in d.message for d in rejected(text))


# ---- messages: carets, control characters, huge tokens -----------------------------------------

@pytest.mark.parametrize("breaker", ["\f", "\u2028", "\x1c", "\x85"])
def test_odd_line_breaks_in_comments_do_not_move_the_caret(breaker):
    text = f"# a comment{breaker} that goes on\nparam a = 10 mms\n"
    with pytest.raises(CtlError) as info:
        parse(text, "c.ctl")
    shown = info.value.render(text).splitlines()
    assert shown[0] == "c.ctl:2:14: unknown unit `mms`"
    assert shown[1] == "    param a = 10 mms" and shown[2] == "    " + " " * 13 + "^^^"


def test_fmt_keeps_a_comment_with_a_form_feed_whole():
    from ctl_lang.syntax.fmt import format_source
    out = format_source("param a = 1 N  # one\ftwo three\n")
    assert "two three" in out


def test_control_characters_never_reach_the_terminal():
    text = "param a = 1 N \x1b[2J\x1b]0;owned\x07\n"
    with pytest.raises(CtlError) as info:
        parse(text, "e.ctl")
    shown = info.value.render(text)
    assert "\x1b" not in shown and "\x07" not in shown and "\\x1b" in shown


def test_a_huge_bad_token_is_not_echoed_whole():
    token = "A" * 1_000_000
    text = f"param a = 1 N {token}\n"
    with pytest.raises(CtlError) as info:
        parse(text, "h.ctl")
    shown = info.value.render(text)
    assert len(shown) < 2000 and shown.count("A" * 50) <= 3


def test_render_windows_a_long_line_around_the_caret():
    line = "x" * 5000 + " bad " + "y" * 5000
    shown = render([Diagnostic("bad thing", 1, 5002, "l.ctl", end_col=5005)], line).splitlines()
    assert len(shown[1]) < 200 and shown[1][shown[2].index("^")] == "b"


# ---- the REPL ----------------------------------------------------------------------------------

def _session(script: str):
    import io

    from ctl_lang.repl import main
    out, err = io.StringIO(), io.StringIO()
    code = main(interactive=False, stdin=io.StringIO(script), stdout=out, stderr=err)
    return code, out.getvalue(), err.getvalue()


def test_repl_accepts_statements_ending_in_parentheses():
    script = ("param a = (1 N)\nframe f {\n    origin at tool\n    orientation fixed to tool\n}\n"
              "move compliantly in f { x: velocity 0 mm/s  y: force (a * 2)  az: velocity 0 rad/s } "
              "until (time > 0.1 s)\n\n:list\n")
    code, out, err = _session(script)
    assert code == 0 and "error" not in err, err
    assert "param a = 1 N" in out and "until time > 0.1 s" in out


def test_repl_unterminated_string_does_not_swallow_the_session():
    code, out, err = _session('world "abc\n:list\nparam b = 2 N\n:list\n')
    assert "unterminated string" in err
    assert out.count("param b = 2 N") >= 2  # defined, then listed: later lines were read as lines


def test_repl_output_commands_check_their_file(tmp_path):
    script = (f"frame f {{\n    origin at tool\n    orientation fixed to tool\n}}\n{a_move()}\n"
              f":trace /nonexistent/x.csv\n:plot {tmp_path}\n:trace {tmp_path / 'ok.csv'}\n")
    code, out, err = _session(script)
    assert "does not exist" in err and "is a folder" in err and "internal error" not in err
    assert (tmp_path / "ok.csv").is_file()


# ---- signals -----------------------------------------------------------------------------------

@pytest.mark.skipif(not hasattr(signal, "SIGHUP"), reason="POSIX signals")
@pytest.mark.parametrize("signame", ["SIGTERM", "SIGHUP"])
def test_sigterm_and_sighup_stop_a_run_safely(tmp_path, signame):
    prog = tmp_path / "long.ctl"
    prog.write_text(HEAD + a_move(QUIET, "time > 1e9 s"))
    trace = tmp_path / "long.csv"
    proc = subprocess.Popen([sys.executable, "-m", "ctl_lang", "run", str(prog), "--trace", str(trace),
                             "--max-time", "inf"], cwd=tmp_path, stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True)
    try:
        deadline = time.monotonic() + 60
        while time.monotonic() < deadline and (not trace.exists() or trace.stat().st_size < 200_000):
            time.sleep(0.05)  # running: a few thousand rows are on disk
        proc.send_signal(getattr(signal, signame))
        out, err = proc.communicate(timeout=60)
    finally:
        if proc.poll() is None:
            proc.kill()
    assert proc.returncode == 3, (proc.returncode, err)
    assert f"safe stop: interrupted ({signame})" in err
    on_disk = read_csv(str(trace))
    assert on_disk.marks[len(on_disk) - 1] == "stopped"
    last = trace.read_text().rstrip("\n").rsplit("\n", 1)[-1]
    assert last.endswith(",stopped")  # flushed to the end, not cut at a block


def test_repl_checks_what_a_redefinition_would_break():
    # entries are checked with what they need (the REPL is linear in its entries); a redefinition
    # still brings along everything that uses it
    script = ("param v = 5 mm/s\nparam unused = 3 N\nframe f {\n    origin at tool\n    orientation fixed to tool\n}\n"
              "task t {\n    move compliantly in f { x: velocity v  y: force 5 N  az: velocity 0 rad/s }"
              " until time > 0.1 s\n}\nparam v = 5 N\n:list\n")
    code, out, err = _session(script)
    assert "expected a velocity in mm/s, got a force (N)" in err
    assert "param v = 5 mm/s" in out.split("# saved by")[-1]  # the redefinition was refused


def test_inf_as_a_number_is_blamed_where_it_is_written():
    text = HEAD + "move compliantly in f {\n    x: velocity 0 mm/s\n\n    y: force inf N\n    az: velocity 0 rad/s\n} until time > 1 s\n"
    with pytest.raises(CtlSyntaxError) as info:
        parse(text, "i.ctl")
    (d,) = info.value.diagnostics
    assert (d.line, d.col, d.message) == (10, 14, "`inf` is not a number")


@pytest.mark.parametrize("option, words", [
    (["--seed", "-1"], "--seed: must be between 0 and 4294967295"),
    (["--max-time", "nan"], "--max-time: must be a positive number"),
])
def test_the_repl_validates_the_same_options(tmp_path, option, words):
    r = ctl("repl", *option, cwd=tmp_path, input=":list\n")
    assert r.returncode == 2 and words in r.stderr


def test_a_scripted_repl_session_has_the_default_time_limit():
    code, out, err = _session("frame f {\n    origin at tool\n    orientation fixed to tool\n}\n"
                              + a_move(QUIET, "time > 1e9 s") + "\n")
    assert code == 0 and "safe stop: --max-time 600 s reached" in out
