# session.py - the REPL session: accepted statements, the persistent world, the commands
"""One interactive session of ``ctl repl``, independent of any terminal.

The session is a **log** of accepted entries, in the order they were accepted:

* definitions — ``world``, ``robot``, ``param``, ``frame``, ``task``; a later definition of the
  same thing replaces the earlier one (the log keeps both, so ``:undo`` can bring it back);
* executions — a top-level ``move`` or ``run``, executed at once from the current world state;
* resets — ``:reset``.

The **world** is one backend object kept for the whole session. It is put back in its start
state by ``:reset``, by a ``world`` statement (or ``:world``) and by a ``robot`` statement (the
robot's compliance and position loop belong to the simulated world). The executions since the
last of those make up the current **episode**; the world state is always what the episode's
moves, run in order from the start state, left behind. That is what ``:save`` writes (see
:mod:`ctl_lang.repl.save`) and what ``ctl run`` replays.

Every entry is checked and compiled as part of the whole session program: the current
definitions plus the new statement. A statement that does not check is not accepted and the
session goes on; the error shows the caret in the text as it was typed (``<in 3>:2:14``).

``:undo`` drops the last accepted entry. Undoing a definition restores the one before it.
Undoing a move, a ``:reset`` or a ``world``/``robot`` statement changes what the world should
have gone through, so the session rebuilds the world state honestly: it resets the world and
replays the episode's remaining moves (quietly, same seed). A move that was cut short by Ctrl-C
cannot be replayed exactly; the replay runs it to its ``until`` and says so.
"""

from __future__ import annotations

import json
import os
import shlex
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any, Callable, Optional

from ..errors import CtlError, CtlSyntaxError, Diagnostic, render
from ..syntax import ast, parse
from . import engine, report
from .save import identity

__all__ = ["Session", "Entry", "Record", "def_key", "RESET_KEYS", "COMMANDS"]

RESET_KEYS = (("world",), ("robot",))
_KIND_ORDER = ("world", "robot", "param", "frame", "task", "let")


def def_key(node: ast.Node) -> Optional[tuple]:
    """The name a definition defines, e.g. ``("param", "speed")``; None for move and run."""
    if isinstance(node, ast.WorldStmt):
        return ("world",)
    if isinstance(node, ast.RobotStmt):
        return ("robot",)
    if isinstance(node, ast.ParamStmt):
        return ("param", node.name)
    if isinstance(node, ast.FrameStmt):
        return ("frame", node.name)
    if isinstance(node, ast.TaskStmt):
        return ("task", node.name)
    return None


def key_text(key: tuple) -> str:
    return " ".join(key)


@dataclass(frozen=True)
class Entry:
    """One statement as it was given: its node, its text, and where the text came from."""

    number: int  # input number of the session (the N of `<in N>`)
    node: ast.Node
    text: str  # the statement's own source text
    source: str  # the whole text it was cut from (an input, or a loaded file)
    file: str  # `<in N>` or the path of a loaded file
    line: int = 1  # where `text` starts in `source` (1-based)
    col: int = 1

    @property
    def key(self) -> Optional[tuple]:
        return def_key(self.node)


@dataclass
class Record:
    """An accepted entry of the log; executions also keep what they ran and what it did."""

    kind: str  # def | exec | reset
    entry: Optional[Entry] = None
    defs: dict = field(default_factory=dict)  # exec: the definitions it was compiled with
    plan: Any = None  # exec: the TaskPlan it ran
    program: Optional[ast.Program] = None  # exec: the session program it was compiled from
    combined: Optional["Combined"] = None
    result: Any = None  # exec: the RunResult
    moves: list = field(default_factory=list)  # exec: engine.MoveRecord per move
    interrupted: bool = False  # exec: stopped by Ctrl-C or by --max-time (cannot be replayed exactly)
    resets: bool = False  # def: it changed the world or the robot, so the world was reset


@dataclass
class Combined:
    """The session program as one text, and which entry each of its lines came from."""

    text: str
    parts: list  # (first_line, last_line, Entry), lines of `text`, 1-based

    def locate(self, line: int):
        """``(entry, first_line)`` of the part holding ``line``, or None."""
        for first, last, entry in self.parts:
            if first <= line <= last:
                return entry, first
        return None


#: Commands whose file argument is written (checked as an output before anything is done).
_OUTPUT_COMMANDS = ("trace", "plot", "save")


class _LetValue(Entry):
    """A `let` an earlier entry of this episode reached, as the constant it became: written
    before a new entry (``let p = 43.02 mm``) so that the entry may use it (not in the log)."""

    @property
    def key(self) -> Optional[tuple]:
        return ("let", self.node.name)


def _let_entries(lets: dict, entry: Entry) -> dict:
    """``{("let", name): _LetValue}`` for the session's lets, except one ``entry`` gives anew."""
    out = {}
    for name, (value, unit) in lets.items():
        if isinstance(entry.node, ast.LetStmt) and entry.node.name == name:
            continue
        text = f"let {name} = {value!r}{' ' + unit if unit else ''}"
        out[("let", name)] = _LetValue(0, parse(text).statements[0], text, text, "<let>")
    return out


def _statement_end(source: str, end: int, following) -> int:
    """Where a statement's text really ends: its span, plus any closing parentheses after it.

    A node's span ends at its last *node*; the `)` of a parenthesised value at the end of a
    statement (`param a = (1 N)`, `… until (time > 0.1 s)`) is a token outside it, and an entry
    cut at the span lost it (the session's program then failed to parse).
    """
    stop = following[0].span.start_pos if following else len(source)
    pos = end
    while pos < stop and (source[pos] == ")" or source[pos].isspace()):
        pos += 1
    while pos > end and source[pos - 1].isspace():
        pos -= 1
    return pos


def needed_definitions(defs: dict, entry: Entry, redefined: bool = False,
                       order: Optional[dict] = None) -> dict:
    """The part of ``defs`` that checking ``entry`` needs, in the order of ``defs``.

    The world and the robot, the definitions ``entry`` names (params, frames, tasks) and those
    they name in turn; for a redefinition also every definition that names it, directly or not,
    so that a change which breaks an older definition is still caught. Definitions that cannot
    be affected are left out, so each entry costs what it uses, not the size of the session.
    ``order`` (key -> position in ``defs``) saves a pass over all of ``defs``.
    """
    from .save import references

    keep: set = set()
    todo = [k for k in RESET_KEYS if k in defs] + references(entry.node)
    if entry.key is not None:
        todo.append(entry.key)
    if redefined:
        users: dict = {}
        for k, e in defs.items():
            for r in references(e.node):
                users.setdefault(r, []).append(k)
        front = [entry.key]
        while front:
            for k in users.get(front.pop(), ()):
                if k not in todo:
                    todo.append(k)
                    front.append(k)
    while todo:
        k = todo.pop()
        if k in keep or k not in defs:
            continue
        keep.add(k)
        todo.extend(references(defs[k].node))
    if order is None:
        return {k: e for k, e in defs.items() if k in keep}
    last = len(order)  # a new definition goes after every older one
    return {k: defs[k] for k in sorted(keep, key=lambda k: order.get(k, last))}


def build_combined(defs: dict, extra: Optional[Entry] = None) -> Combined:
    """The definitions (by kind: world, robot, params, frames, tasks) then ``extra``."""
    ordered = sorted(defs.values(), key=lambda e: _KIND_ORDER.index(e.key[0]))
    if extra is not None:
        ordered.append(extra)
    pieces, parts, line = [], [], 1
    for entry in ordered:
        # pad the first line so that columns stay those of the original text
        piece = " " * (entry.col - 1) + entry.text
        n = piece.count("\n") + 1
        parts.append((line, line + n - 1, entry))
        pieces.append(piece)
        line += n
    return Combined("\n".join(pieces), parts)


# ---- the commands -------------------------------------------------------------------------

@dataclass(frozen=True)
class Command:
    """A REPL command: how it is written and what it does."""

    name: str
    args: str
    help: str


COMMANDS = (
    Command("help", "[COMMAND]", "this help, or one command's"),
    Command("world", "NAME [{ params }]", "change the world (same as a `world` statement): start state"),
    Command("reset", "", "put the world back in its start state"),
    Command("state", "", "tool pose, velocity and force now; what is defined"),
    Command("list", "", "the session as a program: what :save would write"),
    Command("plan", "", "the last move's compiled plan: directions, laws, gains, predictions"),
    Command("plot", "[FILE]", "the last run's force, velocity and path as a PNG (default ctl-repl.png)"),
    Command("trace", "FILE", "the last run's trace as CSV"),
    Command("save", "FILE", "write the definitions and the moves since the start state as a program"),
    Command("load", "FILE", "enter a file's statements into the session (moves run)"),
    Command("undo", "", "drop the last accepted statement (a move: the world is replayed without it)"),
    Command("quit", "", "leave (also Ctrl-D)"),
)
_ALIASES = {"q": "quit", "exit": "quit", "h": "help", "?": "help"}


class Session:
    """A ctl_lang REPL session: feed it entries with :meth:`submit`, read what it prints."""

    def __init__(self, world: str = "wall", *, out: Callable[[str], None] = print,
                 err: Callable[[str], None] | None = None,
                 json_out: Callable[[dict], None] | None = None,
                 seed: int = 0, backend: str | None = None, max_time: float | None = None):
        self.out = out
        self.err = err or out
        self.json_out = json_out
        self.seed = seed
        self.backend_name = backend
        self.log: list[Record] = []
        self.number = 0
        self.backend = None
        self.needs_reset = True
        self.carry = None  # the executor's state between moves (frame, force laws); None after a reset
        self.lets: dict = {}  # the episode's top-level `let`s: name -> (value, unit), from the runs
        self.last: Optional[Record] = None  # the last execution (for :plan, :plot, :trace)
        self.rejected = 0  # entries that were not accepted (for --strict)
        self.quit = False
        self.progress = None  # progress(t, move_index) during a run (the terminal sets it)
        self.max_time = max_time  # s of simulated time one entry may run (None: no limit)
        self.base_world = self._base_world(world)

    # ---- definitions and episode ----------------------------------------------------------

    def _base_world(self, name: str) -> Entry:
        text = f"world {name}" if name.isidentifier() else f"world {json.dumps(name)}"
        try:
            node = parse(text, "<command line>").statements[0]
        except CtlError:
            raise CtlError(Diagnostic(f"bad world name `{name}`", file="<command line>",
                                      hint="give a built-in world (" + ", ".join(engine.world_names())
                                      + ") or a world file path")) from None
        return Entry(0, node, text, text, "<command line>")

    def defs(self) -> dict:
        """The current definitions, key -> Entry (a redefinition keeps the first one's place).

        A fresh dict each call. Built from the log once and then extended with the records
        appended since (the log only grows at its end, or loses its last record to :undo), so a
        long session does not replay its whole log for every entry.
        """
        log, memo = self.log, self._defs_memo
        if memo is None or memo[2] is not self.base_world or memo[0] > len(log) \
                or (memo[0] and log[memo[0] - 1] is not memo[1]):
            memo = (0, None, self.base_world, {("world",): self.base_world})
            self._defs_order = {("world",): 0}
        done, _, world, out = memo
        order = self._defs_order
        for rec in log[done:]:
            if rec.kind == "def":
                out[rec.entry.key] = rec.entry
                order.setdefault(rec.entry.key, len(order))
        self._defs_memo = (len(log), log[-1] if log else None, world, out)
        return dict(out)

    _defs_memo = None
    _defs_order: dict = {}

    def episode(self) -> list[Record]:
        """The executions since the world was last put in its start state."""
        moves: list[Record] = []
        for rec in self.log:
            if rec.kind == "reset" or (rec.kind == "def" and rec.resets):
                moves = []
            elif rec.kind == "exec":
                moves.append(rec)
        return moves

    def episodes_before(self) -> int:
        """How many executions happened before the current episode began."""
        return sum(1 for r in self.log if r.kind == "exec") - len(self.episode())

    # ---- input ----------------------------------------------------------------------------

    def submit(self, text: str, file: str | None = None) -> bool:
        """Handle one complete entry (statements or a command); False if it was rejected."""
        if not text.strip():
            return True
        try:
            if text.lstrip().startswith(":"):
                ok = self.command(text.strip()[1:])
            else:
                self.number += 1
                ok = self._statements(text, file or f"<in {self.number}>")
        except CtlError as exc:
            self._error(exc.render())
            ok = False
        except Exception as exc:  # a bug of ours: say so and keep the session
            if os.environ.get("CTL_DEBUG"):
                raise
            from ..errors import internal_error_message
            self._error(internal_error_message(exc))
            ok = False
        if not ok:
            self.rejected += 1
        return ok

    def _statements(self, text: str, file: str, line_offset: int = 0) -> bool:
        source = "\n" * line_offset + text
        try:
            program = parse(source, file)
        except CtlSyntaxError as exc:
            self._error(exc.render(source), records=exc.records())
            return False
        for k, stmt in enumerate(program.statements):
            sp = stmt.span
            end = _statement_end(source, sp.end_pos, program.statements[k + 1:])
            entry = Entry(self.number, stmt, source[sp.start_pos:end], source, file,
                          sp.line, sp.col)
            if not self.accept(entry):
                return False
        return True

    def accept(self, entry: Entry) -> bool:
        """Check ``entry`` with the session's definitions; define it or execute it."""
        key = entry.key
        defs = self.defs()
        # only what the entry needs is checked (not the whole session each time: that made the
        # REPL quadratic in the number of entries, 2,000 entries took 82 s)
        if key is not None:
            candidate = dict(defs)
            candidate[key] = entry
            combined = build_combined(needed_definitions(candidate, entry, redefined=key in defs,
                                                         order=self._defs_order))
        else:
            needed = needed_definitions(defs, entry, order=self._defs_order)
            needed.update(_let_entries(self.lets, entry))  # the episode's lets, as their values
            combined = build_combined(needed, entry)
        try:
            program = parse(combined.text, "<session>")
            checked, plan = engine.check_and_lower(program, combined.text, "<session>")
        except CtlError as exc:
            self._show_error(exc, combined)
            return False
        self._show_warnings(checked, plan, combined, entry)
        if key is None:
            return self._execute(entry, defs, plan, program, combined)
        redefined = key in defs and not (key == ("world",) and defs[key] is self.base_world)
        # the world and the robot belong to the simulation: changing either (or a param they
        # use) puts the world back in its start state
        resets = key in RESET_KEYS or any(
            k in defs and identity(k, defs) != identity(k, candidate) for k in RESET_KEYS)
        self.log.append(Record("def", entry, resets=resets))
        if resets:
            self._reset_world(plan)
            state = self._state_or_none()
            where = f"; tool at {report.pose_text(state.pose)}" if state else ""
            what = " ".join(entry.text.split()) if key == ("world",) else \
                ("robot redefined" if redefined else "robot defined") if key == ("robot",) else \
                report.definition_text(entry.node, redefined)
            self.out(f"{what}: the world is in its start state{where}")
        else:
            self.out(report.definition_text(entry.node, redefined))
        return True

    # ---- execution ------------------------------------------------------------------------

    def _ensure_backend(self, plan=None):
        """The session's backend: the one asked for, or the built-in simulator of the world's
        space (pymunk for a planar world, mujoco for a spatial one), replaced when a `world`
        statement changes the space."""
        want = self.backend_name
        if want is None:
            space = getattr(getattr(plan, "world", None), "space", None) if plan is not None else None
            from ..backends.base import simulator_for
            want = self._backend_used if space is None and self.backend is not None else simulator_for(space)
        if self.backend is None or want != self._backend_used:
            if self.backend is not None:
                try:
                    self.backend.close()
                except Exception:
                    pass
            self.backend = engine.new_backend(want)
            self._backend_used = want
        return self.backend

    _backend_used: Optional[str] = None

    def _base_dir(self) -> str:
        world = self.defs()[("world",)]
        if world.file and not world.file.startswith("<"):
            return str(Path(world.file).resolve().parent)
        return os.getcwd()

    def _reset_world(self, plan) -> None:
        backend = self._ensure_backend(plan)
        engine.reset_backend(backend, plan, self.seed, self._base_dir())
        self.needs_reset = False
        self.carry = None
        self.lets = {}  # a new episode: no `let` reached yet

    def _definitions_plan(self):
        combined = build_combined(self.defs())
        program = parse(combined.text, "<session>")
        try:
            return engine.check_and_lower(program, combined.text, "<session>")[1]
        except CtlError as exc:
            self._show_error(exc, combined)
            raise

    def _execute(self, entry: Entry, defs: dict, plan, program, combined) -> bool:
        if self.needs_reset:
            self._reset_world(plan)
        rec = Record("exec", entry, defs=defs, plan=plan, program=program, combined=combined)
        self._run(rec)
        self.log.append(rec)
        self.last = rec
        self.out(report.execution_text(rec))
        if self.json_out:
            self.json_out(report.execution_json(rec))
        return True

    def _run(self, rec: Record) -> None:
        """Execute ``rec.plan`` on the world from its current state; Ctrl-C stops safely."""
        backend = self._ensure_backend()
        try:
            options = {"progress": self.progress} if self.progress else {}
            if self.max_time is not None:  # the executor's limit is on the backend's clock
                options["max_time"] = engine.read_state(backend).t + self.max_time
            if self.progress is not None and hasattr(self.progress, "start"):
                self.progress.start(len(rec.plan.sequence))
            try:
                rec.result = engine.run_plan(rec.plan, backend, carry=self.carry, **options)
            finally:
                if self.progress is not None and hasattr(self.progress, "close"):
                    self.progress.close()
        except KeyboardInterrupt:
            # the executor let Ctrl-C through: make the safe stop ourselves
            _safe_stop(backend)
            rec.result = None
            rec.interrupted = True
            rec.moves = []
            return
        self.carry = getattr(rec.result, "carry", None)
        self.lets.update(getattr(rec.result, "lets", None) or {})
        rec.moves = engine.move_records(rec.result)
        cause = getattr(rec.result, "cause", None)
        rec.interrupted = cause in ("interrupted", "time limit")
        if cause == "time limit" and rec.moves and self.max_time is not None:
            # the executor's limit is absolute backend time; say it as the person gave it
            rec.moves[-1] = replace(rec.moves[-1], message=f"safe stop: --max-time {self.max_time:g} s reached")
            rec.result.message = rec.moves[-1].message

    def _replay(self) -> None:
        """Rebuild the world state: start state, then the episode's moves again, quietly."""
        plan = self._definitions_plan()
        self._reset_world(plan)
        episode = self.episode()
        for rec in episode:
            cut = rec.interrupted
            self._run(rec)
            if cut:
                self.out(f"note: [{rec.entry.number}] had been stopped by Ctrl-C; the replay ran it "
                         "to its until condition")
        state = self._state_or_none()
        where = f"; tool at {report.pose_text(state.pose)}" if state else ""
        self.out(f"world replayed from its start state: {len(episode)} "
                 f"execution{'s' if len(episode) != 1 else ''}{where}")

    def _state_or_none(self):
        if self.backend is None or self.needs_reset:
            return None
        try:
            return engine.read_state(self.backend)
        except Exception:
            return None

    # ---- messages -------------------------------------------------------------------------

    def _error(self, text: str, records: list | None = None) -> None:
        self.err(text)
        if self.json_out:
            self.json_out({"input": self.number, "error": records or [{"message": text}]})

    def _remap(self, d: Diagnostic, combined: Combined):
        found = combined.locate(d.line) if d.line else None
        if found is None:
            return d, combined.text
        entry, first = found
        return replace(d, file=entry.file, line=entry.line + d.line - first), entry.source

    def _show_error(self, exc: CtlError, combined: Combined) -> None:
        mapped = [self._remap(d, combined) for d in exc.diagnostics]
        text = "\n".join(render([d], src) for d, src in mapped)
        self._error(text, [d.as_record() for d, _ in mapped])

    def _show_warnings(self, checked, plan, combined: Combined, entry: Entry) -> None:
        """Warnings about the new entry only (older ones were shown when they were entered)."""
        diags: list[Diagnostic] = list(getattr(checked, "warnings", []) or [])
        for w in report.plan_warnings(plan):
            diags.append(Diagnostic(w.message, w.line, w.col, "<session>", getattr(w, "hint", None),
                                    severity="warning"))
        seen = set()
        for d in diags:
            d = replace(d, severity="warning")
            mapped, src = self._remap(d, combined)
            found = combined.locate(d.line) if d.line else None
            if found is None or found[0] is not entry:
                continue
            if (mapped.line, mapped.col, mapped.message) in seen:
                continue
            seen.add((mapped.line, mapped.col, mapped.message))
            self.err(render([mapped], src))

    # ---- commands -------------------------------------------------------------------------

    def command(self, line: str) -> bool:
        """Run a ``:command`` (given without its colon)."""
        name, _, rest = line.strip().partition(" ")
        name = _ALIASES.get(name, name)
        starting = [c.name for c in COMMANDS if c.name.startswith(name)] if name else []
        if name not in {c.name for c in COMMANDS} and len(starting) == 1:
            name = starting[0]  # a unique abbreviation: `:st` is `:state`
        rest = rest.strip()
        handler = getattr(self, f"cmd_{name}", None)
        if handler is None or not any(c.name == name for c in COMMANDS):
            known = ", ".join(":" + c.name for c in COMMANDS)
            import difflib
            close = starting[:1] or difflib.get_close_matches(name, [c.name for c in COMMANDS], n=1)
            hint = f"did you mean :{close[0]}?" if close else f"commands: {known}"
            self._error(render([Diagnostic(f"unknown command `:{name}`", file="<command>", hint=hint)]))
            return False
        return handler(rest) is not False

    def _usage_error(self, name: str, what: str) -> bool:
        cmd = next(c for c in COMMANDS if c.name == name)
        self._error(render([Diagnostic(what, file=f":{name}", hint=f"usage: :{name} {cmd.args}".rstrip())]))
        return False

    def _one_path(self, name: str, rest: str, default: str | None = None) -> Optional[str]:
        try:
            parts = shlex.split(rest)
        except ValueError as exc:
            self._usage_error(name, f"cannot read the file name: {exc}")
            return None
        if not parts and default:
            parts = [default]
        if len(parts) != 1:
            self._usage_error(name, "give one file name")
            return None
        from ..commands.common import output_path
        from ..commands.run import plot_file
        path = os.path.expanduser(parts[0])
        if name == "plot":
            path = plot_file(path)  # the name printed is the file written (`noext` -> noext.png)
        if name in _OUTPUT_COMMANDS:
            try:  # a folder, a missing folder, no permission: said now, not as a crash later
                output_path(path, f":{name}")
            except CtlError as exc:
                self._error(exc.render())
                return None
        return path

    def cmd_help(self, rest: str):
        if rest:
            name = _ALIASES.get(rest.lstrip(":"), rest.lstrip(":"))
            cmd = next((c for c in COMMANDS if c.name == name), None)
            if cmd is None:
                return self._usage_error("help", f"no command `:{name}`")
            self.out(f":{cmd.name} {cmd.args}".rstrip() + f"\n    {cmd.help}")
            return True
        self.out(report.help_text(COMMANDS))
        return True

    def cmd_quit(self, rest: str):
        self.quit = True
        return True

    def cmd_world(self, rest: str):
        if not rest:
            world = self.defs()[("world",)]
            self.out(f"world: {world.text}   (change it with :world NAME)")
            return True
        self.number += 1
        return self._statements(f"world {rest}", f"<in {self.number}>")

    def cmd_reset(self, rest: str):
        plan = self._definitions_plan()
        self.log.append(Record("reset"))
        self._reset_world(plan)
        state = self._state_or_none()
        where = f": tool at {report.pose_text(state.pose)}" if state else ""
        self.out(f"the world is in its start state{where}")
        return True

    def cmd_state(self, rest: str):
        if self.needs_reset:
            self._reset_world(self._definitions_plan())
        self.out(report.state_text(self, self._state_or_none()))
        return True

    def cmd_list(self, rest: str):
        from .save import session_program
        text, notes = session_program(self)
        self.out(text.rstrip("\n"))
        for note in notes:
            self.err(f"note: {note}")
        return True

    def cmd_plan(self, rest: str):
        if self.last is None:
            self.out("no move has run yet: :plan shows the last move's plan")
            return True
        self.out(report.plan_text(self.last))
        return True

    def _last_result(self, name: str):
        if self.last is None or self.last.result is None:
            self._error(render([Diagnostic(f"nothing to {'plot' if name == 'plot' else 'write'}: no move has "
                                           "run yet", file=f":{name}")]))
            return None
        return self.last.result

    def cmd_plot(self, rest: str):
        path = self._one_path("plot", rest, default="ctl-repl.png")
        if path is None:
            return False
        result = self._last_result("plot")
        if result is None:
            return False
        try:
            rec = self.last
            head = " ".join(rec.entry.text.split("\n")[0].split())
            engine.write_plot(result, path, rec.plan, base_dir=self._base_dir(),
                              title=f"ctl repl [{rec.entry.number}] {head}  —  "
                                    f"{report.outcome_phrase(result)}",
                              lines=lambda line: report._where(rec.combined, line)[1])
        except (ImportError, OSError, ValueError) as exc:  # no matplotlib, a full disk, a bad format
            self._error(render([Diagnostic(f"cannot draw: {exc}", file=":plot")]))
            return False
        self.out(f"plot written to {path}")
        return True

    def cmd_trace(self, rest: str):
        path = self._one_path("trace", rest)
        if path is None:
            return False
        result = self._last_result("trace")
        if result is None:
            return False
        try:
            engine.write_trace(result, path)
        except OSError as exc:  # a full disk, a file that went away
            self._error(render([Diagnostic(f"cannot write {path}: {exc.strerror or exc}", file=":trace")]))
            return False
        self.out(f"trace written to {path}")
        return True

    def cmd_save(self, rest: str):
        path = self._one_path("save", rest)
        if path is None:
            return False
        from .save import session_program
        text, notes = session_program(self)
        try:
            Path(path).write_text(text, encoding="utf-8")
        except OSError as exc:
            return self._usage_error("save", f"cannot write {path}: {exc.strerror}")
        episode = self.episode()
        ndefs = len(self.defs())
        self.out(f"saved {path}: {ndefs} definition{'s' if ndefs != 1 else ''} and {len(episode)} "
                 f"execution{'s' if len(episode) != 1 else ''}; `ctl run {shlex.quote(path)}"
                 f"{f' --seed {self.seed}' if self.seed else ''}` replays them")
        for note in notes:
            self.err(f"note: {note}")
        return True

    def cmd_load(self, rest: str):
        path = self._one_path("load", rest)
        if path is None:
            return False
        from ..commands.common import read_program
        text = read_program(path)
        self.number += 1
        return self._statements(text, path)

    def cmd_undo(self, rest: str):
        if not self.log:
            self.out("nothing to undo")
            return True
        rec = self.log.pop()
        if rec.kind == "reset":
            self.out("undid :reset")
        else:
            lines = rec.entry.text.strip().splitlines()
            more = " …" if len(lines) > 1 else ""
            self.out(f"undid [{rec.entry.number}] {lines[0]}{more}")
            if rec.kind == "def" and not rec.resets:
                back = self.defs().get(rec.entry.key)
                now = f"back to [{back.number}] {back.text.splitlines()[0]}" if back else "no longer defined"
                self.out(f"    {key_text(rec.entry.key)} is {now}")
        if rec is self.last:
            self.last = next((r for r in reversed(self.log) if r.kind == "exec"), None)
        if rec.kind in ("exec", "reset") or rec.resets:
            self._replay()
        return True


def _safe_stop(backend) -> None:
    """Command zero velocity (what the executor does on a safe stop)."""
    try:
        from ..backends.base import Twist, Twist6
        backend.command(Twist6() if getattr(backend, "space", "planar") == "spatial" else Twist())
        backend.step()
    except Exception:
        pass
