# test_repl_terminal.py - one real terminal session of `ctl repl` (pexpect on a pseudo-terminal)
import os
import re
import sys

import pytest

pexpect = pytest.importorskip("pexpect")

ANSI = re.compile(r"\x1b\[[0-9;?]*[ -/]*[@-~]|\x1b[()][0-9A-Za-z]|\x1b[=>]|\r")


def plain(text: str) -> str:
    return ANSI.sub("", text)


@pytest.fixture
def repl(tmp_path):
    env = dict(os.environ, CTL_REPL_HISTORY=str(tmp_path / "history"), TERM="xterm",
               PROMPT_TOOLKIT_NO_CPR="1", COLUMNS="120", LINES="40")
    child = pexpect.spawn(sys.executable, ["-m", "ctl_lang", "repl", "--world", "wall"], env=env,
                          encoding="utf-8", timeout=60, dimensions=(40, 120), cwd=str(tmp_path))
    child.expect("ctl>")
    yield child
    if child.isalive():
        child.terminate(force=True)


def test_a_person_types_a_multi_line_move_and_uses_completion(repl, tmp_path):
    child = repl
    child.sendline("frame f { origin at tool orientation fixed to tool }")
    child.expect("frame f defined")
    child.expect("ctl>")
    # a multi-line move: each Enter inside the block gives the continuation prompt
    child.sendline("move compliantly in f {")
    child.expect(r"\.\.\.")
    child.sendline("x: velocity 0 mm/s")
    child.expect(r"\.\.\.")
    child.send("y: force 10 N using P")
    child.send("\t")  # completes the law: PI is the only law starting with P (checked below)
    child.sendline("")
    child.expect(r"\.\.\.")
    child.sendline("az: velocity 0 rad/s")
    child.expect(r"\.\.\.")
    child.sendline("} until y force > 9 N for 0.2 s")
    child.expect(r"\[2\] move → next after")
    child.expect("fired  y force > 9 N for 0.2 s")
    child.expect("ctl>")
    # completion of the frame name after `move compliantly in` (the move runs: it was `f`)
    child.send("move compliantly in ")
    child.send("\t")
    child.sendline(" { x: velocity 1 mm/s  y: force 10 N  az: velocity 0 rad/s } until time > 0.1 s")
    child.expect(r"\[3\] move → next after")
    child.expect("ctl>")
    child.send("param junk = 1")
    child.send("\x03")  # Ctrl-C at the prompt clears the line: nothing is defined
    child.expect("ctl>")
    child.sendline(":state")
    child.expect(r"since the start state: 2 executions")
    child.expect("ctl>")
    child.sendline(":save s.ctl")
    child.expect("saved s.ctl")
    child.expect("ctl>")
    child.sendeof()  # Ctrl-D leaves
    child.expect(pexpect.EOF)
    child.close()
    assert child.exitstatus == 0
    saved = (tmp_path / "s.ctl").read_text()
    assert "y:  force 10 N using PI" in saved
    history = (tmp_path / "history").read_text()
    assert "+move compliantly in f {" in history  # the whole block is one history entry
    assert "junk" not in saved


def test_an_error_shows_the_caret_and_the_session_goes_on(repl):
    child = repl
    child.sendline("param p = 10 mm/s 3")
    child.expect(r"<in 1>:1:19: unexpected `3`")
    child.expect(r"\^")
    child.expect("ctl>")
    child.sendline("param p = 10 mm/s")
    child.expect(r"param p = 10 mm/s \(defined\)")
    child.expect("ctl>")
    child.sendline(":quit")
    child.expect(pexpect.EOF)


def test_ctrl_c_during_a_move_stops_it_safely_and_returns_to_the_prompt(repl):
    child = repl
    child.sendline("frame f { origin at tool orientation fixed to tool }")
    child.expect("frame f defined")
    child.sendline("move compliantly in f { x: velocity 5 mm/s  y: force 10 N  az: velocity 0 rad/s }"
                   " until time > 100000 s")
    child.expect("running:")  # the status line of a move that takes a while
    child.send("\x03")
    child.expect(r"\[2\] move → safe stop: interrupted \(Ctrl-C\)")
    child.expect("ctl>")
    child.sendline(":state")
    child.expect(r"since the start state: 1 execution")  # the stopped move moved the world
    child.expect("ctl>")
    child.sendline(":quit")
    child.expect(pexpect.EOF)

