# names.py - the checker's pass, its reports, and the rules of names and scopes (params, tasks, runs)
"""The checker's pass, its reports, and the rules of names and scopes (params, tasks, runs)."""

from __future__ import annotations

import re
from collections import ChainMap
from typing import Mapping, MutableMapping

from .. import units as U
from ..errors import Diagnostic
from ..expr import DimensionError, Value, infer
from ..syntax import ast
from ..units import Dim, describe
from .flow import _FLOW, _flow_walk
from .rules import (BUILTIN_WORLD_SPACE, MAX_TASK_DEPTH, MEASUREMENT_NAMES, SPACES, WORLDS, Want,
                    _Sym, _in_units, _plural, _suggest)


class _Names:
    """The pass over the program, its reports, and the rules of names and scopes.

    A part of :class:`ctl_lang.check._Checker`, which mixes the four together.
    """

    def __init__(self, program: ast.Program, text: str, path: str, space: str | None):
        self.program, self.text, self.path = program, text, path
        self.errors: list[Diagnostic] = []
        self.warnings: list[Diagnostic] = []
        self.param_values: dict[str, Value] = {}
        self.params: dict[str, _Sym] = {}
        self.frames: dict[str, ast.FrameStmt] = {}
        self.tasks: dict[str, ast.TaskStmt] = {}
        self.world = "wall"
        self.world_params: dict[str, Want] | None = WORLDS["wall"]
        self.space = space or BUILTIN_WORLD_SPACE
        self.space_given = space is not None
        self.directions = SPACES[self.space]
        self.arg_dims: dict[tuple[str, str], Dim] = {}
        self.param_lines: dict[str, int] = {}
        self.let_lines: dict[str, list[int]] = {}  # every `let` of the program, by name
        self.overrides: dict[str, str] = {}  # -p name=value: a param's value as given (check())

    def _where(self, where) -> tuple[int, int, int | None]:
        if isinstance(where, tuple):
            return where
        span = where.span if isinstance(where, ast.Node) else where
        end = span.end_col if span.end_line == span.line and span.end_col > span.col else None
        return span.line, span.col, end

    def error(self, where, message: str, hint: str | None = None, code: str = "semantic") -> None:
        line, col, end = self._where(where)
        self.errors.append(Diagnostic(message, line, col, self.path, hint=hint, end_col=end, code=code))

    def warn(self, where, message: str, hint: str | None = None, code: str = "warning") -> None:
        line, col, end = self._where(where)
        self.warnings.append(Diagnostic(message, line, col, self.path, hint=hint,
                                        severity="warning", end_col=end, code=code))

    def _find(self, node: ast.Node, pattern: str):
        """Position (line, col, end_col) of group 1 of ``pattern`` inside ``node``'s source."""
        span = node.span
        if self.text and span.end_pos > span.start_pos:
            m = re.compile(pattern).search(self.text, span.start_pos, span.end_pos)
            if m:
                start, end = m.start(1), m.end(1)
                line = self.text.count("\n", 0, start) + 1
                col = start - self.text.rfind("\n", 0, start)
                return (line, col, col + (end - start))
        return self._where(node)

    def run(self) -> None:
        statements = self.program.statements
        self._collect(statements)
        for stmt in statements:  # params first: they are global constants, in order
            if isinstance(stmt, ast.ParamStmt):
                self.visit(stmt, self.params)
        self._collect_arg_dims(statements)
        # the top level runs in order: its `let`s hold from where they stand (a layer over the
        # params); declarations see the params only
        top: MutableMapping[str, _Sym] = ChainMap({}, self.params)
        for stmt in statements:
            if isinstance(stmt, _FLOW):
                self.visit(stmt, top)
            elif not isinstance(stmt, ast.ParamStmt):
                self.visit(stmt, self._global_scope())
        self._check_recursion()

    def visit(self, node: ast.Node, scope: dict[str, _Sym]) -> None:
        method = getattr(self, f"visit_{type(node).__name__}", None)
        if method is None:  # a node class this pass does not know: a bug of ours
            raise TypeError(f"the checker has no rule for {type(node).__name__}")
        method(node, scope)

    def _global_scope(self) -> Mapping[str, _Sym]:
        # read-only view, no copy: a copy per statement made `ctl check` quadratic in the
        # number of params (47k params took 17 s)
        return self.params

    def _collect(self, statements) -> None:
        """Definitions first, so frames and tasks may be used before they are written."""
        worlds = [s for s in statements if isinstance(s, ast.WorldStmt)]
        for extra in worlds[1:]:
            self.error(extra, f"a second `world` statement; the world is already chosen at line {worlds[0].span.line}",
                       "a program has one `world` statement", code="duplicate")
        if worlds:
            w = worlds[0]
            if w.path is not None:
                self.world, self.world_params = w.path, None
            elif w.name in WORLDS:
                self.world, self.world_params = w.name, WORLDS[w.name]
            else:
                self.world, self.world_params = w.name, None
            if not self.space_given:  # the world decides the space (DESIGN.md §8)
                from ..backends.worlds import world_space
                self.space = world_space(w.name, w.path)
                self.directions = SPACES[self.space]
        for s in statements:
            if isinstance(s, ast.ParamStmt):
                self.param_lines.setdefault(s.name, s.span.line)
        for s in _flow_walk(statements, into_tasks=True):
            if isinstance(s, ast.LetStmt):
                self.let_lines.setdefault(s.name, []).append(s.span.line)
        robots = [s for s in statements if isinstance(s, ast.RobotStmt)]
        for extra in robots[1:]:
            self.error(extra, f"a second `robot` block; the robot is already described at line {robots[0].span.line}",
                       "put all robot settings in one `robot { … }` block", code="duplicate")
        for kind, table in (("frame", self.frames), ("task", self.tasks)):
            cls = ast.FrameStmt if kind == "frame" else ast.TaskStmt
            for s in statements:
                if not isinstance(s, cls):
                    continue
                if s.name in table:
                    self.error(self._find(s, rf"{kind}\s+(\w+)"),
                               f"{kind} `{s.name}` is already defined at line {table[s.name].span.line}",
                               f"give the second {kind} another name", code="duplicate")
                else:
                    table[s.name] = s

    def _collect_arg_dims(self, statements) -> None:
        """Dimensions of task arguments without a default, taken from the `run` calls."""
        runs = [s for s in _flow_walk(statements) if isinstance(s, ast.RunStmt)]
        runs += [b for t in self.tasks.values() for b in _flow_walk(t.body) if isinstance(b, ast.RunStmt)]
        # a param whose dimension is unknown (an error of its own) gives none here
        dims = {name: sym.dim for name, sym in self.params.items() if sym.dim is not None}
        for run in runs:
            task = self.tasks.get(run.task)
            if task is None:
                continue
            for param, arg in self._bind_args(task, run, report=False).items():
                if param.default is None and (task.name, param.name) not in self.arg_dims:
                    try:
                        self.arg_dims[(task.name, param.name)] = infer(arg.value, dims)
                    except DimensionError:
                        pass

    def _unknown_name(self, node: ast.Name, scope: dict[str, _Sym]) -> None:
        lets = self.let_lines.get(node.id)
        if lets and node.id not in scope:
            after = [line for line in lets if line > node.span.line]
            if after:
                self.error(node, f"`{node.id}` is used before its `let` at line {after[0]} is reached",
                           "a `let` is evaluated when the program reaches it; move it above this use",
                           code="let-order")
            elif self._before_the_run(node) is not None:
                self.error(node, f"`{node.id}` is a `let`, known only when the program runs; "
                                 f"{self._before_the_run(node)} is fixed before the run",
                           "a param is a constant: use the `let` itself where its value is needed "
                           "(conditions, setpoints, `move to` targets)" if self._before_the_run(node) == "a param"
                           else "use a param here; a `let` may be used in conditions, setpoints and `move to` targets",
                           code="misplaced")
            else:
                task = next((t for t in self.tasks.values()
                             if t.span.line <= node.span.line <= t.span.end_line), None)
                if task is not None and not any(task.span.line <= line <= task.span.end_line for line in lets):
                    hint = (f"a task does not see the `let`s of the code that runs it (and `run` arguments "
                            f"are known before the run): take the reading with a `let` inside task `{task.name}`")
                else:
                    hint = ("a `let` holds for the rest of its own block (task, `retry`, `if` or the top "
                            "level); write it in the block that uses it")
                self.error(node, f"`{node.id}` (the `let` at line {lets[-1]}) is not visible here", hint,
                           code="let-order")
            return
        later = self.param_lines.get(node.id)
        if later is not None and node.id not in scope:
            self.error(node, f"param `{node.id}` is used before its definition at line {later}",
                       "move the param above the place that uses it", code="unknown-name")
            return
        if node.id in self.frames:
            hint = f"`{node.id}` is a frame; a value here is a number with a unit, a param or a task argument"
        else:
            hint = _suggest(node.id, scope, "a value is a number with a unit, a param or a task argument")
        self.error(node, f"unknown name `{node.id}`", hint, code="unknown-name")

    def visit_ParamStmt(self, node: ast.ParamStmt, scope) -> None:
        if node.name in self.params:
            self.error(self._find(node, r"param\s+(\w+)"),
                       f"param `{node.name}` is already defined at line {self.params[node.name].line}",
                       "a param is defined once; give this one another name", code="duplicate")
            return
        if node.name in MEASUREMENT_NAMES:
            self._shadows_measurement(node, "param", rf"param\s+(\w+)")
        dim = value = None
        # a param may hold a percentage, for the `speed` of a law (`param gain = 71 %`)
        if self._allowed(node.value, ramp=False, percent=True, measure=False, place=f"param `{node.name}`"):
            dim = self.dim_of(node.value, self.params)
            if dim is not None:
                value = self._value(node.value, self.params)
        if value is not None and node.name in self.overrides:
            value = self._overridden(node.name, value)
        self.params[node.name] = _Sym(dim, value, node.span.line, "param")
        if value is not None:
            self.param_values[node.name] = value

    def _before_the_run(self, node: ast.Node):
        """What a top-level statement fixed before the run (a param, the world, the robot, a
        frame) that holds ``node`` is called, or None."""
        kinds = {ast.ParamStmt: "a param", ast.WorldStmt: "the world", ast.RobotStmt: "the robot",
                 ast.FrameStmt: "a frame"}
        at = node.span.start_pos
        for statement in self.program.statements:
            what = kinds.get(type(statement))
            if what and statement.span.start_pos <= at < statement.span.end_pos:
                return what
        return None

    def _overridden(self, name: str, written: Value) -> Value:
        """The value ``-p name=…`` gives a param, when it is one of the same kind; else the
        written one (the compiler then says what is wrong with the override)."""
        from ..expr import evaluate
        from ..syntax import parse
        try:
            statements = parse(f"param __p = {self.overrides[name]}", "<command line>").statements
            known = {n: sym.value for n, sym in self.params.items() if sym.value is not None}
            given = evaluate(statements[0].value, known)
        except Exception:  # not a value: the compiler reports it, naming the -p
            return written
        if given.dim != written.dim or given.percent != written.percent:
            return written
        return given

    def _shadows_measurement(self, node: ast.Node, kind: str, pattern: str | None) -> None:
        name = node.name
        where = self._find(node, pattern) if pattern else node
        self.error(where, f"a {kind} cannot be named `{name}`: `{name}` is a measurement",
                   f"`{name}` always reads the measurement, so this {kind} could never be used; "
                   f"give it another name", code="duplicate")

    def visit_TaskStmt(self, node: ast.TaskStmt, scope) -> None:
        # task arguments shadow params of the same name (a layer over the params, not a copy)
        inner: MutableMapping[str, _Sym] = ChainMap({}, self.params)
        seen: dict[str, ast.TaskParam] = {}
        for p in node.params:
            if p.name in MEASUREMENT_NAMES:
                self._shadows_measurement(p, "task parameter", None)
            if p.name in seen:
                self.error(p, f"task `{node.name}` has two parameters named `{p.name}`",
                           "give each parameter of a task its own name", code="duplicate")
                continue
            seen[p.name] = p
            dim = value = None
            if p.default is not None:
                if self._allowed(p.default, ramp=False, percent=True, measure=False, place="a default"):
                    dim = self.dim_of(p.default, self.params)
                    if dim is not None:
                        value = self._value(p.default, self.params)
            else:
                dim = self.arg_dims.get((node.name, p.name))
            inner[p.name] = _Sym(dim, value, p.span.line, "argument")
        for item in node.body:
            self.visit(item, inner)

    def _bind_args(self, task: ast.TaskStmt, run: ast.RunStmt, report: bool) -> dict:
        """Map the arguments of ``run`` to the parameters of ``task`` (errors when ``report``)."""
        bound: dict = {}
        by_name = {p.name: p for p in task.params}
        keyword_seen = False
        position = 0
        for arg in run.args:
            if arg.name is None:
                if keyword_seen:
                    if report:
                        self.error(arg, "a positional argument after a named one",
                                   "write named arguments last, e.g. `run t(10 N, v = 5 mm/s)`", code="argument")
                    continue
                if position >= len(task.params):
                    if report:
                        self.error(arg, f"task `{task.name}` takes {len(task.params)} argument"
                                   f"{'s' if len(task.params) != 1 else ''}, got more",
                                   f"its parameters are {', '.join(p.name for p in task.params) or 'none'}",
                                   code="argument")
                    continue
                param = task.params[position]
                position += 1
            else:
                keyword_seen = True
                param = by_name.get(arg.name)
                if param is None:
                    if report:
                        self.error(arg, f"task `{task.name}` has no parameter `{arg.name}`",
                                   _suggest(arg.name, by_name,
                                            f"its parameters are {', '.join(by_name) or 'none'}"),
                                   code="argument")
                    continue
            if param in bound:
                if report:
                    self.error(arg, f"argument `{param.name}` of task `{task.name}` is given twice",
                               code="argument")
                continue
            bound[param] = arg
        return bound

    def visit_RunStmt(self, node: ast.RunStmt, scope) -> None:
        task = self.tasks.get(node.task)
        if task is None:
            self.error(self._find(node, r"run\s+(\w+)"), f"unknown task `{node.task}`",
                       _suggest(node.task, self.tasks,
                                f"the tasks are {', '.join(self.tasks)}" if self.tasks else
                                "define it first: `task NAME { … }`"), code="unknown-name")
            for arg in node.args:
                self.dim_of(arg.value, scope)
            return
        bound = self._bind_args(task, node, report=True)
        missing = [p.name for p in task.params if p.default is None and p not in bound]
        if missing:
            self.error(self._find(node, r"run\s+(\w+)"),
                       f"missing argument{'s' if len(missing) > 1 else ''} {_plural(missing)} of task `{task.name}`",
                       f"write e.g. `run {task.name}({', '.join(m + ' = …' for m in missing)})`",
                       code="argument")
        for param, arg in bound.items():
            if not self._allowed(arg.value, ramp=False, percent=True, measure=False,
                                 place=f"argument `{param.name}`"):
                continue
            if self.let_lines and not self._no_lets(arg.value, scope, f"argument `{param.name}`"):
                continue
            dim = self.dim_of(arg.value, scope)
            if dim is None:
                continue
            want = None
            if param.default is not None:
                want = self.dim_of(param.default, self.params)
            else:
                want = self.arg_dims.get((task.name, param.name))
            if want is not None and dim != want:
                lit = arg.value.operand if isinstance(arg.value, ast.Neg) else arg.value
                if dim == U.DIMENSIONLESS and isinstance(lit, ast.Quantity) and lit.unit is None:
                    self.error(arg.value, f"missing unit: expected {_in_units(want)} for `{param.name}`, got a plain number",
                               f"write `{self.source(arg.value)} {U.canonical_unit(want)}`", code="missing-unit")
                else:
                    self.error(arg.value, f"expected {_in_units(want)} for `{param.name}`, got {describe(dim)}",
                               f"`{param.name}` of task `{task.name}` is {describe(want)}", code="unit")

    def _check_recursion(self) -> None:
        """Tasks that run themselves (each cycle once), and chains of runs nested deeper than
        :data:`MAX_TASK_DEPTH`. Iterative, so a chain of 950 tasks is an error, not a crash."""
        calls = {name: [b for b in _flow_walk(t.body) if isinstance(b, ast.RunStmt) and b.task in self.tasks]
                 for name, t in self.tasks.items()}
        reported: set[frozenset] = set()
        depth: dict[str, int] = {}  # levels of tasks below and including a finished task
        for root in self.tasks:
            if root in depth:
                continue
            path, on_path = [root], {root}
            stack = [iter(calls[root])]
            while stack:
                run = next(stack[-1], None)
                if run is None:  # every run of path[-1] seen: it is finished
                    stack.pop()
                    name = path.pop()
                    on_path.discard(name)
                    depth[name] = 1 + max((depth.get(r.task, 0) for r in calls[name]), default=0)
                    continue
                if run.task in on_path:
                    cycle = path[path.index(run.task):] + [run.task]
                    if frozenset(cycle) not in reported:
                        reported.add(frozenset(cycle))
                        self.error(self._find(run, r"run\s+(\w+)"),
                                   f"task `{run.task}` runs itself ({' → '.join(cycle)})",
                                   "a task cannot run itself, directly or through other tasks",
                                   code="recursion")
                    continue
                if run.task in depth:
                    continue
                path.append(run.task)
                on_path.add(run.task)
                stack.append(iter(calls[run.task]))
        deepest = max(depth, key=depth.get, default=None)
        if deepest is not None and depth[deepest] > MAX_TASK_DEPTH:
            self.error(self._find(self.tasks[deepest], r"task\s+(\w+)"),
                       f"task `{deepest}` runs tasks {depth[deepest]} levels deep; at most {MAX_TASK_DEPTH} are allowed",
                       "flatten the chain: let one task run the others in turn", code="recursion")

