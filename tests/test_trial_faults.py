# test_trial_faults.py - fault classes found by a new-user trial of the CLI (signals, outputs, inputs)
"""Each test stands for a class: a FIFO given as a program or a trace, an output that cannot be
written (a read-only file for ``fmt -w``, stdout on a full disk, ``--out`` that is a file, a
sweep file on a full disk), SIGTERM / SIGHUP outside a run, a computation delay too long to model.
None of them may end in exit 4, a traceback, a hang or death by a signal."""

from __future__ import annotations

import os
import signal
import stat
import subprocess
import sys
import time
from pathlib import Path

import pytest

from runtime_fakes import SpringWall
from test_hardening import HEAD, a_move, compile_text, ctl, rejected

needs_full = pytest.mark.skipif(not os.path.exists("/dev/full"), reason="needs /dev/full")
def _restoring_signals():
    return {s: signal.getsignal(s) for s in (signal.SIGINT, signal.SIGTERM, signal.SIGHUP)}


@pytest.fixture(autouse=True)
def _no_termination_left_behind(monkeypatch):
    """A SIGTERM sent to this process is remembered (stopsignals.termination_signal: the REPL
    then ends with exit 3); each test starts and leaves without one."""
    from ctl_lang import stopsignals
    monkeypatch.setattr(stopsignals, "_termination", [])


@pytest.fixture
def prog(tmp_path) -> Path:
    path = tmp_path / "q.ctl"
    path.write_text(HEAD + a_move())
    return path


@pytest.mark.skipif(not hasattr(os, "mkfifo"), reason="POSIX FIFOs")
def test_a_fifo_is_refused_without_waiting_for_a_writer(tmp_path):
    fifo = tmp_path / "p.ctl"
    os.mkfifo(fifo)
    r = ctl("check", fifo, cwd=tmp_path, timeout=60)  # opening it blocked until a writer came
    assert r.returncode == 2 and "not a regular file" in r.stderr
    r = ctl("identify", fifo, cwd=tmp_path, timeout=60)
    assert r.returncode == 2 and "not a regular file" in r.stderr


def test_fmt_write_keeps_a_read_only_file_and_replaces_a_file_whole(tmp_path, prog):
    text = prog.read_text()
    prog.chmod(0o444)
    r = ctl("fmt", "-w", prog, cwd=tmp_path)  # was exit 4 (PermissionError)
    assert r.returncode == 2 and "cannot write the file: Permission denied" in r.stderr
    assert prog.read_text() == text
    prog.chmod(0o640)
    link = tmp_path / "link.ctl"
    link.symlink_to(prog.name)
    assert ctl("fmt", "-w", link, cwd=tmp_path).returncode == 0
    assert link.is_symlink() and prog.read_text() != text  # written through the link, not over it
    assert stat.S_IMODE(prog.stat().st_mode) == 0o640
    assert ctl("fmt", "--check", prog, cwd=tmp_path).returncode == 0
    assert [p.name for p in tmp_path.iterdir() if p.name.endswith(".tmp")] == []


@needs_full
def test_stdout_on_a_full_disk_is_a_clean_error(tmp_path, prog):
    with open("/dev/full", "w") as full:
        r = subprocess.run([sys.executable, "-m", "ctl_lang", "check", "--json", str(prog)],
                           stdout=full, stderr=subprocess.PIPE, text=True, timeout=120)
    assert r.returncode == 2 and "cannot write the output: No space left on device" in r.stderr
    assert "Traceback" not in r.stderr and "Exception ignored" not in r.stderr


@pytest.mark.skipif(not hasattr(signal, "SIGHUP"), reason="POSIX signals")
@pytest.mark.parametrize("signame", ["SIGTERM", "SIGHUP"])
def test_a_stop_signal_ends_any_command_as_ctrl_c_does(monkeypatch, capsys, signame):
    # `ctl check` (and compile, fmt, identify, ...) was killed by SIGTERM / SIGHUP
    from ctl_lang import cli
    from ctl_lang.commands import check as check_command

    def slow_check(args):
        os.kill(os.getpid(), getattr(signal, signame))
        for _ in range(10 ** 8):  # interrupted long before the end
            pass
        return 0

    saved = _restoring_signals()
    monkeypatch.setattr(check_command, "run", slow_check)
    try:
        code = cli.main(["check", "x.ctl"])
    finally:
        for s, handler in saved.items():
            signal.signal(s, handler)
    assert code == 3 and f"interrupted ({signame})" in capsys.readouterr().err


@needs_full
def test_sweep_outputs_that_cannot_be_written_are_clean_errors(tmp_path):
    (tmp_path / "s.ctl").write_text(HEAD + "param press = 5 N\n" + a_move(
        "x: velocity 0 mm/s  y: force press  az: velocity 0 rad/s"))
    sweep = ("sweep", "s.ctl", "--vary", "press=4N,5N", "--workers", "1", "--no-figure", "--out")
    (tmp_path / "afile").write_text("")
    r = ctl(*sweep, "afile", cwd=tmp_path)
    assert r.returncode == 2 and "--out afile: is a file, not a folder" in r.stderr
    (tmp_path / "d1" / "sweep.csv").mkdir(parents=True)
    r = ctl(*sweep, "d1", cwd=tmp_path)
    assert r.returncode == 2 and "sweep.csv there is a folder" in r.stderr
    (tmp_path / "d2").mkdir()
    (tmp_path / "d2" / "sweep.csv").symlink_to("/dev/full")
    r = ctl(*sweep, "d2", cwd=tmp_path)
    assert r.returncode == 2 and "cannot write d2/sweep.csv: No space left on device" in r.stderr


def test_reproduce_checks_its_folder_before_the_runs(tmp_path):
    (tmp_path / "afile").write_text("")
    r = ctl("reproduce", "--quick", "--claims", "1", "--no-figures", "--out", "afile", cwd=tmp_path)
    assert r.returncode == 2 and "--out afile: is a file, not a folder" in r.stderr  # was exit 4
    (tmp_path / "d" / "report.md").mkdir(parents=True)  # found only after every run, before
    r = ctl("reproduce", "--quick", "--claims", "1", "--no-figures", "--out", "d", cwd=tmp_path)
    assert r.returncode == 2 and "report.md there is a folder" in r.stderr


def test_identify_checks_its_plot_like_ctl_run(tmp_path):
    r = ctl("identify", "/work/none.csv", "--plot", tmp_path, cwd=tmp_path)
    assert r.returncode == 2 and "is a folder" in r.stderr  # before reading the trace


@pytest.mark.skipif(sys.platform != "linux", reason="the signal mask of a process, from /proc")
def test_sweep_workers_do_not_die_of_a_hangup():
    # a closed terminal sends SIGHUP to the whole group: the resource tracker and the workers died
    code = ("import signal\nfrom ctl_lang.sweep.engine import open_executor\n"
            "with open_executor(1) as e:\n"
            "    print(int(signal.SIGHUP) in {int(s) for s in e.executor.submit("
            "signal.pthread_sigmask, signal.SIG_BLOCK, []).result()})\n")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120)
    assert out.stdout.strip() == "True", out.stderr


def test_a_computation_delay_too_long_to_model_is_an_error():
    # `delay 1e6 s` built a 5e7-square matrix for the stability check: 24 GB, then SIGKILL
    text = HEAD.replace("robot { limit force 60 N }", "robot { delay 1e6 s }") + a_move()
    [d] = [d for d in rejected(text) if "computation delay" in d.message]
    assert "at most 20 control periods (0.4 s at 50 Hz)" in d.message and d.line == 2


# ---- backends that misbehave in ways the tick loop did not expect --------------------------------

class OddWall(SpringWall):
    """A SpringWall whose ``read()`` gives ``reading()`` from its tick ``at`` on."""

    def __init__(self, reading, at: int = 5, **kw):
        super().__init__(wall=2.0, **kw)
        self.reading, self.at = reading, at

    def read(self):
        state = super().read()
        return self.reading(state) if self.k >= self.at else state


def _exit(state):
    raise SystemExit(0)


def _hang(state):
    time.sleep(30)


LET = HEAD + "let a = y force\n" + a_move("x: velocity 0 mm/s  y: force a + 5 N  az: velocity 0 rad/s")


@pytest.mark.parametrize("text", [HEAD + a_move(), LET], ids=["tick loop", "let"])
@pytest.mark.parametrize("reading, words", [
    (lambda s: None, "read() gave no valid reading: None"),
    (lambda s: s._replace(wrench="x"), "read() gave no valid reading: State("),
    (lambda s: tuple(s)[:2], "read() gave no valid reading: (0."),
    (_exit, "the backend called exit(0)"),  # was exit 0 with an empty trace
    (_hang, "did not answer within 0.5 s"),  # the read of a `let` had no watchdog
], ids=["None", "str wrench", "short", "SystemExit", "hang"])
def test_a_reading_that_is_no_state_is_a_safe_stop(tmp_path, text, reading, words):
    from ctl_lang.runtime import execute
    backend = OddWall(reading, at=0 if text is LET else 5)
    trace = tmp_path / "t.csv"
    r = execute(compile_text(text), backend, trace_path=str(trace), watchdog=0.5)
    assert r.outcome == "stopped" and words in r.message, r.message
    assert tuple(backend.commands[-1]) == (0.0, 0.0, 0.0)


def test_a_backend_that_hangs_in_close_does_not_hang_the_command(capsys):
    from ctl_lang.commands.run import close_backend

    class Stuck:
        def close(self):
            time.sleep(30)
    started = time.monotonic()
    close_backend(Stuck(), "p.ctl", timeout=0.3)
    assert time.monotonic() - started < 20
    assert "the backend did not close cleanly" in capsys.readouterr().err


def test_a_huge_reading_is_named_in_a_few_digits():
    from ctl_lang.runtime.supervise import Limits
    fault = Limits({"force": 60.0}).explain(0.0, 1e308, 0.0, 0.0, 0.0)
    assert "|F| = 1e+308 N > 60 N" in fault.message


# ---- a signal while the outputs are written, and after the exit code is decided ----------------



@pytest.mark.skipif(not hasattr(signal, "SIGHUP"), reason="POSIX signals")
def test_a_sigterm_while_the_mcap_trace_is_written_keeps_the_file_whole(tmp_path, prog, monkeypatch, capsys):
    from ctl_lang import cli
    from ctl_lang.commands import run as run_command
    from ctl_lang.runtime.mcap_trace import read_mcap_columns
    real = run_command._write_mcap

    def interrupted(*args):
        os.kill(os.getpid(), signal.SIGTERM)  # halfway, this left a file no reader could open
        real(*args)
    monkeypatch.setattr(run_command, "_write_mcap", interrupted)
    saved = _restoring_signals()
    try:
        code = cli.main(["run", str(prog), "--trace", str(tmp_path / "t.mcap")])
    finally:
        for s, handler in saved.items():
            signal.signal(s, handler)
    assert code == 3 and "interrupted (SIGTERM)" in capsys.readouterr().err
    columns, _events = read_mcap_columns(str(tmp_path / "t.mcap"))
    assert len(columns["t"]) > 5


@pytest.mark.skipif(not hasattr(signal, "SIGHUP"), reason="POSIX signals")
def test_a_late_signal_cannot_kill_a_command_that_is_exiting(monkeypatch):
    # the interpreter's shutdown puts SIG_DFL back for Python-handled signals: a SIGTERM then
    # killed `ctl run` (exit -15) after it had finished; an ignored signal stays ignored
    from ctl_lang import cli
    monkeypatch.setattr(cli, "main", lambda argv=None: 0)
    saved = _restoring_signals()
    try:
        with pytest.raises(SystemExit) as info:
            cli.entry()
        assert info.value.code == 0
        assert all(signal.getsignal(s) is signal.SIG_IGN for s in (signal.SIGTERM, signal.SIGHUP))
    finally:
        for s, handler in saved.items():
            signal.signal(s, handler)


@needs_full
def test_an_mcap_trace_on_a_full_disk_is_a_safe_stop_like_a_csv_one(tmp_path, prog):
    (tmp_path / "full.mcap").symlink_to("/dev/full")
    r = ctl("run", prog, "--trace", tmp_path / "full.mcap", cwd=tmp_path)
    assert r.returncode == 3, r.stderr  # was exit 0, with `trace: None`
    assert "safe stop: cannot write the trace" in r.stderr and "trace: not written" in r.stdout


@pytest.mark.parametrize("value", ["nan", "-1", "0"])
def test_sweep_takes_max_time_as_ctl_run_does(value):
    from ctl_lang.cli import build_parser
    with pytest.raises(SystemExit):  # `--max-time nan` ran every run without a time limit
        build_parser().parse_args(["sweep", "p.ctl", "--max-time", value])


def test_a_hung_backend_ends_its_sweep_run_not_the_sweep(tmp_path, monkeypatch):
    # sweep runs had no watchdog at all: one hung read() (or close()) hung the whole sweep
    from ctl_lang.sweep import build_sweep, engine
    monkeypatch.setattr(engine, "HUNG_TICK", 0.5)
    prog = tmp_path / "long.ctl"
    prog.write_text(HEAD + a_move(until_text="time > 5 s"))
    sweep = build_sweep(str(prog), ["robot.noise=0N"], backend="runtime_fakes:HangingWall")
    row = engine.run_job(sweep.program, sweep.jobs()[0])
    assert row["outcome"] == "stopped" and "did not answer within 0.5 s" in row["message"], row


def test_the_repl_takes_a_module_backend_and_survives_its_faults(tmp_path, monkeypatch):
    # `--backend module:factory` was "unknown backend" in the REPL; a read() that raised between
    # entries (for --max-time) was an internal error
    import io

    from ctl_lang.repl import main
    monkeypatch.chdir(tmp_path)
    (tmp_path / "flaky.py").write_text(
        "from runtime_fakes import SpringWall\n"
        "def Wall():\n    return SpringWall(wall=20.0, raise_at=3)\n")
    script = ("frame f { origin at tool  orientation fixed to tool }\n" + a_move()
              + a_move() + ":state\n")
    out, err = io.StringIO(), io.StringIO()
    code = main(interactive=False, backend="flaky:Wall", max_time=5.0, stdin=io.StringIO(script),
                stdout=out, stderr=err)
    assert code == 0 and "sensor bus error" in out.getvalue() + err.getvalue()
    assert "internal error" not in out.getvalue() + err.getvalue()
