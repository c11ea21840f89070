# repl - `ctl repl`: author compliant tasks interactively against a persistent world
"""The ctl_lang REPL.

A robot programmer tries a move, looks at what the force did, adjusts a gain, tries again, and
keeps what worked; ``:save`` ends the loop with a program file that ``ctl run`` replays to the
same outcomes. The parts:

* :mod:`.session`  — the session log, the persistent world, the ``:commands`` (no terminal I/O)
* :mod:`.input`    — when an entry is complete (Lark's interactive parser)
* :mod:`.save`     — the session as a program (versioned definitions where a move needs them)
* :mod:`.report`   — what is printed: outcomes, state, plans
* :mod:`.complete` — context-aware tab completion
* :mod:`.terminal` — the prompt_toolkit prompt, and scripted sessions from stdin
* :mod:`.engine`   — the REPL's narrow view of checker, compiler, runtime and backend
"""

from __future__ import annotations

import json
import sys

from .session import Session

__all__ = ["Session", "main"]


def main(file: str | None = None, *, world: str | None = None, seed: int = 0,
         backend: str | None = None, json_lines: bool = False, strict: bool = False,
         echo: bool = False, max_time: float | None = None, interactive: bool | None = None, stdin=None, stdout=None,
         stderr=None) -> int:
    """Run a REPL session; the exit code (0 at the end of input, 2 with ``strict`` on an error,
    3 when SIGTERM or SIGHUP ended it: a run in progress stops safely first, as with Ctrl-C —
    the ``ctl repl`` command installs those signals' handlers, see commands/repl.py)."""
    stdin = stdin or sys.stdin
    stdout = stdout or sys.stdout
    stderr = stderr or sys.stderr
    if interactive is None:
        interactive = stdin.isatty() and stdout.isatty() and not json_lines
    if max_time is None and not interactive:
        # a script cannot press Ctrl-C: a move that never ends stops where `ctl run` would
        from ..commands.run import DEFAULT_MAX_TIME
        max_time = DEFAULT_MAX_TIME

    def write(stream):
        def out(text: str) -> None:
            stream.write(text + "\n")
            stream.flush()
        return out

    def json_out(record: dict) -> None:
        stdout.write(json.dumps(record) + "\n")
        stdout.flush()

    if interactive:
        session = Session(world or "wall", seed=seed, backend=backend, max_time=max_time)
    else:
        session = Session(world or "wall", out=write(stderr if json_lines else stdout),
                          err=write(stderr), json_out=json_out if json_lines else None,
                          seed=seed, backend=backend, max_time=max_time)
    if file:
        ok = session.submit(f":load {_quote(file)}")
        if strict and not ok:
            return 2
    if interactive:
        from .terminal import run_terminal
        return run_terminal(session)
    from .terminal import run_scripted
    return run_scripted(session, stdin, strict=strict, echo=echo)


def _quote(path: str) -> str:
    import shlex
    return shlex.quote(path)
