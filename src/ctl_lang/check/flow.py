# flow.py - the checker's rules of control flow: retry, if, let, move to (DESIGN.md §9)
"""The checker's rules of control flow: retry, if, let, move to (DESIGN.md §9)."""

from __future__ import annotations

from collections import ChainMap
from typing import Mapping, MutableMapping

from ..syntax import ast
from ..syntax.printer import expr_text
from .moves import _views
from .rules import ANGLE, LENGTH, MEASUREMENT_NAMES, PLAIN, TRANSLATIONS, VELOCITY, _Sym, _head


class _Flow:
    """The rules of control flow: `retry`, `if`, `let`, `move to`.

    A part of :class:`ctl_lang.check._Checker`, which mixes the four together.
    """

    def _block(self, items, scope) -> None:
        """The statements of a block, in order, in a scope of their own (their `let`s end with it)."""
        inner: MutableMapping[str, _Sym] = ChainMap({}, scope)
        for item in items:
            self.visit(item, inner)

    def visit_RetryStmt(self, node: ast.RetryStmt, scope) -> None:
        value = self.expect(node.times, RETRIES, scope, "the number of tries")
        if value is not None and value.magnitude != int(value.magnitude):
            self.error(node.times, f"the number of tries must be a whole number, got {self.source(node.times)}",
                       "write e.g. `retry 3 times`", code="range")
        self._block(node.body, scope)
        if node.on_fail is not None:
            self._block(node.on_fail, scope)
        if not _can_fail(node.body, self.tasks, set()):
            self.warn(_head(node, "retry"), "this `retry` can never try again: nothing in its body can fail",
                      "a try ends with a `fail` outcome of an `until` line (its own moves or the tasks it runs)",
                      code="never-fails")

    def visit_IfStmt(self, node: ast.IfStmt, scope) -> None:
        for held in (n for n in ast.walk(node.cond) if isinstance(n, ast.Held)):
            self.error(held, "`for` has no meaning in an `if`: the condition is decided once, when it is reached",
                       "wait in an `until` first, e.g. `until y force > 5 N for 0.2 s`", code="misplaced")
        self.visit(node.cond, scope)
        self._zero_measures(node.cond, "an `if`")
        if not self._reads_the_run(node.cond, scope):
            ever, always = _views(node.cond, self, scope)
            truth = "always true" if always else ("always false" if not ever else "fixed before the run")
            self.warn(_head(node, "if"), f"this `if` is decided before the program runs: its condition is {truth}",
                      "an `if` reads a measurement or a `let`; a condition of params and numbers never changes",
                      code="constant-if")
        self._block(node.body, scope)
        if node.orelse is not None:
            self._block(node.orelse, scope)

    def _reads_the_run(self, cond: ast.Node, scope) -> bool:
        """Whether a condition reads a measurement or a `let` (else it is decided by the program)."""
        for n in ast.walk(cond):
            if isinstance(n, ast.Measure):
                return True
            if isinstance(n, ast.Name):
                sym = scope.get(n.id)
                if sym is not None and sym.kind == "let":
                    return True
        return False

    def visit_MoveToStmt(self, node: ast.MoveToStmt, scope) -> None:
        n = sum(1 for d in self.directions if d in TRANSLATIONS)  # 2 planar, 3 spatial
        counts = (n, len(self.directions))
        if len(node.target) not in counts:
            names = ", ".join(self.directions[:n])
            angles = ", ".join(self.directions[n:])
            first, last = node.target[0].span, node.target[-1].span  # the caret under the values
            where = ((first.line, first.col, last.end_col) if first.line == last.end_line == first.end_line
                     and last.end_col > first.col else node)
            self.error(where, f"`move to {node.frame}` takes {counts[0]} or {counts[1]} values in the {self.space} space "
                       f"({names}, then {angles}), got {len(node.target)}",
                       f"e.g. `move to {node.frame} ({', '.join('0 mm' for _ in range(n))}) at 20 mm/s`",
                       code="move-to")
        else:
            for k, value in enumerate(node.target):
                want = LENGTH if k < n else ANGLE
                self.expect(value, want, scope, f"the `{self.directions[k]}` of the pose", runtime=True)
        self.expect(node.speed, VELOCITY._replace(positive=True, zero_why="the path's speed, e.g. `at 20 mm/s`"),
                    scope, "the speed of `move to`")
        if node.until is not None:
            self.visit(node.until, scope)

    def visit_LetStmt(self, node: ast.LetStmt, scope) -> None:
        where = self._find(node, r"let\s+(\w+)")
        if node.name in MEASUREMENT_NAMES:
            self._shadows_measurement(node, "let", r"let\s+(\w+)")
        elif node.name in scope:
            sym = scope[node.name]
            self.error(where, f"`{node.name}` is already a {sym.kind} (line {sym.line}); a `let` gives a new name",
                       "give the `let` another name", code="duplicate")
            return
        dim = None
        if self._allowed(node.value, ramp=False, percent=False, measure=True, place="a `let`"):
            dim = self.dim_of(node.value, scope, self._measure_dim)
            self._zero_measures(node.value, "a `let`")
        scope[node.name] = _Sym(dim, None, node.span.line, "let")

    def _zero_measures(self, expr: ast.Node, where: str) -> None:
        """README: `time`, `distance` and `displacement` are 0 where an `if` or a `let` reads them."""
        for m in (n for n in ast.walk(expr) if isinstance(n, ast.Measure)):
            if m.quantity in ("time", "distance", "displacement"):
                self.warn(m, f"`{expr_text(m)}` is always 0 in {where}: it counts from the start of a move",
                          f"{where} reads the robot as it is when reached: its pose, force and velocity; "
                          "to act on time or distance, end a move on it (`until time > 2 s`)",
                          code="constant-if" if where == "an `if`" else "constant-let")



_FLOW = (ast.MoveStmt, ast.MoveToStmt, ast.RunStmt, ast.RetryStmt, ast.IfStmt, ast.LetStmt)


#: `retry N times`: a whole number of tries, at least 1
RETRIES = PLAIN._replace(what="a number of tries", positive=True, low=1.0, high=1000.0)


def _flow_walk(statements, into_tasks: bool = False):
    """The statements of a block and of the blocks inside it (`retry`, `on fail`, `if`, `else`),
    depth first; with ``into_tasks`` the bodies of tasks as well."""
    for s in statements:
        yield s
        if isinstance(s, ast.RetryStmt):
            yield from _flow_walk(s.body + (s.on_fail or ()), into_tasks)
        elif isinstance(s, ast.IfStmt):
            yield from _flow_walk(s.body + (s.orelse or ()), into_tasks)
        elif into_tasks and isinstance(s, ast.TaskStmt):
            yield from _flow_walk(s.body, into_tasks)


def _can_fail(statements, tasks: Mapping[str, ast.TaskStmt], seen: set) -> bool:
    """Whether running ``statements`` can end in a `fail` outcome (a safe stop is not one)."""
    for s in _flow_walk(statements):
        if isinstance(s, ast.MoveToStmt):
            return True  # it fails when the pose is not reached in time
        if isinstance(s, ast.MoveStmt) and s.until is not None:
            if any(line.outcome.kind == "fail" for line in s.until.lines):
                return True
        elif isinstance(s, ast.RunStmt) and s.task in tasks and s.task not in seen:
            seen.add(s.task)
            if _can_fail(tasks[s.task].body, tasks, seen):
                return True
    return False
