# check.py - semantic checks of a parsed program: names, directions, units, laws, outcomes
"""Semantic checking of a ctl_lang program.

``check(program, text, path)`` returns a :class:`Checked` program or raises
:class:`~ctl_lang.errors.CtlSemanticError` (:class:`~ctl_lang.errors.CtlUnitError` when every
problem is one of units) carrying *every* problem found, sorted by position. Warnings (a move
that can never end, ...) come back in ``Checked.warnings``.

The rules, in the order a reader meets them in a program:

* **world** — one ``world`` statement at most (none: the ``wall`` world's planar space). Built-in
  worlds and their parameters are in :data:`WORLDS`; a world given by file (``world "x.toml"``)
  accepts any parameter. Every world of this project is planar (directions ``x y az``); a
  spatial backend may pass ``space="spatial"``.
* **robot** — one block; each setting at most once; dimensions and ranges in :data:`ROBOT`.
* **param** — defined once; its value is a constant (no measurement, no ``ramp``, no ``%``)
  and may use the params above it. Params are global: tasks and moves see every param.
* **frame**, **task** — defined once; may be used before their definition (they are
  declarations). Task arguments shadow params of the same name inside the task; a default may
  use params only. An argument without a default takes its dimension from the ``run`` calls.
* **run** — a known task, known arguments, none missing, none twice; a task may not run itself.
* **move** — a known frame; each direction of the space exactly once; the setpoint dimension
  fits the direction (:func:`setpoint_want`); laws and gains from :data:`LAWS`; a tracking
  direction is a rotation, needs a translation of the mode it tracks and a ``tracked`` frame.
* **until** — measurements only here (``<dir> force|velocity|position|displacement``,
  ``distance``, ``time``); both sides of a comparison of one dimension; ``for`` durations
  constant and positive; a ``fail`` message not empty. A move without ``until``, or whose every
  ``until`` line can never become true, is warned about.
* **units** — a number without a unit where one is needed is a "missing unit" error; ``%`` only
  in ``speed``; ``ramp`` only in setpoints and feedforward.
"""

from __future__ import annotations

import difflib
import re
from collections import ChainMap
from dataclasses import dataclass, field
from typing import Callable, Iterable, Mapping, MutableMapping, NamedTuple, Optional

from . import units as U
from .errors import CtlSemanticError, CtlUnitError, Diagnostic
from .expr import DimensionError, Value, evaluate, infer, is_constant
from .syntax import ast
from .syntax.printer import expr_text
from .space import PERPENDICULAR, SPATIAL
from .space import SPACES as _SPACES
from .units import Dim, describe

__all__ = ["Checked", "check", "Want", "WORLDS", "LAWS", "ROBOT", "SPACES", "TRANSLATIONS",
           "ROTATIONS", "setpoint_want", "measure_dim", "BUILTIN_WORLD_SPACE"]

SPACES = {name: space.directions for name, space in _SPACES.items()}
TRANSLATIONS = frozenset(SPATIAL.translations)
ROTATIONS = frozenset(SPATIAL.rotations)
BUILTIN_WORLD_SPACE = "planar"


class Want(NamedTuple):
    """What a place in a program expects: the accepted dimensions and how to say it."""

    dims: tuple[Dim, ...]
    what: str  # "a force in N"
    unit: str  # the unit of the "write `10 N`" hint ("" for a plain number)
    positive: bool = False  # value must be > 0
    nonnegative: bool = False  # value must be >= 0
    percent: bool = False  # a value in % (only `speed`)
    low: Optional[float] = None  # sane range, canonical units (mm, N, s, rad), inclusive
    high: Optional[float] = None


# `high` bounds the magnitude of every value of a kind (a signed one within ±high): far beyond
# any robot, and far below where the compiler's models overflow (a force of 1e308 N, a gain of
# 1e308 /s made the contour prediction fail with a math domain error).
FORCE = Want((U.FORCE,), "a force in N", "N", high=1e6)
TORQUE = Want((U.TORQUE,), "a torque in N*mm", "N*mm", high=1e9)
VELOCITY = Want((U.VELOCITY,), "a velocity in mm/s", "mm/s", high=1e5)
ANGULAR_VELOCITY = Want((U.ANGULAR_VELOCITY,), "an angular velocity in rad/s", "rad/s", high=1e3)
LENGTH = Want((U.LENGTH,), "a length in mm", "mm", high=1e7)
ANGLE = Want((U.ANGLE,), "an angle in rad or deg", "deg", high=1e4)
DURATION = Want((U.TIME,), "a duration in s", "s", positive=True, high=1e9)
PLAIN = Want((U.DIMENSIONLESS,), "a plain number", "")
GAIN_RATE = Want((U.RATE, U.ANGULAR_VELOCITY), "a rate in 1/s", "/s", positive=True, high=1e4)
PERCENT = Want((U.DIMENSIONLESS,), "a percentage", "%", positive=True, percent=True)

# Gains of each control law (DESIGN.md §4). With no gains a law is designed by the compiler;
# `speed` scales the designed gains and so cannot be combined with explicit ones.
LAWS: dict[str, dict[str, Want]] = {
    "I": {"ki": GAIN_RATE, "speed": PERCENT},
    "PI": {"kp": PLAIN._replace(what="a plain number", positive=True, high=1e3), "ki": GAIN_RATE,
           "speed": PERCENT},
    "state_feedback": {"speed": PERCENT},
}
TRACKING_LAWS = ("I", "PI")

# Robot settings: what each expects, and the sane range of each physical quantity (canonical
# units). Outside it the control design divides by nearly nothing or overflows, and the physics
# engine aborts the process (a compliance of 1e-320 mm/N gives an infinite spring mass ratio);
# the ranges are wide enough for any real robot and are named in the message.
ROBOT: dict[str, Want] = {
    "omega": Want((U.ANGULAR_VELOCITY, U.RATE), "an angular frequency in rad/s or 1/s", "rad/s",
                  positive=True, low=0.01, high=1000.0),
    "zeta": PLAIN._replace(positive=True, low=0.01, high=100.0),
    "rate": Want((U.RATE,), "a rate in Hz", "Hz", positive=True, low=0.1, high=10000.0),
    "resolution": LENGTH._replace(nonnegative=True, high=100.0),
    "noise": FORCE._replace(nonnegative=True, high=10000.0),
    "limit force": FORCE._replace(positive=True, low=1e-3, high=1e6),
    "limit torque": TORQUE._replace(positive=True, low=1e-3, high=1e9),
    "limit velocity": VELOCITY._replace(positive=True, low=1e-3, high=1e5),
    "compliance": Want((U.COMPLIANCE_LINEAR,), "a compliance in mm/N", "mm/N", positive=True,
                       low=1e-6, high=100.0),
    "compliance rotation": Want((U.COMPLIANCE_ANGULAR,), "a rotational compliance in rad/(N*mm)",
                                "rad/(N*mm)", positive=True, low=1e-10, high=1.0),
}

#: How deep tasks may run each other (a task that runs a task that runs ...).
MAX_TASK_DEPTH = 100

#: Measurements a name would hide: `param time = 5 s` could never be read (`time` is the
#: measurement wherever a value is written), so such a name is an error.
MEASUREMENT_NAMES = ("time", "distance")

# `arm NAME` and `servo NAME` of a spatial robot (DESIGN.md §8)
ROBOT_CHOICES: dict[str, tuple[str, ...]] = {"arm": ("point", "ur5e"),
                                             "servo": ("computed_torque", "independent")}


# The compliance's damping, a time constant τ in s (the sensor reads k0·(δ + τ·dδ/dt)), and the
# computation delay from a reading to its command, in s (whole ticks: see docs/laws.md).
ROBOT["damping"] = DURATION._replace(positive=False, nonnegative=True)
ROBOT["delay"] = DURATION._replace(positive=False, nonnegative=True)


def _world_wants() -> dict[str, dict[str, Want]]:
    """What each built-in world's parameters expect, from the worlds' own table.

    The dimensions and defaults live with the worlds (:data:`ctl_lang.backends.worlds.WORLD_PARAMS`,
    which imports no physics); the checker adds only the ranges.
    """
    from .backends.worlds import WORLD_PARAMS

    by_dim = {U.FORCE: FORCE, U.LENGTH: LENGTH, U.ANGLE: ANGLE, U.VELOCITY: VELOCITY,
              U.TIME: DURATION._replace(positive=False), U.DIMENSIONLESS: PLAIN,
              U.STIFFNESS_LINEAR: Want((U.STIFFNESS_LINEAR,), "a stiffness in N/mm", "N/mm")}
    nonnegative = {"friction", "gap", "chamfer", "disturbance_at"}
    positive = {"clearance", "peg_width", "depth", "servo_stiffness"}
    return {world: {name: by_dim[spec.dim]._replace(positive=name in positive,
                                                    nonnegative=name in nonnegative)
                    for name, spec in params.items()}
            for world, params in WORLD_PARAMS.items() if world != "file"}


WORLDS: dict[str, dict[str, Want]] = _world_wants()


def _world_sizes(world: Optional[str]) -> dict[str, int]:
    """The parameters of a built-in world written as tuples, and their lengths."""
    from .backends.worlds import WORLD_PARAMS
    return {name: spec.size for name, spec in WORLD_PARAMS.get(world or "", {}).items() if spec.size > 1}

_MEASURES = ("force", "velocity", "position", "displacement")


def setpoint_want(direction: str, mode: str) -> Want:
    """What the setpoint of ``direction`` in ``mode`` (velocity | force) expects."""
    rotation = direction in ROTATIONS
    if mode == "force":
        return TORQUE if rotation else FORCE
    return ANGULAR_VELOCITY if rotation else VELOCITY


def measure_dim(direction: Optional[str], quantity: str) -> Dim:
    """The dimension of a measurement: ``y force`` is N, ``az force`` N*mm, ``time`` s, ..."""
    if direction is None:
        return U.TIME if quantity == "time" else U.LENGTH
    rotation = direction in ROTATIONS
    return {
        "force": U.TORQUE if rotation else U.FORCE,
        "velocity": U.ANGULAR_VELOCITY if rotation else U.VELOCITY,
        "position": U.ANGLE if rotation else U.LENGTH,
        "displacement": U.ANGLE if rotation else U.LENGTH,
    }[quantity]


@dataclass
class Checked:
    """A program that passed the checks, with the text it came from and its warnings.

    ``params`` holds every param's canonical value; ``space`` is ``planar`` or ``spatial`` and
    ``directions`` the directions of that space; ``world`` is the world's name (or file path).
    """

    program: ast.Program
    text: str
    path: str
    warnings: list[Diagnostic] = field(default_factory=list)
    params: dict[str, Value] = field(default_factory=dict)
    space: str = "planar"
    directions: tuple[str, ...] = SPACES["planar"]
    world: str = "wall"


class _Sym(NamedTuple):
    """A name in scope: its dimension and value (None when not known at check time)."""

    dim: Optional[Dim]
    value: Optional[Value]
    line: int
    kind: str  # param | argument


_UNIT_CODES = {"unit", "missing-unit"}


def check(program: ast.Program, text: str = "", path: str = "<input>", *,
          space: str | None = None) -> Checked:
    """Check ``program``; return it with its warnings or raise every error at once."""
    checker = _Checker(program, text, path, space)
    try:
        checker.run()
    except RecursionError:
        from .syntax.parser import too_deep
        raise CtlSemanticError(too_deep(path), text) from None
    if checker.errors:
        cls = CtlUnitError if all(d.code in _UNIT_CODES for d in checker.errors) else CtlSemanticError
        raise cls(checker.errors, text)
    return Checked(program, text, path, sorted(checker.warnings, key=lambda d: (d.line, d.col)),
                   dict(checker.param_values), checker.space, checker.directions, checker.world)


def _plural(words: list[str]) -> str:
    quoted = [f"`{w}`" for w in words]
    if len(quoted) == 1:
        return quoted[0]
    return ", ".join(quoted[:-1]) + " and " + quoted[-1]


def _suggest(word: str, choices: Iterable[str], fallback: str | None = None) -> str | None:
    close = difflib.get_close_matches(word, list(choices), n=1, cutoff=0.6)
    if close:
        return f"did you mean `{close[0]}`?"
    return fallback


def _in_units(dim: Dim) -> str:
    """``a force in N``: how messages name an expected dimension."""
    text = describe(dim)
    if text.endswith(")"):
        name, _, unit = text[:-1].partition(" (")
        return f"{name} in {unit}"
    return text


class _Checker:
    """One pass over a program collecting errors and warnings; one method per node class."""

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

    # ---- reporting ---------------------------------------------------------------------------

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

    # ---- the pass ----------------------------------------------------------------------------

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
                from .backends.worlds import world_space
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

    # ---- expressions -------------------------------------------------------------------------

    def expect(self, expr: ast.Node, want: Want, scope: dict[str, _Sym], place: str, *,
               ramp: bool = False, context_hint: Callable[[Dim], str | None] | None = None,
               runtime: bool = False) -> Optional[Value]:
        """Check ``expr`` against ``want``; return its value when it is a known constant.

        ``runtime``: the value may be decided when the program runs, so it may use a `let`
        (setpoints, feedforward, `move to` targets); elsewhere a `let` is an error."""
        if not self._allowed(expr, ramp=ramp, percent=want.percent, measure=False, place=place):
            return None
        if not runtime and self.let_lines and not self._no_lets(expr, scope, place):
            return None  # (a program without `let` skips the walk)
        dim = self.dim_of(expr, scope)
        if dim is None:
            return None
        if ramp:
            self._ramp_arguments(expr, want, scope, place)
        if dim not in want.dims or (want.percent and not _is_percent(expr, scope)):
            self._mismatch(expr, want, dim, context_hint, place)
            return None
        value = self._value(expr, scope)
        if value is not None:
            self._range(expr, want, value, place)
        return value

    def _no_lets(self, expr: ast.Node, scope, place: str) -> bool:
        """False (and an error) when ``expr`` uses a `let` where a value is needed before the run."""
        ok = True
        for node in ast.walk(expr):
            if isinstance(node, ast.Name):
                sym = scope.get(node.id)
                if sym is not None and sym.kind == "let":
                    self.error(node, f"`{node.id}` is a `let`, known only when the program runs; {place} "
                               "must be known before", "use a param here; a `let` may be used in conditions, "
                               "setpoints and `move to` targets", code="misplaced")
                    ok = False
        return ok

    def _ramp_arguments(self, expr: ast.Node, want: Want, scope, place: str) -> None:
        """A `ramp` must last a positive time (a negative one used to act as a step), and a ramp
        that is the whole value goes between values in the range of its place."""
        if isinstance(expr, ast.Call) and expr.func == "ramp" and len(expr.args) == 3:
            for end in expr.args[:2]:
                value = _quiet_value(end, scope)
                if value is not None and want.high is not None:
                    self._range(end, want, Value(value, want.dims[0]), f"an end of the ramp of {place}")
        for node in ast.walk(expr):
            if isinstance(node, ast.Call) and node.func == "ramp" and len(node.args) == 3:
                length = _quiet_value(node.args[2], scope)
                if length is not None and not length > 0:
                    self.error(node.args[2], f"the duration of `ramp` must be positive, got "
                               f"{self.source(node.args[2])}",
                               "a step needs no ramp: write the final value itself", code="range")

    def source(self, node: ast.Node) -> str:
        """The text of ``node`` as the user wrote it (printed from the tree if unknown)."""
        span = node.span
        if self.text and span.end_pos > span.start_pos:
            return " ".join(self.text[span.start_pos:span.end_pos].split())
        return expr_text(node)

    def _allowed(self, expr: ast.Node, *, ramp: bool, percent: bool, measure: bool, place: str) -> bool:
        if type(expr) is ast.Quantity and expr.unit != "%":  # the common case: a number with its unit
            return True
        ok = True
        for node in ast.walk(expr):
            if isinstance(node, ast.Measure) and not measure:
                self.error(node, f"a measurement (`{expr_text(node)}`) is only allowed in `until`",
                           f"{place} is fixed before the move starts; measurements are read in `until` conditions",
                           code="misplaced")
                ok = False
            elif isinstance(node, ast.Call) and node.func == "ramp" and not ramp:
                self.error(node, "`ramp` changes with time; it is only allowed in a setpoint or a feedforward",
                           f"{place} needs a constant value", code="misplaced")
                ok = False
            elif isinstance(node, ast.Quantity) and node.unit == "%" and not percent:
                self.error(node, "`%` is only allowed in the `speed` of a law",
                           "write a unit of the value here, or `speed = 71 %` in a law", code="unit")
                ok = False
        return ok

    def dim_of(self, expr: ast.Node, scope: dict[str, _Sym], measure=None) -> Optional[Dim]:
        """The dimension of ``expr`` (None when unknown or wrong; errors are reported)."""
        dims: dict[str, Dim] = {}
        for node in (() if type(expr) is ast.Quantity else ast.walk(expr)):  # a literal names nothing
            if isinstance(node, ast.Name):
                sym = scope.get(node.id)
                if sym is None:
                    self._unknown_name(node, scope)
                    return None
                if sym.dim is None:
                    return None
                dims[node.id] = sym.dim
        try:
            return infer(expr, dims, measure)
        except DimensionError as exc:
            msg = exc.message
            semantic = msg.startswith(("unknown function", "unknown direction")) or " takes " in msg or " space" in msg
            code = "semantic" if semantic else "unit"
            self.error(exc.node, exc.message, exc.hint, code=code)
            return None

    def _unknown_name(self, node: ast.Name, scope: dict[str, _Sym]) -> None:
        lets = self.let_lines.get(node.id)
        if lets and node.id not in scope:
            after = [line for line in lets if line > node.span.line]
            if after:
                self.error(node, f"`{node.id}` is used before its `let` at line {after[0]} is reached",
                           "a `let` is evaluated when the program reaches it; move it above this use",
                           code="let-order")
            else:
                self.error(node, f"`{node.id}` (the `let` at line {lets[-1]}) is not visible here",
                           "a `let` holds for the rest of its own block (task, `retry`, `if` or the top "
                           "level); write it in the block that uses it", code="let-order")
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

    def _value(self, expr: ast.Node, scope: dict[str, _Sym]) -> Optional[Value]:
        try:
            return _constant_value(expr, scope)
        except DimensionError as exc:
            self.error(exc.node, exc.message, exc.hint, code="range")
            return None

    def _mismatch(self, expr, want: Want, dim: Dim, context_hint, place: str) -> None:
        literal = expr.operand if isinstance(expr, ast.Neg) else expr
        if want.percent:
            if isinstance(literal, ast.Quantity) and literal.unit is None:
                sign = "-" if isinstance(expr, ast.Neg) else ""
                self.error(expr, "missing unit: expected a percentage, got a plain number",
                           f"write `{sign}{literal.text} %`", code="missing-unit")
            else:
                self.error(expr, f"expected a percentage, got {describe(dim)}",
                           "`speed` scales the designed gains, e.g. `speed = 71 %`", code="unit")
            return
        if dim == U.DIMENSIONLESS and isinstance(literal, ast.Quantity) and literal.unit is None:
            sign = "-" if isinstance(expr, ast.Neg) else ""
            self.error(expr, f"missing unit: expected {want.what}, got a plain number",
                       f"write `{sign}{literal.text} {want.unit}`", code="missing-unit")
            return
        hint = context_hint(dim) if context_hint else None
        if hint is None and not want.unit:
            hint = f"{place} is a plain number; write it without a unit"
        elif hint is None and isinstance(literal, ast.Quantity):
            sign = "-" if isinstance(expr, ast.Neg) else ""
            hint = f"write {want.what}, e.g. `{sign}{literal.text} {want.unit}`"
        self.error(expr, f"expected {want.what}, got {describe(dim)}", hint, code="unit")

    def _range(self, expr, want: Want, value: Value, place: str) -> None:
        m = value.magnitude
        shown = self.source(expr)
        if want.percent:
            if not (0 < m <= 1.0):
                self.error(expr, f"{place} must be more than 0 % and at most 100 %, got {shown}",
                           "`speed` scales the designed gains down; 100 % is the design itself", code="range")
        elif want.positive and not m > 0:
            self.error(expr, f"{place} must be positive, got {shown}", code="range")
        elif want.nonnegative and m < 0:
            self.error(expr, f"{place} cannot be negative, got {shown}", code="range")
        elif want.high is not None and not _within(m, want):
            unit = f" {want.unit}" if want.unit else ""
            if _signed(want):
                bounds = f"within ±{want.high:g}{unit}"
            else:
                bounds = f"between {0.0 if want.low is None else want.low:g} and {want.high:g}{unit}"
            self.error(expr, f"{place} must be {bounds}, got {shown}",
                       "values outside this range are not physical for a robot and make the "
                       "control design or the simulation meaningless", code="range")

    def _kwargs(self, items: tuple[ast.Kwarg, ...], table: dict[str, Want] | None, scope,
                owner: str, what: str, sizes: dict[str, int] | None = None) -> dict[str, Optional[Value]]:
        """Check ``name = value`` pairs against ``table`` (None: any name accepted); ``sizes``
        names the parameters written as tuples, ``tilt = (2 deg, -1 deg)``, and how long."""
        sizes = sizes or {}
        seen: dict[str, ast.Kwarg] = {}
        out: dict[str, Optional[Value]] = {}
        for kw in items:
            if kw.name in seen:
                self.error(kw, f"{what} `{kw.name}` is given twice (first at line {seen[kw.name].span.line})",
                           f"give each {what} once", code="duplicate")
                continue
            seen[kw.name] = kw
            if table is None and isinstance(kw.value, ast.Tuple):
                for item in kw.value.items:
                    if self._allowed(item, ramp=False, percent=False, measure=False, place=f"`{kw.name}`"):
                        self.dim_of(item, scope)
                out[kw.name] = None
                continue
            if table is None:
                if self._allowed(kw.value, ramp=False, percent=False, measure=False, place=f"`{kw.name}`"):
                    self.dim_of(kw.value, scope)
                    out[kw.name] = self._value(kw.value, scope)
                continue
            if kw.name not in table:
                self.error(kw, f"{owner} has no {what} `{kw.name}`",
                           _suggest(kw.name, table, f"its {what}s are {', '.join(table)}"),
                           code="unknown-name")
                continue
            size = sizes.get(kw.name, 1)
            if isinstance(kw.value, ast.Tuple):
                if size == 1 or len(kw.value.items) != size:
                    many = f"{size} values, `{kw.name} = ({', '.join(['…'] * size)})`" if size > 1 else "one value"
                    self.error(kw.value, f"`{kw.name}` takes {many}, got {len(kw.value.items)}",
                               f"{table[kw.name].what}" + (" for each" if size > 1 else ""), code="argument")
                    continue
                for item in kw.value.items:
                    self.expect(item, table[kw.name], scope, f"`{kw.name}`")
                out[kw.name] = None
                continue
            out[kw.name] = self.expect(kw.value, table[kw.name], scope, f"`{kw.name}`")
        return out

    # ---- statements --------------------------------------------------------------------------

    def visit_WorldStmt(self, node: ast.WorldStmt, scope) -> None:
        if node.path is None and node.name not in WORLDS:
            self.error(self._find(node, r"world\s+(\w+)"), f"unknown world `{node.name}`",
                       _suggest(node.name, WORLDS,
                                f"the built-in worlds are {', '.join(sorted(WORLDS))}; "
                                'a world of your own is a file: `world "my_world.toml"`'),
                       code="unknown-name")
            table = None
            for kw in node.params:
                for item in (kw.value.items if isinstance(kw.value, ast.Tuple) else (kw.value,)):
                    self.dim_of(item, scope)
            return
        table = WORLDS[node.name] if node.path is None else None
        if node.path is not None and node.path.lower().endswith(".toml"):
            # a world file takes what every world takes; its geometry (an arc's radius too) is
            # in the file, where the compiler reads it
            from .backends.worlds import WORLD_PARAMS
            table = {name: WORLDS["wall"][name] for name in WORLD_PARAMS["file"]}
        owner = f"world `{node.name}`" if node.path is None else "the world"
        self._kwargs(node.params, table, scope, owner, "parameter", _world_sizes(node.name))

    def visit_RobotStmt(self, node: ast.RobotStmt, scope) -> None:
        seen: dict[str, ast.Node] = {}
        for item in node.items:
            key = {ast.PositionLoop: "position_loop", ast.Compliance: "compliance"}.get(type(item))
            if isinstance(item, ast.RobotChoice):
                key = item.key
            elif key is None:
                key = f"limit {item.kind}" if isinstance(item, ast.Limit) else item.key
            if key in seen:
                self.error(item, f"`{key}` is given twice in the robot block (first at line {seen[key].span.line})",
                           "give each robot setting once", code="duplicate")
                continue
            seen[key] = item
            self.visit(item, scope)

    def visit_PositionLoop(self, node: ast.PositionLoop, scope) -> None:
        self._kwargs(node.params, {"omega": ROBOT["omega"], "zeta": ROBOT["zeta"]}, scope,
                     "`position_loop`", "parameter")

    def visit_Compliance(self, node: ast.Compliance, scope) -> None:
        if node.value is not None:
            self.expect(node.value, ROBOT["compliance"], scope, "the compliance",
                        context_hint=lambda d: "one compliance value is for all translations; "
                        "give rotations theirs with `compliance { x: … az: … rad/(N*mm) }`"
                        if d == U.COMPLIANCE_ANGULAR else None)
            return
        seen: dict[str, ast.DirValue] = {}
        for dv in node.per_direction:
            if not self._known_direction(dv, dv.direction):
                continue
            if dv.direction in seen:
                self.error(dv, f"the compliance of `{dv.direction}` is given twice (first at line {seen[dv.direction].span.line})",
                           code="duplicate")
                continue
            seen[dv.direction] = dv
            rotation = dv.direction in ROTATIONS
            want = ROBOT["compliance rotation"] if rotation else ROBOT["compliance"]
            self.expect(dv.value, want, scope, f"the compliance of `{dv.direction}`",
                        context_hint=lambda d, dv=dv, rotation=rotation: (
                            f"`{dv.direction}` is a {'rotation' if rotation else 'translation'}: "
                            f"its compliance is in {'rad/(N*mm)' if rotation else 'mm/N'}"))
        if node.centre is not None:
            self._compliance_centre(node.centre, scope)

    def _compliance_centre(self, node: ast.Tuple, scope) -> None:
        if self.space != "spatial":
            self.error(node, "a compliance `centre` is for spatial robots",
                       f"the world `{self.world}` is planar: its compliance acts at the tool tip", code="misplaced")
            return
        if len(node.items) != 3:
            self.error(node, f"`centre at` takes three lengths (x, y, z), got {len(node.items)}",
                       "write e.g. `centre at (0 mm, 0 mm, -60 mm)`: where the wrist's centre sits "
                       "relative to the tool tip, in tool axes", code="argument")
            return
        for axis, item in zip("xyz", node.items):
            self.expect(item, LENGTH, scope, f"the {axis} of the compliance centre")

    def visit_RobotChoice(self, node: ast.RobotChoice, scope) -> None:
        choices = ROBOT_CHOICES[node.key]
        where = self._find(node, rf"{node.key}\s+(\w+)")
        if self.space != "spatial":
            self.error(where, f"`{node.key}` is for spatial robots",
                       f"the world `{self.world}` is planar; the spatial worlds are "
                       + ", ".join(sorted(w for w in WORLDS if w.endswith('3d'))), code="misplaced")
        elif node.value not in choices:
            self.error(where, f"unknown {node.key} `{node.value}`",
                       _suggest(node.value, choices, f"the choices are {', '.join(choices)}"), code="unknown-name")

    def visit_Setting(self, node: ast.Setting, scope) -> None:
        place = {"rate": "the control rate", "resolution": "the position resolution",
                 "noise": "the force sensor noise", "damping": "the damping of the compliance",
                 "delay": "the computation delay"}[node.key]
        self.expect(node.value, ROBOT[node.key], scope, place)

    def visit_Limit(self, node: ast.Limit, scope) -> None:
        hint = None
        if node.kind == "force":
            hint = lambda d: "a limit on a torque is written `limit torque … N*mm`" if d == U.TORQUE else None
        elif node.kind == "torque":
            hint = lambda d: "a limit on a force is written `limit force … N`" if d == U.FORCE else None
        self.expect(node.value, ROBOT[f"limit {node.kind}"], scope, f"the {node.kind} limit", context_hint=hint)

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
        self.params[node.name] = _Sym(dim, value, node.span.line, "param")
        if value is not None:
            self.param_values[node.name] = value

    def _shadows_measurement(self, node: ast.Node, kind: str, pattern: str | None) -> None:
        name = node.name
        where = self._find(node, pattern) if pattern else node
        self.error(where, f"a {kind} cannot be named `{name}`: `{name}` is a measurement",
                   f"`{name}` always reads the measurement, so this {kind} could never be used; "
                   f"give it another name", code="duplicate")

    def visit_FrameStmt(self, node: ast.FrameStmt, scope) -> None:
        seen: dict[str, ast.Node] = {}
        for item in node.items:
            key = {ast.OriginTool: "origin", ast.OriginWorld: "origin", ast.Orientation: "orientation"}.get(type(item))
            if key is not None:
                if key in seen:
                    self.error(item, f"frame `{node.name}` has a second `{key}` (first at line {seen[key].span.line})",
                               f"a frame has one `{key}`", code="duplicate")
                    continue
                seen[key] = item
            self.visit(item, scope)

    def visit_OriginTool(self, node, scope) -> None:
        pass

    def visit_OriginWorld(self, node: ast.OriginWorld, scope) -> None:
        self.expect(node.x, LENGTH, scope, "the origin's x")
        self.expect(node.y, LENGTH, scope, "the origin's y")
        if node.z is not None:
            if self.space != "spatial":
                self.error(node.z, "a planar frame origin has two coordinates, `origin at world (x, y)`",
                           f"the world `{self.world}` is planar", code="argument")
            else:
                self.expect(node.z, LENGTH, scope, "the origin's z")
        elif self.space == "spatial":
            self.error(node, "a spatial frame origin has three coordinates, `origin at world (x, y, z)`",
                       f"the world `{self.world}` is spatial", code="argument")

    def visit_Orientation(self, node: ast.Orientation, scope) -> None:
        if isinstance(node.angle, ast.Tuple):
            if self.space != "spatial":
                self.error(node.angle, "a planar frame turns by one angle, `fixed to world 30 deg`",
                           f"the world `{self.world}` is planar", code="argument")
            elif len(node.angle.items) != 3:
                self.error(node.angle, f"`fixed to world` takes three angles (ax, ay, az), got {len(node.angle.items)}",
                           "fixed-axis rotations about world x, then y, then z, e.g. `(0 deg, 0 deg, 90 deg)`",
                           code="argument")
            else:
                for axis, item in zip(("ax", "ay", "az"), node.angle.items):
                    self.expect(item, ANGLE, scope, f"the orientation angle {axis}")
        elif node.angle is not None:
            self.expect(node.angle, ANGLE, scope, "the orientation angle")

    def visit_Constraint(self, node, scope) -> None:
        pass

    def visit_Feedforward(self, node: ast.Feedforward, scope) -> None:
        if not self._known_direction(self._find(node, r"feedforward\s+(\w+)"), node.direction):
            return
        want = setpoint_want(node.direction, "velocity")
        self.expect(node.value, want, scope, "a feedforward", ramp=True,
                    context_hint=lambda d: self._rotation_hint(node.direction, "velocity", d))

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

    # ---- control flow (DESIGN.md §9) --------------------------------------------------------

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
            self.error(node, f"`move to {node.frame}` takes {counts[0]} or {counts[1]} values in the {self.space} space "
                       f"({names}, then {angles}), got {len(node.target)}",
                       f"e.g. `move to {node.frame} ({', '.join('0 mm' for _ in range(n))}) at 20 mm/s`",
                       code="move-to")
        else:
            for k, value in enumerate(node.target):
                want = LENGTH if k < n else ANGLE
                self.expect(value, want, scope, f"the `{self.directions[k]}` of the pose", runtime=True)
        self.expect(node.speed, VELOCITY._replace(positive=True), scope, "the speed of `move to`")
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
        scope[node.name] = _Sym(dim, None, node.span.line, "let")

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

    # ---- moves -------------------------------------------------------------------------------

    def _known_direction(self, where, direction: str) -> bool:
        if direction in self.directions:
            return True
        space = ", ".join(self.directions)
        if direction in SPACES["spatial"]:
            self.error(where, f"direction `{direction}` is not in the {self.space} space",
                       f"the world `{self.world}` is {self.space}: its directions are {space}",
                       code="unknown-direction")
        else:
            self.error(where, f"unknown direction `{direction}`",
                       _suggest(direction, self.directions, f"the directions are {space}"),
                       code="unknown-direction")
        return False

    def _rotation_hint(self, direction: str, mode: str, got: Dim) -> str | None:
        rotation = direction in ROTATIONS
        if mode == "force":
            if got in (U.VELOCITY, U.ANGULAR_VELOCITY):
                return f"to control the velocity of `{direction}`, write `{direction}: velocity …`"
            if rotation and got == U.FORCE:
                return f"`{direction}` is a rotation: its force is a torque in N*mm, e.g. `0 N*mm`"
            if not rotation and got == U.TORQUE:
                return f"`{direction}` is a translation: its force is in N"
        else:
            if got in (U.FORCE, U.TORQUE):
                return f"to control the force of `{direction}`, write `{direction}: force …`"
            if rotation and got == U.VELOCITY:
                return f"`{direction}` is a rotation: its velocity is in rad/s (or deg/s)"
            if not rotation and got == U.ANGULAR_VELOCITY:
                return f"`{direction}` is a translation: its velocity is in mm/s"
        return None

    def visit_MoveStmt(self, node: ast.MoveStmt, scope) -> None:
        frame = self.frames.get(node.frame)
        if frame is None:
            self.error(self._find(node, r"\bin\s+(\w+)"), f"unknown frame `{node.frame}`",
                       _suggest(node.frame, self.frames,
                                f"the frames are {', '.join(self.frames)}" if self.frames else
                                "define it first: `frame NAME { origin at tool  orientation fixed to tool }`"),
                       code="unknown-name")
        seen: dict[str, ast.Node] = {}
        modes: dict[str, str] = {}
        tracks: list[ast.TrackDir] = []
        for item in node.items:
            if isinstance(item, (ast.VelocityDir, ast.ForceDir, ast.TrackDir)):
                if not self._known_direction(item, item.direction):
                    continue
                if item.direction in seen:
                    self.error(item, f"direction `{item.direction}` is specified twice in this move "
                               f"(first at line {seen[item.direction].span.line})",
                               "specify each direction once per move", code="duplicate-direction")
                    continue
                seen[item.direction] = item
                modes[item.direction] = {ast.VelocityDir: "velocity", ast.ForceDir: "force",
                                         ast.TrackDir: "track"}[type(item)]
                if isinstance(item, ast.TrackDir):
                    tracks.append(item)
            self.visit(item, scope)
        missing = [d for d in self.directions if d not in seen]
        if missing:
            first = missing[0]
            example = f"{first}: velocity 0 {'rad/s' if first in ROTATIONS else 'mm/s'}"
            self.error(_head(node, "move"), f"direction{'s' if len(missing) > 1 else ''} {_plural(missing)} "
                       f"{'are' if len(missing) > 1 else 'is'} missing",
                       f"every move sets each of {', '.join(self.directions)} exactly once; add e.g. `{example}`",
                       code="missing-direction")
        for track in tracks:
            self._check_tracking(track, modes, frame)
        if node.until is None:
            self.warn(_head(node, "move"), "this move has no `until`: it never ends by itself",
                      "add e.g. `until time > 10 s`; only a limit or a fault would stop it",
                      code="never-ends")
        else:
            self.visit(node.until, scope)

    def _check_tracking(self, track: ast.TrackDir, modes: dict[str, str], frame) -> None:
        if track.direction not in ROTATIONS:
            self.error(track, f"only a rotation can be a tracking direction; `{track.direction}` is a translation",
                       "tracking turns the task frame: write it on a rotation, e.g. `az: track on velocity`",
                       code="tracking")
            return
        if self.space == "spatial":
            self._check_spatial_tracking(track, modes)
            translations = [True]
        else:
            translations = [d for d, m in modes.items() if d in TRANSLATIONS and m == track.source]
        if not translations:
            example = "x: velocity 10 mm/s" if track.source == "velocity" else "y: force 10 N"
            self.error(track, f"`track on {track.source}` needs a {track.source} direction among the translations of this move",
                       f"the orientation is estimated from the measured {track.source}; add e.g. `{example}`",
                       code="tracking")
        if frame is not None:
            kinds = [i.kind for i in frame.items if isinstance(i, ast.Orientation)]
            if "tracked" not in kinds:
                self.error(track, f"frame `{frame.name}` is not tracked, so `{track.direction}` cannot track",
                           f"write `orientation tracked` in frame `{frame.name}`", code="tracking")

    def _check_spatial_tracking(self, track: ast.TrackDir, modes: dict[str, str]) -> None:
        """A spatial rotation tracks from the two translations perpendicular to its axis: one in
        velocity, one in force (DESIGN.md §8); one tracking rotation per move."""
        others = [d for d, m in modes.items() if m == "track" and d != track.direction]
        if others and SPACES["spatial"].index(others[0]) < SPACES["spatial"].index(track.direction):
            self.error(track, f"a move has one tracking rotation; `{others[0]}` already tracks",
                       "the frame turns about one axis at a time: give the others `velocity 0 rad/s`",
                       code="tracking")
            return
        a, b = PERPENDICULAR[track.direction]
        kinds = {modes.get(a), modes.get(b)}
        if kinds != {"velocity", "force"}:
            self.error(track, f"`{track.direction}` tracks from `{a}` and `{b}`, the translations perpendicular "
                       f"to its axis: one of them in velocity, the other in force (here `{a}` is "
                       f"{modes.get(a, 'missing')}, `{b}` {modes.get(b, 'missing')})",
                       f"e.g. `{a}: velocity 10 mm/s` and `{b}: force 10 N`", code="tracking")

    def visit_VelocityDir(self, node: ast.VelocityDir, scope) -> None:
        self.expect(node.value, setpoint_want(node.direction, "velocity"), scope, "a setpoint", ramp=True,
                    context_hint=lambda d: self._rotation_hint(node.direction, "velocity", d), runtime=True)

    def visit_ForceDir(self, node: ast.ForceDir, scope) -> None:
        self.expect(node.value, setpoint_want(node.direction, "force"), scope, "a setpoint", ramp=True,
                    context_hint=lambda d: self._rotation_hint(node.direction, "force", d), runtime=True)
        if node.law is not None:
            self.visit(node.law, scope)
        if node.limit is not None:  # the speed cap: a positive speed of the direction's kind
            want = setpoint_want(node.direction, "velocity")._replace(positive=True)
            self.expect(node.limit, want, scope, "the speed limit of a force direction",
                        context_hint=lambda d: (f"`limit` caps the speed of `{node.direction}`: write it in "
                                                f"{want.unit}" if d != U.DIMENSIONLESS else None))

    def visit_TrackDir(self, node: ast.TrackDir, scope) -> None:
        if node.law is not None:
            if node.law.name == "state_feedback":
                self.error(self._find(node.law, r"using\s+(\w+)"),
                           "a tracking direction uses `I` or `PI`, not `state_feedback`",
                           "write e.g. `using I(ki = 1 /s)`", code="unknown-name")
                return
            self.visit(node.law, scope)

    def visit_Law(self, node: ast.Law, scope) -> None:
        table = LAWS.get(node.name)
        if table is None:
            self.error(self._find(node, r"using\s+(\w+)"), f"unknown law `{node.name}`",
                       _suggest(node.name, LAWS, f"the laws are {', '.join(LAWS)}"), code="unknown-name")
            return
        given = self._kwargs(node.args, table, scope, f"law `{node.name}`", "gain")
        if "speed" in given and len(given) > 1:
            speed = next(a for a in node.args if a.name == "speed")
            self.error(speed, "`speed` scales the designed gains; it cannot be combined with explicit gains",
                       "give either the gains or `speed`", code="semantic")

    # ---- until -------------------------------------------------------------------------------

    def _measure_dim(self, m: ast.Measure) -> Dim:
        if m.direction is not None and m.direction not in self.directions:
            space = ", ".join(self.directions)
            if m.direction in SPACES["spatial"]:
                raise DimensionError(f"direction `{m.direction}` is not in the {self.space} space", m,
                                     f"the world `{self.world}` is {self.space}: its directions are {space}")
            raise DimensionError(f"unknown direction `{m.direction}`", m,
                                 _suggest(m.direction, self.directions, f"the directions are {space}"))
        return measure_dim(m.direction, m.quantity)

    def visit_Until(self, node: ast.Until, scope) -> None:
        if not node.lines:
            self.error(node, "an `until { … }` block needs at least one line",
                       "write e.g. `until { time > 10 s => done }`", code="outcome")
            return
        ever = []
        for line in node.lines:
            self.visit(line, scope)
            ever.append(_ever_true(line.cond, self, scope))
        if not any(ever):
            self.warn(_head(node, "until"), "this move can never end: no condition of its `until` can become true",
                      "check the comparisons; e.g. `time < 0 s` never holds", code="never-ends")
        elif node.block:
            for line, e in zip(node.lines, ever):
                if not e:
                    self.warn(line, f"this `until` line can never fire: `{self.source(line.cond)}` is never true",
                              code="never-fires")

    def visit_UntilLine(self, node: ast.UntilLine, scope) -> None:
        self.visit(node.cond, scope)
        if node.duration is not None:
            self.expect(node.duration, DURATION, scope, "a `for` duration")
        self.visit(node.outcome, scope)

    def visit_Outcome(self, node: ast.Outcome, scope) -> None:
        if node.kind == "fail" and node.message is not None and not node.message.strip():
            self.error(node, "the message of `fail` is empty",
                       'say what went wrong, e.g. `fail "lost contact"`', code="outcome")

    def visit_BoolOp(self, node: ast.BoolOp, scope) -> None:
        self.visit(node.left, scope)
        self.visit(node.right, scope)

    def visit_Not(self, node: ast.Not, scope) -> None:
        self.visit(node.operand, scope)

    def visit_Held(self, node: ast.Held, scope) -> None:
        self.visit(node.cond, scope)
        self.expect(node.duration, DURATION, scope, "a `for` duration")

    def visit_Compare(self, node: ast.Compare, scope) -> None:
        sides = []
        for side in (node.left, node.right):
            if not self._allowed(side, ramp=False, percent=False, measure=True, place="a condition"):
                return
            sides.append(self.dim_of(side, scope, self._measure_dim))
        left, right = sides
        if left is None or right is None or left == right:
            return
        for literal_side, other_side, other in ((node.left, node.right, right), (node.right, node.left, left)):
            lit = literal_side.operand if isinstance(literal_side, ast.Neg) else literal_side
            if isinstance(lit, ast.Quantity) and lit.unit is None and other != U.DIMENSIONLESS:
                unit = U.canonical_unit(other)
                self.error(literal_side, f"missing unit: expected {_in_units(other)}, got a plain number",
                           f"write `{self.source(literal_side)} {unit}`",
                           code="missing-unit")
                return
        self.error(node, f"cannot compare {describe(left)} with {describe(right)}",
                   "both sides of a comparison need the same kind of unit", code="unit")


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


def _head(node: ast.Node, keyword: str) -> tuple[int, int, int]:
    """The place of the keyword that opens ``node`` (carets under `move`, not the whole move)."""
    return (node.span.line, node.span.col, node.span.col + len(keyword))


def _signed(want: Want) -> bool:
    """A kind whose values may be negative and whose range is ±high."""
    return want.low is None and not want.positive and not want.nonnegative


def _within(m: float, want: Want) -> bool:
    if _signed(want):
        return abs(m) <= want.high
    return (want.low is None or m >= want.low) and m <= want.high


def _is_percent(expr: ast.Node, scope) -> bool:
    """Written in %, directly or through a param (or argument) whose value is a percentage."""
    for n in ast.walk(expr):
        if isinstance(n, ast.Quantity) and n.unit == "%":
            return True
        if isinstance(n, ast.Name):
            sym = scope.get(n.id)
            if sym is not None and sym.value is not None and sym.value.percent:
                return True
    return False


# ---- can an until condition ever become true? -------------------------------------------------
# Two conservative views of a condition: `ever` over-approximates "true at some time", `always`
# under-approximates "true at every time". `time` and `distance` start at 0 and take any value
# >= 0 during a move; other measurements may take any value.

_FLIP = {"<": ">", ">": "<", "<=": ">=", ">=": "<="}


def _views(cond: ast.Node, checker: _Checker, scope) -> tuple[bool, bool]:
    if isinstance(cond, ast.Held):  # held for a while: true when its condition is (from then on)
        return _views(cond.cond, checker, scope)
    if isinstance(cond, ast.Not):
        ever, always = _views(cond.operand, checker, scope)
        return (not always, not ever)
    if isinstance(cond, ast.BoolOp):
        a, b = _views(cond.left, checker, scope), _views(cond.right, checker, scope)
        if cond.op == "and":
            return (a[0] and b[0], a[1] and b[1])
        return (a[0] or b[0], a[1] or b[1])
    if isinstance(cond, ast.Compare):
        left, right, op = cond.left, cond.right, cond.op
        lv = _quiet_value(left, scope)
        rv = _quiet_value(right, scope)
        if lv is not None and rv is not None:
            truth = _compare(lv, op, rv)
            return (truth, truth)
        if isinstance(right, ast.Measure) and lv is not None:
            left, right, op, rv = right, left, _FLIP[op], lv
        if isinstance(left, ast.Measure) and left.direction is None and rv is not None:
            c = rv
            ever = {">": True, ">=": True, "<": c > 0, "<=": c >= 0}[op]
            always = {">": c < 0, ">=": c <= 0, "<": False, "<=": False}[op]
            return (ever, always)
    return (True, False)


def _constant_value(expr: ast.Node, scope) -> Optional[Value]:
    """The value of ``expr`` when it is a constant whose names are all known, else None.

    Raises :class:`DimensionError` for a constant that cannot be evaluated (division by zero).
    """
    if type(expr) is ast.Quantity:  # the common case: a literal, nothing to look up
        return evaluate(expr, {})
    if not is_constant(expr):
        return None
    values = {}
    for node in ast.walk(expr):
        if isinstance(node, ast.Name):
            sym = scope.get(node.id)
            if sym is None or sym.value is None:
                return None
            values[node.id] = sym.value
    return evaluate(expr, values)


def _quiet_value(expr: ast.Node, scope) -> Optional[float]:
    """Like :func:`_constant_value`, as a magnitude, and None instead of an error."""
    try:
        value = _constant_value(expr, scope)
    except DimensionError:
        return None
    return None if value is None else value.magnitude


def _compare(a: float, op: str, b: float) -> bool:
    return {"<": a < b, ">": a > b, "<=": a <= b, ">=": a >= b}[op]


def _ever_true(cond: ast.Node, checker: _Checker, scope) -> bool:
    return _views(cond, checker, scope)[0]
