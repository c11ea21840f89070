# terminal.py - the two faces of the REPL: a prompt_toolkit terminal, and scripted stdin
"""Reading entries for a :class:`~ctl_lang.repl.session.Session`.

At a terminal: a prompt_toolkit prompt with the ctl_lang Pygments lexer for highlighting,
context-aware tab completion, history across sessions, and one multi-line buffer per entry —
Enter sends the entry when it is complete (:func:`~ctl_lang.repl.input.needs_more`), otherwise
it opens a new line, indented, under the continuation prompt ``...``. Alt-Enter (Esc Enter)
sends the buffer as it is. Ctrl-C clears the buffer; Ctrl-D on an empty line leaves.

From a pipe or a file: the same entries, line by line, with the same completeness rule and no
prompts, so sessions can be scripted (``ctl repl < session.txt``).
"""

from __future__ import annotations

import os
from pathlib import Path
from typing import TextIO

from ..runtime.supervise import termination_signal
from .input import needs_more
from .session import COMMANDS, Session

#: Exit code of a session ended by SIGTERM or SIGHUP (the safe-stop code of every command).
EXIT_TERMINATED = 3

__all__ = ["history_path", "run_scripted", "run_terminal", "PROMPT", "CONTINUATION"]

PROMPT = "ctl> "
CONTINUATION = "...  "
INDENT = "    "


def history_path() -> Path:
    """Where the history lives: ``$CTL_REPL_HISTORY``, else the user's data folder."""
    env = os.environ.get("CTL_REPL_HISTORY")
    if env:
        return Path(env).expanduser()
    base = os.environ.get("XDG_DATA_HOME") or Path.home() / ".local" / "share"
    return Path(base) / "ctl_lang" / "repl_history"


def run_scripted(session: Session, stream: TextIO, *, strict: bool = False,
                 echo: bool = False) -> int:
    """Read entries from ``stream`` until EOF (or ``:quit``); the exit code.

    With ``strict`` the first rejected entry ends the session with exit code 2.
    """
    buffer: list[str] = []

    def send() -> bool:
        text = "\n".join(buffer)
        buffer.clear()
        if echo:
            for i, line in enumerate(text.split("\n")):
                session.out((PROMPT if i == 0 else CONTINUATION) + line)
        return session.submit(text)

    for raw in stream:
        if termination_signal():
            return EXIT_TERMINATED
        line = raw.rstrip("\n").rstrip("\r")
        if not buffer and not line.strip():
            continue
        buffer.append(line)
        if needs_more("\n".join(buffer)):
            continue
        try:
            ok = send()
        except KeyboardInterrupt:  # SIGTERM, SIGHUP or Ctrl-C outside a run (checking, compiling)
            ok = False
        if termination_signal():
            return EXIT_TERMINATED
        if session.quit:
            return 0
        if strict and not ok:
            return 2
    if buffer and "\n".join(buffer).strip():
        ok = send()  # an unfinished statement at the end: its error says what was missing
        if strict and not ok:
            return 2
    return 0


def _banner(session: Session) -> str:
    from .. import __version__
    world = session.defs()[("world",)].text
    return (f"ctl_lang {__version__} — {world}. Type statements; :help for commands, "
            "Tab completes, Ctrl-D leaves.")


def run_terminal(session: Session) -> int:
    """The interactive prompt; returns the exit code when the person leaves."""
    from prompt_toolkit import PromptSession
    from prompt_toolkit.filters import Condition
    from prompt_toolkit.key_binding import KeyBindings
    from prompt_toolkit.lexers import PygmentsLexer

    from ..lexer import CtlLexer
    from . import engine
    from .complete import CtlCompleter

    history = _history()
    bindings = KeyBindings()

    @bindings.add("enter")
    def _enter(event):
        buf = event.current_buffer
        doc = buf.document
        at_end = not doc.text_after_cursor.strip()
        if at_end and not needs_more(doc.text):
            buf.validate_and_handle()
            return
        # open a new line, indented like this one, one step more after an opening brace
        line = doc.current_line_before_cursor
        indent = line[: len(line) - len(line.lstrip())]
        if line.rstrip().endswith("{") or line.rstrip().endswith("("):
            indent += INDENT
        buf.insert_text("\n" + indent)

    @bindings.add("escape", "enter")
    def _send_as_is(event):
        event.current_buffer.validate_and_handle()

    @bindings.add("}")
    def _close_brace(event):
        # a closing brace alone on its line goes back one indent step
        buf = event.current_buffer
        line = buf.document.current_line_before_cursor
        if line and not line.strip() and line.endswith(INDENT):
            buf.delete_before_cursor(len(INDENT))
        buf.insert_text("}")

    @bindings.add("c-d", filter=Condition(lambda: True))
    def _leave(event):
        buf = event.current_buffer
        if buf.text:
            buf.delete()  # like readline: Ctrl-D deletes forward on a non-empty line
        else:
            event.app.exit(exception=EOFError)

    def names(kind: str):
        if kind == "direction":  # the directions of the session's world, for completion
            space = getattr(getattr(session, "backend", None), "space", "planar")
            from ..space import space_of
            return space_of(space).directions
        return [k[1] for k in session.defs() if k[0] == kind]

    completer = CtlCompleter(names, engine.world_names, [c.name for c in COMMANDS])
    prompt = PromptSession(
        history=history, lexer=PygmentsLexer(CtlLexer), completer=completer,
        complete_while_typing=False, multiline=True, key_bindings=bindings,
        prompt_continuation=lambda width, line_number, is_soft_wrap: CONTINUATION,
        enable_history_search=False, include_default_pygments_style=True,
    )
    from ..runtime.progress import ProgressLine
    session.progress = ProgressLine(delay=0.5, note="(Ctrl-C stops safely)")
    session.out(_banner(session))
    while not session.quit:
        try:
            text = prompt.prompt(PROMPT)
        except KeyboardInterrupt:
            if termination_signal():
                return EXIT_TERMINATED
            continue  # Ctrl-C at the prompt: the entry is dropped, a fresh prompt follows
        except EOFError:
            break
        if not text.strip():
            continue
        try:
            session.submit(text)
        except KeyboardInterrupt:  # Ctrl-C outside the executor (checking, compiling)
            session.out("interrupted")
        if termination_signal():  # SIGTERM / SIGHUP: the run (if any) stopped safely; now end
            return EXIT_TERMINATED
    return 0


def _history():
    from prompt_toolkit.history import FileHistory, InMemoryHistory
    path = history_path()
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        path.touch(exist_ok=True)
        return FileHistory(str(path))
    except OSError:
        return InMemoryHistory()  # a read-only home: history for this session only
