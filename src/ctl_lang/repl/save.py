# save.py - the session as a program that `ctl run` replays to the same outcomes
"""Write a REPL session as one ctl_lang program (``:save``, ``:list``).

Same outcome needs the same world, the same robot and the same sequence of moves, each with the
definitions it actually ran with. The program is:

1. the current ``world`` and ``robot`` (they cannot have changed during the episode: changing
   either puts the world back in its start state and begins a new episode);
2. the current params, frames and tasks;
3. the moves and runs executed since the start state, in the order they ran.

A move that ran with a definition which was redefined later (``param press = 10 N``, a move,
``param press = 15 N``, the same move again) must not pick up the new value on replay. Such a
move keeps its own version of what it used: the old definition is written under a new name
(``press_2``) and the move, or the task it ran, refers to that name. Versions are compared by
meaning, transitively (a task is a new version when a param it uses changed), and the current
definitions keep their names, so the file also reads as the session's end state.
"""

from __future__ import annotations

from dataclasses import fields, replace
from datetime import date

from ..errors import CtlError
from ..syntax import ast

__all__ = ["session_program", "references", "identity", "rename"]

_KIND_ORDER = ("world", "robot", "param", "frame", "task")


# ---- what a statement refers to --------------------------------------------------------------

def references(node: ast.Node, local: frozenset = frozenset()) -> list[tuple]:
    """Keys of the definitions ``node`` names: params, frames (moves), tasks (runs), in order.

    Names of task parameters are local inside the task's body (their defaults are not).
    """
    out: list[tuple] = []

    def visit(n, local):
        if isinstance(n, ast.Name):
            if n.id not in local:
                out.append(("param", n.id))
            return
        if isinstance(n, ast.TaskStmt):
            for p in n.params:
                if p.default is not None:
                    visit(p.default, local)
            inner = local | {p.name for p in n.params}
            for b in n.body:
                visit(b, inner)
            return
        if isinstance(n, ast.MoveStmt):
            out.append(("frame", n.frame))
        elif isinstance(n, ast.RunStmt):
            out.append(("task", n.task))
        for child in ast.iter_children(n):
            visit(child, local)

    visit(node, local)
    seen, ordered = set(), []
    for key in out:
        if key not in seen:
            seen.add(key)
            ordered.append(key)
    return ordered


def _deps(key: tuple, defs: dict) -> list[tuple]:
    return [k for k in references(defs[key].node) if k in defs and k != key]


def identity(key: tuple, defs: dict, memo: dict | None = None, active: frozenset = frozenset()):
    """What a definition means under ``defs``: its node and, recursively, its dependencies'.

    AST equality ignores layout (spans), so a definition typed again the same way is the same
    version. Hashable.
    """
    memo = {} if memo is None else memo
    if key in memo:
        return memo[key]
    if key in active:  # recursion is the checker's business; do not loop here
        return ("cycle", key)
    deps = tuple((d, identity(d, defs, memo, active | {key})) for d in _deps(key, defs))
    memo[key] = (defs[key].node, deps)
    return memo[key]


# ---- renaming ------------------------------------------------------------------------------

def rename(node: ast.Node, names: dict, local: frozenset = frozenset()) -> ast.Node:
    """A copy of ``node`` whose references use ``names`` (key -> new name)."""
    if isinstance(node, ast.Name):
        new = names.get(("param", node.id)) if node.id not in local else None
        return replace(node, id=new) if new and new != node.id else node
    if isinstance(node, ast.TaskStmt):
        params = tuple(replace(p, default=rename(p.default, names, local)) if p.default is not None else p
                       for p in node.params)
        inner = local | {p.name for p in node.params}
        body = tuple(rename(b, names, inner) for b in node.body)
        return replace(node, params=params, body=body)
    changes = {}
    for f in fields(node):
        value = getattr(node, f.name)
        if isinstance(value, ast.Node):
            new = rename(value, names, local)
            if new is not value:
                changes[f.name] = new
        elif isinstance(value, tuple) and any(isinstance(v, ast.Node) for v in value):
            new = tuple(rename(v, names, local) if isinstance(v, ast.Node) else v for v in value)
            if any(a is not b for a, b in zip(new, value)):
                changes[f.name] = new
    if isinstance(node, ast.MoveStmt) and names.get(("frame", node.frame), node.frame) != node.frame:
        changes["frame"] = names[("frame", node.frame)]
    if isinstance(node, ast.RunStmt) and names.get(("task", node.task), node.task) != node.task:
        changes["task"] = names[("task", node.task)]
    return replace(node, **changes) if changes else node


def _with_name(node: ast.Node, name: str) -> ast.Node:
    if isinstance(node, (ast.ParamStmt, ast.FrameStmt, ast.TaskStmt)) and node.name != name:
        return replace(node, name=name)
    return node


# ---- the program -------------------------------------------------------------------------

class _Versions:
    """Names for each distinct version of each definition the saved program needs."""

    def __init__(self, final: dict):
        self.final = final
        self.names: dict[tuple, str] = {}  # (key, identity) -> name
        self.taken = {k[1] for k in final if len(k) > 1}
        self.emitted: list[tuple] = []  # (key, identity, defs) in dependency order
        self.done: set = set()
        self.memo: dict[int, dict] = {}

    def ident(self, key, defs):
        return identity(key, defs, self.memo.setdefault(id(defs), {}))

    def name(self, key, defs) -> str:
        ident = self.ident(key, defs)
        if (key, ident) not in self.names:
            if len(key) == 1:
                self.names[(key, ident)] = ""
            elif key in self.final and self.ident(key, self.final) == ident:
                self.names[(key, ident)] = key[1]
            else:
                n = 2
                while f"{key[1]}_{n}" in self.taken:
                    n += 1
                self.names[(key, ident)] = f"{key[1]}_{n}"
                self.taken.add(f"{key[1]}_{n}")
        return self.names[(key, ident)]

    def visit(self, key, defs, active=frozenset()):
        ident = self.ident(key, defs)
        if (key, ident) in self.done or key in active:
            return
        for d in _deps(key, defs):
            self.visit(d, defs, active | {key})
        self.name(key, defs)
        self.done.add((key, ident))
        self.emitted.append((key, ident, defs))

    def mapping(self, keys, defs) -> dict:
        return {k: self.name(k, defs) for k in keys if k in defs and len(k) > 1}


def session_program(session) -> tuple[str, list[str]]:
    """The session's program text and notes for the person (what the file cannot replay)."""
    final = session.defs()
    episode = session.episode()
    versions = _Versions(final)
    # the final state first, so that it keeps the plain names; then what the moves used
    for key in final:
        versions.visit(key, final)
    for rec in episode:
        for key in references(rec.entry.node):
            if key in rec.defs:
                versions.visit(key, rec.defs)
    order = sorted(range(len(versions.emitted)),
                   key=lambda i: (_KIND_ORDER.index(versions.emitted[i][0][0]), i))
    statements, originals = [], []
    for i in order:
        key, _ident, defs = versions.emitted[i]
        entry = defs[key]
        node = rename(entry.node, versions.mapping(_deps(key, defs), defs))
        node = _with_name(node, versions.name(key, defs))
        statements.append(node)
        originals.append((entry, node is not entry.node))
    # `done` ends the task invocation a move belongs to; consecutive bare moves are one
    # invocation of `main` for `ctl run`, so a bare move that ended in `done` and is followed by
    # another bare move is written as a task of its own, run in its place
    taken = set(versions.taken) | {k[1] for k in final if len(k) > 1}
    wrapped, sequence = [], []
    for i, rec in enumerate(episode):
        node = rename(rec.entry.node, versions.mapping(references(rec.entry.node), rec.defs))
        entry = (rec.entry, node is not rec.entry.node)
        following = episode[i + 1].entry.node if i + 1 < len(episode) else None
        # (with `retry`, `if` or `let` in the program a top-level `done` ends the whole program:
        # so any bare move followed by anything is wrapped; one that reads a `let` cannot be)
        if isinstance(node, (ast.MoveStmt, ast.MoveToStmt)) and following is not None \
                and (isinstance(following, ast.MoveStmt) or _flow_program(episode)) \
                and not _reads_lets(node, episode) and rec.moves and rec.moves[-1].outcome == "done":
            name = f"step_{rec.entry.number}"
            while name in taken:
                name += "_"
            taken.add(name)
            wrapped.append((ast.TaskStmt(name, (), (node,), node.span), (rec.entry, True)))
            node, entry = ast.RunStmt(name, ()), (None, True)
        sequence.append((node, entry))
    for node, entry in wrapped:
        statements.append(node)
        originals.append(entry)
    for node, entry in sequence:
        statements.append(node)
        originals.append(entry)

    body = _format(statements, originals)
    notes = _notes(session, episode)
    n_moves = len(episode)
    header = (f"# saved by `ctl repl` on {date.today().isoformat()}: the session's definitions and the "
              f"{n_moves} execution{'s' if n_moves != 1 else ''} since the start state\n")
    return header + body, notes


def _format(statements: list, originals: list) -> str:
    """Each statement in canonical style, keeping the comments written inside it."""
    try:
        from .engine import format_program
        pieces = []
        for node, (entry, _renamed) in zip(statements, originals):
            pieces.append(format_program(ast.Program((node,)), _own_comments(node, entry)).rstrip("\n"))
    except ImportError:  # no formatter in this build: the statements as they were typed
        pieces = []
        for node, (entry, renamed) in zip(statements, originals):
            if entry is None or renamed:
                raise CtlError("cannot write renamed definitions without the formatter "
                               "(ctl_lang.syntax.fmt)") from None
            pieces.append(entry.text.strip())
    out = []
    for i, piece in enumerate(pieces):
        if i:
            same = type(statements[i]) is type(statements[i - 1]) and \
                isinstance(statements[i], (ast.ParamStmt, ast.RunStmt))
            out.append("\n" if same else "\n\n")
        out.append(piece)
    return "".join(out) + "\n"


def _own_comments(node: ast.Node, entry) -> str | None:
    """The entry's source with everything outside ``node`` blanked: only its own comments stay
    (line numbers are kept, so the formatter places them by the node's spans)."""
    if entry is None or not entry.source or node.span.end_pos <= node.span.start_pos:
        return None
    src, a, b = entry.source, node.span.start_pos, node.span.end_pos
    # a comment after the statement, on its last line, belongs to it too
    eol = src.find("\n", b)
    b = len(src) if eol < 0 else eol
    return "".join(ch if a <= i < b or ch == "\n" else " " for i, ch in enumerate(src))


def _flow_program(episode) -> bool:
    """Whether the saved program will have control flow (a top-level `done` then ends it)."""
    return any(isinstance(n, (ast.RetryStmt, ast.IfStmt, ast.LetStmt)) for rec in episode
               for n in ast.walk(rec.entry.node))


def _reads_lets(node, episode) -> bool:
    names = {rec.entry.node.name for rec in episode if isinstance(rec.entry.node, ast.LetStmt)}
    return any(isinstance(n, ast.Name) and n.id in names for n in ast.walk(node))


def _notes(session, episode) -> list[str]:
    notes = []
    before = session.episodes_before()
    if before:
        notes.append(f"{before} earlier execution{'s' if before != 1 else ''} (before the last reset of "
                     "the world) are not in the program: they do not affect the current state")
    for i, rec in enumerate(episode):
        last = i == len(episode) - 1
        if rec.interrupted:
            notes.append(f"[{rec.entry.number}] was stopped by Ctrl-C or --max-time: `ctl run` runs it to its "
                         "until condition" + ("" if last else ", so what follows may differ"))
        elif not last and (getattr(rec.result, "outcome", None) in ("fail", "stopped") if rec.result is not None
                           else any(m.outcome in ("fail", "stopped") for m in rec.moves)):
            notes.append(f"[{rec.entry.number}] ended in {rec.moves[-1].outcome}: `ctl run` stops there and "
                         "does not replay the executions after it (:undo it to drop it)")
    if session.seed:
        notes.append(f"the session ran with --seed {session.seed}: replay with `ctl run FILE --seed "
                     f"{session.seed}`")
    return notes
