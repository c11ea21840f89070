# lower.py - checked AST -> TaskPlan: resolve values, design laws, predict, check stability
"""Lowering: a checked program becomes a :class:`~ctl_lang.compiler.plan.TaskPlan`.

One visitor walks the tree, dispatching by node class (``visit_<Class>``). On the way it

* evaluates params (with ``-p name=value`` overrides), task arguments (``run`` arguments over
  defaults) and every constant to canonical values (:func:`ctl_lang.expr.evaluate`); setpoints that
  vary in time and ``until`` conditions stay as resolved nodes (:func:`ctl_lang.expr.resolve`);
* designs each force and tracking law (:mod:`.design`), checks its loop in discrete time
  (:mod:`.stability`) and attaches the predictions of part II (:mod:`.predict`);
* collects warnings with their source positions. Unstable designs are errors, reported all at
  once.

``TaskPlan.sequence`` holds the moves in execution order (top-level ``run`` statements expanded and
bare top-level moves, which belong to task ``main``); ``TaskPlan.tasks`` each task's moves, with the
arguments of its first top-level ``run`` (else its defaults).
"""

from __future__ import annotations

import difflib
import math
from collections import ChainMap
from dataclasses import dataclass, field
from typing import Iterable, Mapping, Optional

from .. import expr as ex
from ..errors import CtlSemanticError, CtlSyntaxError, CtlUnitError, Diagnostic
from ..syntax import ast
from ..units import (ANGLE, ANGULAR_VELOCITY, COMPLIANCE_ANGULAR, COMPLIANCE_LINEAR, DIMENSIONLESS,
                     FORCE, LENGTH, RATE, STIFFNESS_LINEAR, TIME, TORQUE, VELOCITY, Dim, describe,
                     format_quantity)
from ..space import PERPENDICULAR
from . import design, predict, spatial, stability
from .plan import (PLANAR_DIRECTIONS, SPATIAL_DIRECTIONS, DirectionPlan, FeedforwardPlan, FramePlan, IfStep,
                   LawPlan, LetStep, MoveStep, MovePlan, RetryStep, RobotPlan, RunStep, TargetPlan, TaskPlan, UntilPlan,
                   Warning_, WorldPlan, flow_moves, has_control_flow, is_rotation)

__all__ = ["lower", "compile_warnings", "Lowerer", "HANDLED_BY_PARENT", "HANDLED_BY_EXPR"]

# Node classes without a visit method of their own, and which visit method reads them.
HANDLED_BY_PARENT = {
    "Kwarg": "visit_WorldStmt, visit_PositionLoop, visit_Law",
    "DirValue": "visit_Compliance",
    "Tuple": "visit_WorldStmt, visit_Compliance, visit_Orientation",
    "TaskParam": "visit_TaskStmt (bound by _bind_args)",
    "CallArg": "visit_RunStmt (bound by _bind_args)",
    "Outcome": "visit_UntilLine",
}
# Expression nodes: evaluated or resolved as a whole by ctl_lang.expr.
HANDLED_BY_EXPR = {"Quantity", "Name", "Measure", "BinOp", "Neg", "Call"}

MAIN_TASK = "main"
ROTATION_STIFFNESS = Dim(length=1, force=1, angle=-1)  # N*mm/rad, read as 1/compliance
DEFAULT_ROTATIONAL_COMPLIANCE = 1e-4  # rad/(N*mm)
DEFAULT_TRANSLATIONAL_COMPLIANCE = 0.32  # mm/N, the paper's set-up (§5.2)


def lower(checked, overrides: dict[str, str] | None = None, task: str | None = None,
          robot_model: Mapping | None = None) -> TaskPlan:
    """Lower a checked program to its TaskPlan.

    ``overrides`` maps param (or task argument) names to ctl source text (``"20 mm/s"``), as given
    with ``ctl compile -p``; ``task`` compiles just that task, with its defaults, as the sequence.
    ``robot_model``: a backend's own robot (RobotPlan field names, canonical units: ``omega``,
    ``zeta``, ``compliance`` {dir: value}, ``rate``, ``limits``, ...) replacing the paper's
    defaults; what the program's `robot` block writes still wins (docs/backends.md).
    Raises :class:`CtlSemanticError` (all problems at once) for unstable designs and bad values.
    """
    params = getattr(checked, "params", None) or {}
    if overrides and any(name in params for name in overrides) and getattr(checked, "program", None):
        # a param's -p value goes where the param goes: check those places (ranges, a world's
        # limits, the robot's) with it, as if the program had been written with that value
        from ..check import check
        check(checked.program, checked.text, checked.path, overrides=overrides)
    return Lowerer(checked, overrides or {}, task, robot_model).run()


def compile_warnings(checked) -> list[Diagnostic]:
    """The compiler's warnings as diagnostics (what ``ctl check`` shows next to its own).

    Raises :class:`CtlSemanticError` when the program cannot be compiled (an unstable law, ...).
    """
    plan = lower(checked)
    return [Diagnostic(w.message, w.line, w.col, checked.path, w.hint, "warning") for w in plan.warnings]


#: The longest computation delay, in control periods (`robot { delay … }`, counted in ticks).
MAX_DELAY_TICKS = 20


@dataclass
class _Scope:
    """Names visible where a move is lowered, and the task it belongs to."""

    task: str
    values: dict[str, ex.Value]


@dataclass
class _FrameDef:
    """A frame statement, lowered: its plan, constraints and feedforward."""

    plan: FramePlan
    constraints: list[str] = field(default_factory=list)
    feedforward: list[FeedforwardPlan] = field(default_factory=list)


class _Abort(Exception):
    """Stop lowering: an error was recorded that leaves nothing sensible to continue with."""


class Lowerer:
    """The lowering pass over one program (visitor dispatch by node class)."""

    def __init__(self, checked, overrides: Mapping[str, str], task: Optional[str],
                 robot_model: Optional[Mapping] = None):
        self.checked = checked
        self._robot_model = dict(robot_model or {})
        self.path = getattr(checked, "path", "<input>")
        self.text = getattr(checked, "text", "")
        self.overrides = dict(overrides)
        self.only_task = task
        self.errors: list[Diagnostic] = []
        self.world = WorldPlan(name="wall")  # no `world` statement: the flat wall (DESIGN.md §6)
        self.robot = RobotPlan()
        self._robot_given: dict[str, ast.Node] = {}
        self._per_direction_compliance: dict[str, float] = {}
        self._translation_compliance: Optional[float] = None
        self._delay_seconds = 0.0  # the robot's `delay`, turned into ticks once the rate is known
        self._delay_node = None
        self.params: dict[str, ex.Value] = {}
        self._param_nodes: dict[str, ast.ParamStmt] = {}
        self.frames: dict[str, _FrameDef] = {}
        self.tasks: dict[str, ast.TaskStmt] = {}
        self.top_level: list[ast.Node] = []  # runs and bare moves, in source order
        self.global_warnings: list[Warning_] = []
        self._used_overrides: set[str] = set()
        self._stability_cache: dict = {}
        self._checker_warning_lines = {getattr(d, "line", 0) for d in getattr(checked, "warnings", [])
                                       if "never end" in d.message or "forever" in d.message}
        self.space = "planar"
        self._has_flow = False  # the program uses `retry`, `if` or `let` (TaskPlan.flow)
        self._lets: dict[str, Dim] = {}  # the `let`s visible where lowering is, and their dimensions
        self._move_warnings: list[Warning_] = []  # collected while one move is lowered
        self._steady: dict[str, float] = {}  # steady setpoint of each direction of that move

    # ---- driver -------------------------------------------------------------------------------

    def run(self) -> TaskPlan:
        program: ast.Program = self.checked.program
        try:
            self.space = getattr(self.checked, "space", None) or _space_of(program)
            self.robot.compliance = _default_compliance(self.space)
            self._apply_robot_model()
            self._parsed_overrides = self._parse_overrides()
            self.visit(program)
            sequence, tasks, flow = self._lower_tasks()
        except _Abort:
            sequence, tasks, flow = [], {}, None
        if self.errors:
            raise CtlSemanticError(_dedupe(self.errors), source=self.text or None)
        warnings = list(self.global_warnings)
        for move in [*sequence, *(m for moves in tasks.values() for m in moves)]:
            warnings.extend(move.warnings)
        return TaskPlan(robot=self.robot, world=self.world, tasks=tasks, sequence=sequence,
                        warnings=_dedupe_warnings(warnings), source=self.path, flow=flow)

    def visit(self, node: ast.Node, *args):
        method = getattr(self, f"visit_{type(node).__name__}", None)
        if method is None:
            raise TypeError(f"the lowering has no visit_{type(node).__name__}")  # a bug of ours
        return method(node, *args)

    # ---- diagnostics --------------------------------------------------------------------------

    def _error(self, node: Optional[ast.Node], message: str, hint: str | None = None, fatal: bool = False):
        span = getattr(node, "span", ast.NOWHERE) if node is not None else ast.NOWHERE
        end = span.end_col if span.end_line == span.line else None
        self.errors.append(Diagnostic(message, span.line, span.col, self.path, hint, "error", end))
        if fatal:
            raise _Abort()

    def _raise_now(self, node, message, hint=None, cls=CtlSemanticError, file=None):
        span = getattr(node, "span", ast.NOWHERE) if node is not None else ast.NOWHERE
        raise cls(Diagnostic(message, span.line, span.col, file or self.path, hint), source=self.text or None)

    @staticmethod
    def _warning(node: ast.Node, message: str, hint: str | None = None) -> Warning_:
        span = getattr(node, "span", ast.NOWHERE)
        return Warning_(span.line, span.col, message, hint)

    # ---- values -------------------------------------------------------------------------------

    def _eval(self, node: ast.Node, values: Mapping[str, ex.Value]) -> ex.Value:
        try:
            return ex.evaluate(node, values)
        except ex.DimensionError as exc:
            self._expr_error(exc, values)

    def _resolve(self, node: ast.Node, values: Mapping[str, ex.Value]) -> ast.Node:
        if self._lets and self._uses_lets(node):
            return self._resolve_around_lets(node, values)
        try:
            return ex.resolve(node, values)
        except ex.DimensionError as exc:
            self._expr_error(exc, values)

    def _uses_lets(self, node: ast.Node) -> bool:
        return any(isinstance(n, ast.Name) and n.id in self._lets for n in ast.walk(node))

    def _resolve_around_lets(self, node: ast.Node, values) -> ast.Node:
        """Resolve what does not depend on a `let`; the `let` names stay, bound when the run
        reaches them (runtime/flow.py)."""
        if isinstance(node, ast.Name) and node.id in self._lets:
            return node
        if not self._uses_lets(node):
            return self._resolve(node, values)
        if isinstance(node, ast.BinOp):
            return ast.BinOp(node.op, self._resolve_around_lets(node.left, values),
                             self._resolve_around_lets(node.right, values), node.span)
        if isinstance(node, ast.Neg):
            return ast.Neg(self._resolve_around_lets(node.operand, values), node.span)
        if isinstance(node, ast.Call):
            return ast.Call(node.func, tuple(self._resolve_around_lets(a, values) for a in node.args), node.span)
        return node

    def _expr_error(self, exc: ex.DimensionError, values):
        hint = exc.hint
        cls = CtlUnitError
        if exc.message.startswith("unknown name") and isinstance(exc.node, ast.Name):
            cls = CtlSemanticError
            close = difflib.get_close_matches(exc.node.id, list(values), n=1)
            hint = hint or (f"did you mean `{close[0]}`?" if close else None)
        elif exc.message.startswith(("division", "a measurement", "`ramp`")):
            cls = CtlSemanticError
        self._raise_now(exc.node, exc.message, hint, cls)

    def _expect(self, node: ast.Node, value: ex.Value, dims: Iterable[Dim], what: str) -> ex.Value:
        dims = tuple(dims)
        if value.dim not in dims:
            want = " or ".join(describe(d) for d in dims)
            self._raise_now(node, f"{what}: expected {want}, got {describe(value.dim)}",
                            f"write it in {_unit_of(dims[0])}", CtlUnitError)
        return value

    def _number(self, node: ast.Node, values, dims, what: str) -> float:
        return float(self._expect(node, self._eval(node, values), dims, what).magnitude)

    # ---- overrides (-p name=value) ------------------------------------------------------------

    def _parse_overrides(self) -> dict[str, tuple[ast.Node, str]]:
        from ..syntax import parse

        out = {}
        for name, text in self.overrides.items():
            where = f"<-p {name}>"
            try:
                program = parse(f"param __p = {text}", where)
            except CtlSyntaxError:
                raise CtlSemanticError(Diagnostic(
                    f"-p {name}={text}: not a value", file="<command line>",
                    hint="write a number with its unit, e.g. -p 'speed=20 mm/s'")) from None
            stmts = program.statements
            if len(stmts) != 1 or not isinstance(stmts[0], ast.ParamStmt):
                raise CtlSemanticError(Diagnostic(f"-p {name}={text}: not a single value",
                                                  file="<command line>"))
            out[name] = (stmts[0].value, text)
        return out

    def _override_value(self, name: str, current: Optional[ex.Value], values) -> Optional[ex.Value]:
        """The overridden value of ``name`` (dimension-checked against ``current``), or None."""
        if name not in self._parsed_overrides:
            return None
        node, text = self._parsed_overrides[name]
        try:
            value = ex.evaluate(node, values)
        except ex.DimensionError as exc:
            raise CtlSemanticError(Diagnostic(f"-p {name}={text}: {exc.message}", file="<command line>",
                                              hint=exc.hint)) from None
        self._used_overrides.add(name)
        if current is not None and value.dim != current.dim:
            raise CtlUnitError(Diagnostic(
                f"-p {name}={text}: `{name}` is {describe(current.dim)}, got {describe(value.dim)}",
                file="<command line>",
                hint=(f"write it as the program does, e.g. -p '{name}={self._written(name)}'" if self._written(name)
                      else f"write the value in {_unit_of(current.dim)}, "
                           f"e.g. -p '{name}={format_quantity(current.magnitude, current.dim)}'")))
        return value

    def _written(self, name: str) -> Optional[str]:
        """The value of param ``name`` as the program writes it, when it is a plain literal
        (`2 deg`, not `0.0349066 rad`), for a hint."""
        for st in self.checked.program.statements:
            if isinstance(st, ast.ParamStmt) and st.name == name:
                value = st.value.operand if isinstance(st.value, ast.Neg) else st.value
                if isinstance(value, ast.Quantity) and self.text:
                    return " ".join(self.text[st.value.span.start_pos:st.value.span.end_pos].split()) or None
        return None

    def _check_overrides_known(self, task_args: Iterable[str]) -> None:
        known = set(self.params) | set(task_args)
        for name in self._parsed_overrides:
            if name not in known:
                close = difflib.get_close_matches(name, sorted(known), n=1)
                names = [f"the params are {', '.join(sorted(self.params))}"] if self.params else []
                if task_args:
                    names.append(f"the task arguments are {', '.join(sorted(task_args))}")
                hint = f"did you mean `{close[0]}`?" if close else (
                    "; ".join(names) if names else "this program has no params or task arguments")
                raise CtlSemanticError(Diagnostic(f"-p {name}: no param or task argument named `{name}`",
                                                  file="<command line>", hint=hint))

    # ---- program and declarations ----------------------------------------------------------

    def visit_Program(self, node: ast.Program):
        for statement in node.statements:
            self.visit(statement)
        task_args = {p.name for t in self.tasks.values() for p in t.params}
        self._check_overrides_known(task_args)
        self._finish_robot()

    def visit_WorldStmt(self, node: ast.WorldStmt):
        params = {}
        for kw in node.params:  # Kwarg: handled here; a Tuple value becomes a tuple of numbers
            if isinstance(kw.value, ast.Tuple):
                params[kw.name] = tuple(float(self._eval(v, self.params).magnitude) for v in kw.value.items)
            else:
                params[kw.name] = float(self._eval(kw.value, self.params).magnitude)
        self.world = WorldPlan(name=node.name, path=node.path, params=params, space=self.space)
        if node.path is not None and not self._world_file_exists(node.path):
            self._error(node, f"no such world file: {node.path}",
                        "a relative path is read from the program's folder")
        elif node.path is not None and self.space == "spatial":
            problem = self._mjcf_problem(node.path)
            if problem:
                self._error(node, f"world file {node.path} {problem}",
                            "a spatial world file is MuJoCo's MJCF: <mujoco><worldbody>…</worldbody></mujoco>")

    def _world_file(self, path: str):
        from pathlib import Path
        where = Path(path)
        if not where.is_absolute() and self.path not in ("<input>", "<stdin>", "-"):
            where = Path(self.path).parent / where
        return where

    def _world_file_exists(self, path: str) -> bool:
        return self._world_file(path).is_file()

    def _mjcf_problem(self, path: str) -> Optional[str]:
        """What is wrong with an MJCF world file that can be told without the physics engine
        (not well-formed XML, not <mujoco>, no <worldbody>), or None."""
        import xml.etree.ElementTree as ElementTree
        try:
            root = ElementTree.parse(self._world_file(path)).getroot()
        except ElementTree.ParseError as exc:  # expat counts columns from 0; messages from 1
            line, col = exc.position
            return f"is not well-formed XML: {str(exc).split(': line ')[0]} at line {line}, column {col + 1}"
        except (OSError, ValueError) as exc:
            return f"cannot be read ({type(exc).__name__})"
        if root.tag != "mujoco":
            return f"is not MJCF: its root element is <{root.tag}>, not <mujoco>"
        from ..backends.base import BackendError
        from ..backends.mujoco_scenes import expand_includes  # plain XML, no physics engine
        where = self._world_file(path)
        try:  # the worldbody may come from an included file
            expand_includes(root, str(where.resolve().parent), path)
        except BackendError as exc:
            return "has a broken <include>: " + str(exc).split(": ", 1)[-1]
        if root.find("worldbody") is None:
            return "has no <worldbody>: the workpieces go there"
        return None

    def visit_RobotStmt(self, node: ast.RobotStmt):
        for item in node.items:
            self.visit(item)

    def visit_PositionLoop(self, node: ast.PositionLoop):
        for kw in node.params:  # Kwarg: handled here
            if kw.name == "omega":
                self.robot.omega = self._number(kw.value, self.params, (ANGULAR_VELOCITY, RATE),
                                                "`omega` of the position loop")
            elif kw.name == "zeta":
                self.robot.zeta = self._number(kw.value, self.params, (DIMENSIONLESS,), "`zeta` of the position loop")
            else:
                close = difflib.get_close_matches(kw.name, ["omega", "zeta"], n=1)
                self._error(kw, f"the position loop has no parameter `{kw.name}`",
                            f"did you mean `{close[0]}`?" if close else "it takes omega and zeta")
        if self.robot.omega <= 0 or not 0 < self.robot.zeta:
            self._error(node, "the position loop needs omega > 0 and zeta > 0", fatal=True)

    def visit_Compliance(self, node: ast.Compliance):
        if node.value is not None:
            self._translation_compliance = self._compliance_value(node.value, "x")
        for dv in node.per_direction:  # DirValue: handled here
            self._per_direction_compliance[dv.direction] = self._compliance_value(dv.value, dv.direction)
        if node.centre is not None:  # Tuple: handled here
            self.robot.compliance_centre = tuple(
                self._number(v, self.params, (LENGTH,), "the compliance centre") for v in node.centre.items)

    def visit_RobotChoice(self, node: ast.RobotChoice):
        setattr(self.robot, node.key, node.value)  # arm | servo, names checked by the checker

    def _compliance_value(self, node: ast.Node, direction: str) -> float:
        value = self._eval(node, self.params)
        rotation = is_rotation(direction)
        compliance_dim = COMPLIANCE_ANGULAR if rotation else COMPLIANCE_LINEAR
        stiffness_dim = ROTATION_STIFFNESS if rotation else STIFFNESS_LINEAR
        if value.dim == stiffness_dim and value.magnitude > 0:  # `3 N/mm` is read as 1/3 mm/N
            return 1.0 / value.magnitude
        self._expect(node, value, (compliance_dim,), f"the compliance of `{direction}`")
        if value.magnitude <= 0:
            self._error(node, f"the compliance of `{direction}` must be positive",
                        "force control needs a passive compliance (paper §3.7)", fatal=True)
        return float(value.magnitude)

    def visit_Setting(self, node: ast.Setting):
        if node.key == "rate":
            rate = self._number(node.value, self.params, (RATE,), "the control rate")
            if rate <= 0:
                self._error(node.value, "the control rate must be positive", fatal=True)
            self.robot.rate = rate
        elif node.key == "resolution":
            self.robot.resolution = self._number(node.value, self.params, (LENGTH,), "the position resolution")
        elif node.key == "noise":
            self.robot.noise = self._number(node.value, self.params, (FORCE,), "the force sensor noise")
        elif node.key == "damping":
            damping = self._number(node.value, self.params, (TIME,), "the damping of the compliance")
            if damping < 0:
                self._error(node.value, "the damping of the compliance must be >= 0 s",
                            "it is a time constant: the sensor reads k0*(delta + tau*d(delta)/dt)")
            self.robot.damping = damping
        elif node.key == "delay":
            self._delay_node = node.value
            self._delay_seconds = self._number(node.value, self.params, (TIME,), "the computation delay")
            if self._delay_seconds < 0:
                self._error(node.value, "the computation delay must be >= 0 s")

    def visit_Limit(self, node: ast.Limit):
        dims = {"force": (FORCE,), "torque": (TORQUE,), "velocity": (VELOCITY, ANGULAR_VELOCITY)}[node.kind]
        value = self._expect(node.value, self._eval(node.value, self.params), dims, f"the {node.kind} limit")
        key = "angular_velocity" if value.dim == ANGULAR_VELOCITY else node.kind
        self.robot.limits[key] = float(value.magnitude)

    def _apply_robot_model(self):
        """Start from the backend's robot model (when it gives one) instead of the defaults."""
        model = self._robot_model
        for key in ("omega", "zeta", "rate", "resolution", "noise", "dead_time"):
            if model.get(key) is not None:
                setattr(self.robot, key, type(getattr(self.robot, key))(model[key]))
        if model.get("dead_time") is None and model.get("delay") is not None:
            # a model's `delay` is its robot's own latency: modelled, never added by ctl run
            self.robot.dead_time = int(model["delay"])
        self.robot.compliance.update({d: float(c) for d, c in (model.get("compliance") or {}).items()
                                      if d in self.robot.compliance})
        self.robot.limits.update({k: float(v) for k, v in (model.get("limits") or {}).items()
                                  if v is not None})

    def _finish_robot(self):
        compliance = dict(self.robot.compliance)  # the defaults, or the backend's robot model
        if self._translation_compliance is not None:
            for d in compliance:
                if not is_rotation(d):
                    compliance[d] = self._translation_compliance
        compliance.update(self._per_direction_compliance)
        self.robot.compliance = compliance
        # a command computed within a tick reaches the joint controllers with the next setpoint:
        # a delay is counted in whole ticks, rounded up (docs/laws.md)
        self.robot.delay = math.ceil(max(0.0, self._delay_seconds) * self.robot.rate - 1e-9)
        if not 0 <= self.robot.dead_time <= MAX_DELAY_TICKS:  # from a backend's robot model
            self.global_warnings.append(Warning_(
                0, 0, f"the backend's robot model gives a dead time of {self.robot.dead_time} ticks; "
                      f"modelled as {min(max(self.robot.dead_time, 0), MAX_DELAY_TICKS)}",
                f"a dead time is 0 to {MAX_DELAY_TICKS} control periods"))
            self.robot.dead_time = min(max(self.robot.dead_time, 0), MAX_DELAY_TICKS)
        if self.robot.delay > MAX_DELAY_TICKS:
            # the stability check and the predictions model every tick of the delay (a matrix
            # of that size): `delay 1e6 s` took 24 GB before the machine killed it
            rate = self.robot.rate
            self._error(self._delay_node, f"the computation delay must be at most {MAX_DELAY_TICKS} "
                        f"control periods ({MAX_DELAY_TICKS / rate:g} s at {rate:g} Hz), got "
                        f"{self._delay_seconds:g} s", "a computation delay is a few periods at most")
            self.robot.delay = MAX_DELAY_TICKS

    def visit_ParamStmt(self, node: ast.ParamStmt):
        value = self._eval(node.value, self.params)
        override = self._override_value(node.name, value, self.params)
        self.params[node.name] = override if override is not None else value
        self._param_nodes[node.name] = node

    def visit_FrameStmt(self, node: ast.FrameStmt):
        frame = _FrameDef(FramePlan(node.name))
        for item in node.items:
            self.visit(item, frame, _Scope(MAIN_TASK, self.params))
        self.frames[node.name] = frame

    def visit_OriginTool(self, node: ast.OriginTool, frame: _FrameDef, scope: _Scope):
        frame.plan.origin, frame.plan.origin_point = "tool", None

    def visit_OriginWorld(self, node: ast.OriginWorld, frame: _FrameDef, scope: _Scope):
        x = self._number(node.x, scope.values, (LENGTH,), "the x of the frame origin")
        y = self._number(node.y, scope.values, (LENGTH,), "the y of the frame origin")
        point = (x, y)
        if node.z is not None:
            point += (self._number(node.z, scope.values, (LENGTH,), "the z of the frame origin"),)
        elif self.space == "spatial":
            point += (0.0,)
        frame.plan.origin, frame.plan.origin_point = "world", point

    def visit_Orientation(self, node: ast.Orientation, frame: _FrameDef, scope: _Scope):
        frame.plan.orientation = node.kind
        frame.plan.angle = None
        if isinstance(node.angle, ast.Tuple):  # Tuple: handled here
            frame.plan.angle = tuple(self._number(a, scope.values, (ANGLE, DIMENSIONLESS), "the orientation angle")
                                     for a in node.angle.items)
        elif node.angle is not None:
            frame.plan.angle = self._number(node.angle, scope.values, (ANGLE, DIMENSIONLESS),
                                            "the orientation angle")
            if self.space == "spatial":  # one angle in space: about z
                frame.plan.angle = (0.0, 0.0, frame.plan.angle)

    def visit_Constraint(self, node: ast.Constraint, owner, scope: _Scope):
        if node.subject not in owner.constraints:
            owner.constraints.append(node.subject)

    def visit_Feedforward(self, node: ast.Feedforward, owner, scope: _Scope):
        dims = (ANGULAR_VELOCITY,) if is_rotation(node.direction) else (VELOCITY,)
        resolved = self._resolve(node.value, scope.values)
        if ex.is_constant(resolved):
            self._expect(node.value, self._eval(resolved, {}), dims, f"the feedforward of `{node.direction}`")
        owner.feedforward.append(FeedforwardPlan(node.direction, resolved, node.in_world))

    def visit_TaskStmt(self, node: ast.TaskStmt):
        self.tasks[node.name] = node  # lowered when run (arguments are bound per run)

    def visit_RunStmt(self, node: ast.RunStmt, scope: Optional[_Scope] = None, stack: tuple = ()):
        if scope is None:  # a top-level run: expanded after all declarations are known
            self.top_level.append(node)
            return []
        task = self._task_named(node.task, node)
        values = self._bind_args(task, node, scope.values)
        return self._expand(task, values, stack)

    def visit_MoveStmt(self, node: ast.MoveStmt, scope: Optional[_Scope] = None):
        if scope is None:  # a bare top-level move: task `main`
            self.top_level.append(node)
            return None
        return self._lower_move(node, scope)

    def _top_level_flow(self, node: ast.Node) -> None:
        """A top-level `retry`, `if` or `let`: lowered in order with the runs and moves."""
        self.top_level.append(node)
        self._has_flow = True

    visit_RetryStmt = visit_IfStmt = visit_LetStmt = _top_level_flow

    def visit_MoveToStmt(self, node: ast.MoveToStmt, scope: Optional[_Scope] = None):
        if scope is None:  # at the top level: task `main`, in order
            self.top_level.append(node)
            return None
        return self._lower_move_to(node, scope)

    def _lower_move_to(self, node: ast.MoveToStmt, scope: _Scope) -> MovePlan:
        """A `move to`: every direction in velocity mode in a frame at the tool with world axes;
        the runtime's profile and pose correction drive them (runtime/moveto.py). Two ends of its
        own follow the `until` lines: on the pose (next), and not on it in time (fail)."""
        order = SPATIAL_DIRECTIONS if self.space == "spatial" else PLANAR_DIRECTIONS
        n = sum(1 for d in order if not is_rotation(d))  # translations first: x y [z]
        values = []
        for k, value in enumerate(node.target):
            dims = (LENGTH,) if k < n else (ANGLE, DIMENSIONLESS)
            resolved = self._resolve(value, scope.values)
            if not self._uses_lets(resolved):
                self._expect(value, self._eval(resolved, {}), dims, f"the `{order[k]}` of the pose")
            values.append(resolved)
        speed = self._number(node.speed, scope.values, (VELOCITY,), "the speed of `move to`")
        if not speed > 0:
            self._error(node.speed, "the speed of `move to` must be positive", fatal=True)
        frame = FramePlan("move to", origin="tool", orientation="world",
                          angle=(0.0, 0.0, 0.0) if self.space == "spatial" else 0.0)
        directions = {d: DirectionPlan(d, "velocity", 0.0, compliance=self._compliance(d),
                                       line=node.span.line, col=node.span.col) for d in order}
        move = MovePlan(task=scope.task, line=node.span.line, col=node.span.col, frame=frame,
                        directions=directions, target=TargetPlan(node.frame, tuple(values), speed))
        if self.space == "spatial":
            move.compliance_matrix = self._task_compliance(frame)
        move.until = self.visit(node.until, scope) if node.until is not None else []
        line, col = node.span.line, node.span.col
        move.until += [UntilPlan(line, col, None, None, "next", builtin="on_pose"),
                       UntilPlan(line, col, None, None, "fail", "`move to` did not reach its pose", builtin="stalled")]
        return move

    # ---- tasks and runs -------------------------------------------------------------------------

    def _task_named(self, name: str, node: ast.Node) -> ast.TaskStmt:
        if name not in self.tasks:
            close = difflib.get_close_matches(name, list(self.tasks), n=1)
            known = f"the tasks are {', '.join(sorted(self.tasks))}" if self.tasks else \
                "this program has no task: run it without --task"
            self._raise_now(node, f"no task named `{name}`",
                            f"did you mean `{close[0]}`?" if close else
                            (known if node is None else "define it with `task NAME { … }`"))
        return self.tasks[name]

    def _bind_args(self, task: ast.TaskStmt, run: Optional[ast.RunStmt], caller: Mapping[str, ex.Value],
                   required: bool = True) -> Optional[dict[str, ex.Value]]:
        """Values of the task's arguments: run arguments, else defaults; then -p overrides."""
        names = [p.name for p in task.params]
        given: dict[str, tuple[ast.Node, ex.Value]] = {}
        for i, arg in enumerate(run.args if run else ()):  # CallArg: handled here
            if arg.name is None:
                if i >= len(names):
                    self._raise_now(arg, f"`{task.name}` takes {len(names)} argument{'s' if len(names) != 1 else ''}, "
                                         f"got {len(run.args)}")
                name = names[i]
            else:
                name = arg.name
                if name not in names:
                    close = difflib.get_close_matches(name, names, n=1)
                    self._raise_now(arg, f"`{task.name}` has no argument `{name}`",
                                    f"did you mean `{close[0]}`?" if close else
                                    ("its arguments are " + ", ".join(names)) if names else "it takes no arguments")
            if name in given:
                self._raise_now(arg, f"argument `{name}` of `{task.name}` is given twice")
            given[name] = (arg, self._eval(arg.value, caller))
        # the arguments over the params, as a layer and not a copy: a copy of every param per
        # task made `ctl check` quadratic in the size of the program
        values = ChainMap({}, self.params)
        for p in task.params:  # TaskParam: handled here
            if p.name in given:
                value = given[p.name][1]
                if p.default is not None:
                    default = self._eval(p.default, values)
                    if default.dim != value.dim and not default.magnitude == 0:
                        self._raise_now(given[p.name][0], f"argument `{p.name}` of `{task.name}` is "
                                        f"{describe(default.dim)} (its default), got {describe(value.dim)}",
                                        cls=CtlUnitError)
            elif p.default is not None:
                value = self._eval(p.default, values)
            elif p.name in self._parsed_overrides and p.name not in self.params:
                value = self._override_value(p.name, None, values)
            else:
                if not required:
                    return None
                self._raise_now(run or task, f"`{task.name}` needs a value for its argument `{p.name}`",
                                f"write `run {task.name}({p.name} = …)` or give it a default"
                                + (f"; with --task, give it as `-p {p.name}=…`" if run is None else ""))
            if p.name not in self.params:
                override = self._override_value(p.name, value, values)
                value = override if override is not None else value
            values[p.name] = value
        return values

    def _expand(self, task: ast.TaskStmt, values: dict[str, ex.Value], stack: tuple = ()) -> list[MovePlan]:
        """Every move of one run of ``task``, in the order written."""
        return flow_moves(self._task_steps(task, values, stack))

    def _task_steps(self, task: ast.TaskStmt, values, stack: tuple = ()) -> list:
        if task.name in stack:
            self._raise_now(task, f"task `{task.name}` runs itself (through {' → '.join(stack + (task.name,))})")
        outer, self._lets = self._lets, {}  # a task sees its arguments and the params, no caller's `let`
        try:
            return self._steps(task.body, _Scope(task.name, values), stack + (task.name,))
        finally:
            self._lets = outer

    def _steps(self, items, scope: _Scope, stack: tuple) -> list:
        """The steps of a block (DESIGN.md §9); its `let`s end with it."""
        outer = dict(self._lets)
        try:
            return [self._step(item, scope, stack) for item in items]
        finally:
            self._lets = outer

    def _step(self, item: ast.Node, scope: _Scope, stack: tuple):
        if isinstance(item, ast.MoveStmt):
            return MoveStep(self._lower_move(item, scope))
        if isinstance(item, ast.MoveToStmt):
            return MoveStep(self._lower_move_to(item, scope))
        if isinstance(item, ast.RunStmt):
            task = self._task_named(item.task, item)
            values = self._bind_args(task, item, scope.values)
            return RunStep(task.name, item.span.line, self._task_steps(task, values, stack))
        if isinstance(item, ast.RetryStmt):
            times = self._number(item.times, scope.values, (DIMENSIONLESS,), "the number of tries")
            return RetryStep(int(times), self._steps(item.body, scope, stack),
                             self._steps(item.on_fail or (), scope, stack), item.span.line)
        if isinstance(item, ast.IfStmt):
            return IfStep(self.visit(item.cond, scope), self._steps(item.body, scope, stack),
                          self._steps(item.orelse or (), scope, stack), item.span.line)
        if isinstance(item, ast.LetStmt):
            value = self._resolve(item.value, scope.values)
            from ..check import measure_dim
            try:
                dim = ex.infer(value, self._lets, lambda m: measure_dim(m.direction, m.quantity))
            except ex.DimensionError as exc:
                self._expr_error(exc, scope.values)
            self._lets[item.name] = dim
            from ..units import canonical_unit
            return LetStep(item.name, value, canonical_unit(dim) or "", item.span.line)
        raise TypeError(f"the lowering has no step for {type(item).__name__}")  # a bug of ours

    def _lower_tasks(self) -> tuple[list[MovePlan], dict[str, list[MovePlan]]]:
        main_scope = _Scope(MAIN_TASK, self.params)
        first_run = {}
        for node in self.top_level:
            if isinstance(node, ast.RunStmt):
                first_run.setdefault(node.task, node)
        sequence: list[MovePlan] = []
        flow = None
        if self.only_task is not None:
            if self.only_task == MAIN_TASK and MAIN_TASK not in self.tasks:  # the bare moves (and flow)
                steps = self._steps([n for n in self.top_level if not isinstance(n, ast.RunStmt)
                                     or self._has_flow], main_scope, ())
            else:
                task = self._task_named(self.only_task, None)
                steps = [RunStep(task.name, task.span.line,
                                 self._task_steps(task, self._bind_args(task, None, self.params)))]
        else:
            steps = self._steps(self.top_level, main_scope, ())
        sequence = flow_moves(steps)
        if self._has_flow or has_control_flow(steps):
            flow = steps
        tasks: dict[str, list[MovePlan]] = {}
        for name, task in self.tasks.items():
            run = first_run.get(name)
            values = self._bind_args(task, run, self.params, required=False)
            if values is None:
                if name in self._run_anywhere():
                    # run by another task: its moves as they first run there (the sequence names
                    # them by task and line, so `tasks` must hold them)
                    first: dict[int, MovePlan] = {}
                    for m in sequence:
                        if m.task == name:
                            first.setdefault(m.line, m)
                    if first:
                        tasks[name] = list(first.values())
                    continue
                missing = [p.name for p in task.params if p.default is None]
                self.global_warnings.append(self._warning(
                    task, f"task `{name}` is never run and has no default for "
                          f"{', '.join(f'`{m}`' for m in missing)}: it is not compiled",
                    f"run it (`run {name}({missing[0]} = …)`) or give its arguments defaults"))
                continue
            tasks[name] = self._expand(task, values)
        bare = [m for m in self.top_level if isinstance(m, (ast.MoveStmt, ast.MoveToStmt))]
        if flow is not None or self.only_task is None:
            # the top level's own moves, in its blocks too (they may use its `let`s)
            main = [m for m in sequence if m.task == MAIN_TASK]
            if main:
                tasks[MAIN_TASK] = main
        elif bare:
            tasks[MAIN_TASK] = [self.visit(m, main_scope) for m in bare]
        return sequence, tasks, flow

    def _run_anywhere(self) -> set[str]:
        """The tasks some `run` of the program names (at top level, in a task, in a block)."""
        if self._ran is None:
            self._ran = {n.task for n in ast.walk(self.checked.program) if isinstance(n, ast.RunStmt)}
        return self._ran

    _ran: Optional[set] = None

    # ---- moves ---------------------------------------------------------------------------------

    def _lower_move(self, node: ast.MoveStmt, scope: _Scope) -> MovePlan:
        if node.frame not in self.frames:
            close = difflib.get_close_matches(node.frame, list(self.frames), n=1)
            self._raise_now(node, f"no frame named `{node.frame}`",
                            f"did you mean `{close[0]}`?" if close else "define it with `frame NAME { … }`")
        frame = self.frames[node.frame]
        self._move_warnings, self._steady = [], {}
        move = MovePlan(task=scope.task, line=node.span.line, col=node.span.col,
                        frame=_copy_frame(frame.plan), directions={},
                        constraints=(), feedforward=list(frame.feedforward))
        constraints = list(frame.constraints)
        holder = _FrameDef(move.frame, constraints, move.feedforward)
        written: dict[str, ast.Node] = {}
        self._move_compliance = None
        if self.space == "spatial":
            move.compliance_matrix = self._task_compliance(move.frame)
            self._move_compliance = {d: move.compliance_matrix[i][i] for i, d in enumerate(SPATIAL_DIRECTIONS)}
        for item in node.items:
            if isinstance(item, (ast.VelocityDir, ast.ForceDir, ast.TrackDir)):
                plan = self.visit(item, scope)
                move.directions[item.direction] = plan
                written[item.direction] = item
            else:
                self.visit(item, holder, scope)
        order = SPATIAL_DIRECTIONS if self.space == "spatial" else PLANAR_DIRECTIONS
        move.directions = {d: move.directions[d] for d in sorted(
            move.directions, key=lambda d: order.index(d) if d in order else len(order))}
        move.constraints = tuple(constraints)
        move.until = self.visit(node.until, scope) if node.until is not None else []
        self._analyse_move(node, move, written)
        if move.compliance_matrix is not None:
            self._coupling_warnings(move, written)
        self._move_compliance = None
        return move

    def _coupling_warnings(self, move: MovePlan, written: dict[str, ast.Node]) -> None:
        """A force direction coupled to a velocity direction through the compliance: the
        decoupling (C_FF) cannot remove it (compiler/spatial.py)."""
        modes = {d: p.mode for d, p in move.directions.items()}
        for v, f, rho in spatial.couplings(move.compliance_matrix, modes):
            move.warnings.append(self._warning(
                written.get(f, ast.Node()), f"`{f}` (force) is coupled to `{v}` (velocity) through the compliance "
                f"(correlation {rho:+.2f}): a change of the `{f}` force also deflects the tool along `{v}`, "
                f"which the decoupling cannot remove",
                "move the compliance centre towards the task frame's origin, or control "
                f"`{v}` in force as well"))

    def _setpoint(self, node: ast.Node, scope: _Scope, dims, what: str):
        """(value at t = 0, resolved node if time-varying, steady value) of a setpoint; a setpoint
        that uses a `let` is known only when the run reaches the move: (None, node, None)."""
        resolved = self._resolve(node, scope.values)
        if self._lets and self._uses_lets(resolved):
            try:
                dim = ex.infer(resolved, self._lets)
            except ex.DimensionError as exc:
                self._expr_error(exc, scope.values)
            self._expect(node, ex.Value(0.0, dim), dims, what)
            return None, resolved, None
        if ex.is_constant(resolved):
            value = self._expect(node, self._eval(resolved, {}), dims, what)
            return float(value.magnitude), None, float(value.magnitude)
        try:
            dim = ex.infer(resolved, {})
        except ex.DimensionError as exc:
            self._expr_error(exc, scope.values)
        self._expect(node, ex.Value(0.0, dim), dims, what)
        f = ex.compile_expr(resolved)

        def no_measure(direction, quantity):
            raise ex.DimensionError("a setpoint cannot depend on a measurement", node)
        try:
            at_start, steady = f(0.0, no_measure), f(1e9, no_measure)
        except ex.DimensionError as exc:
            self._expr_error(exc, scope.values)
        return float(at_start), resolved, float(steady)

    _move_compliance: Optional[dict[str, float]] = None

    def _task_compliance(self, frame: FramePlan) -> list[list[float]]:
        """The 6x6 compliance the task frame sees at the move's start (the tool in its start
        pose, axes = world axes): the diagonal designs each direction; the runtime recomputes
        the whole matrix every tick as the frame turns (compiler/spatial.py)."""
        rotation = None
        if frame.orientation == "world" and frame.angle is not None:
            rotation = spatial.rotation_xyz(*frame.angle)
        origin = frame.origin_point if frame.origin == "world" else None
        return spatial.task_compliance(self.robot.compliance, self.robot.compliance_centre, rotation, origin)

    def _compliance(self, direction: str) -> float:
        if self._move_compliance is not None:
            return self._move_compliance[direction]
        if direction in self.robot.compliance:
            return self.robot.compliance[direction]
        return DEFAULT_ROTATIONAL_COMPLIANCE if is_rotation(direction) else DEFAULT_TRANSLATIONAL_COMPLIANCE

    def visit_VelocityDir(self, node: ast.VelocityDir, scope: _Scope) -> DirectionPlan:
        dims = (ANGULAR_VELOCITY,) if is_rotation(node.direction) else (VELOCITY,)
        value, expr_node, steady = self._setpoint(node.value, scope, dims, f"the velocity of `{node.direction}`")
        if steady is not None:
            self._steady[node.direction] = steady
        return DirectionPlan(node.direction, "velocity", value, expr_node,
                             compliance=self._compliance(node.direction),
                             line=node.span.line, col=node.span.col)

    def visit_ForceDir(self, node: ast.ForceDir, scope: _Scope) -> DirectionPlan:
        rotation = is_rotation(node.direction)
        dims = (TORQUE,) if rotation else (FORCE,)
        value, expr_node, steady = self._setpoint(node.value, scope, dims,
                                                  f"the {'torque' if rotation else 'force'} of `{node.direction}`")
        spec = self.visit(node.law, scope, "force") if node.law is not None else None
        law = design.design_force_law(spec, self.robot.omega, self.robot.zeta)
        c = self._compliance(node.direction)
        K_vx = design.K_vx_force(law, c)
        cap = None
        if node.limit is not None:  # `limit SPEED`: the law's output saturates there
            cap = self._number(node.limit, scope.values, (ANGULAR_VELOCITY,) if rotation else (VELOCITY,),
                               f"the speed limit of `{node.direction}`")
            if not cap > 0:
                self._error(node.limit, f"the speed limit of `{node.direction}` must be positive", fatal=True)
        known = steady is not None  # not known at compile time: a setpoint that uses a `let`
        plan = DirectionPlan(node.direction, "force", value, expr_node, law=law, compliance=c, K_vx=K_vx,
                             approach_speed=predict.approach_speed(K_vx, steady, cap) if known else None,
                             speed_limit=cap, line=node.span.line, col=node.span.col)
        plan.predictions["K_vx"] = K_vx
        if known:
            self._steady[node.direction] = steady
            plan.predictions["approach_speed"] = plan.approach_speed  # eq. (15), min(K_vx·F_d, limit)
            plan.predictions["contact_loss_speed"] = predict.contact_loss_speed(K_vx, steady, cap)  # eq. (17)
        if self.robot.resolution > 0 and not rotation:
            plan.predictions["limit_cycle_bound"] = predict.limit_cycle_bound(c, self.robot.resolution)  # eq. (21)
        self._stability(plan, node.law or node, f"the force law of `{node.direction}`")
        return plan

    def visit_TrackDir(self, node: ast.TrackDir, scope: _Scope) -> DirectionPlan:
        spec = self.visit(node.law, scope, "track") if node.law is not None else None
        law = design.design_tracking_law(spec, self.robot.omega)
        K_vx = design.K_vx_tracking(law)
        plan = DirectionPlan(node.direction, "track", None, source=node.source, law=law,
                             compliance=self._compliance(node.direction), K_vx=K_vx,
                             line=node.span.line, col=node.span.col)
        plan.predictions["K_vx"] = K_vx
        self._stability(plan, node.law or node, f"the tracking law of `{node.direction}`")
        return plan

    def visit_Law(self, node: ast.Law, scope: _Scope, kind: str) -> Optional[design.LawSpec]:
        allowed = ("I", "PI", "state_feedback") if kind == "force" else ("I", "PI")
        if node.name not in allowed:
            close = difflib.get_close_matches(node.name, allowed, n=1)
            where = "a force direction" if kind == "force" else "a tracking direction"
            self._error(node, f"`{node.name}` is not a law for {where}",
                        f"did you mean `{close[0]}`?" if close else "the laws are " + ", ".join(allowed), fatal=True)
        known = design.LAW_ARGS[node.name]
        args: dict[str, float] = {}
        for kw in node.args:  # Kwarg: handled here
            if kw.name not in known:
                close = difflib.get_close_matches(kw.name, list(known), n=1)
                self._error(kw, f"`{node.name}` has no gain `{kw.name}`",
                            f"did you mean `{close[0]}`?" if close else f"its arguments are {', '.join(known)}")
                continue
            value = self._eval(kw.value, scope.values)
            kind_of = known[kw.name]
            dims = {"rate": (RATE, ANGULAR_VELOCITY) if kw.name == "omega" else (RATE,), "number": (DIMENSIONLESS,),
                    "time": (TIME,), "fraction": (DIMENSIONLESS,)}[kind_of]
            self._expect(kw.value, value, dims, f"`{kw.name}` of {node.name}")
            if value.magnitude < 0 or (kind_of == "fraction" and value.magnitude == 0):
                self._error(kw.value, f"`{kw.name}` of {node.name} must be positive")
            args[kw.name] = float(value.magnitude)
        spec = design.LawSpec(node.name, args)
        if "speed" in args and all(k in args for k in known if k not in ("speed", "omega")):
            self._move_warnings.append(self._warning(
                node, f"`speed` has no effect: every gain of this {node.name} is written", "remove `speed` or a gain"))
        return spec

    def _stability(self, plan: DirectionPlan, node: ast.Node, what: str) -> None:
        law = plan.law
        law_type, gains = stability.law_gains(law)
        # one model (docs/laws.md): the world's damper and delay are in it; a tracking loop is
        # the frame's orientation against the contact
        kind = "track" if plan.mode == "track" else "force"
        model = stability.LoopModel(self.robot.omega, self.robot.zeta, self.robot.period, self.robot.loop_delay,
                                    self.robot.damping, kind, _hold(self.robot))
        key = (law_type, gains, model)
        if key not in self._stability_cache:
            result = stability.analyse(law_type, gains, model)
            step = stability.step_metrics(law_type, gains, model) if result.stable and kind == "force" else None
            self._stability_cache[key] = (result, step)
        result, step = self._stability_cache[key]
        plan.predictions["stability"] = result.to_json()
        if step is not None:  # a force step from contact at rest, from the same model
            plan.predictions.update({k: v for k, v in step.to_json().items() if v is not None})
        rate = f"{self.robot.rate:g} Hz"
        if not result.stable:
            self._error(node, f"{what} is unstable at {rate}: {law.describe()} gives a closed-loop pole at "
                              f"|z| = {result.spectral_radius:.3f}",
                        f"the largest stable gains of this form are {result.gain_margin:.0%} of these: "
                        f"{_scaled(law, result.gain_margin).describe()}" if result.gain_margin > 0 else
                        "lower the gains or raise the rate")
        elif result.nearly_unstable and not result.gain_margin >= 1.0:
            # stable as written, yet no margin could be found above it: poles on the unit circle's
            # edge (a loop far slower or faster than the rate); a percentage would contradict itself
            self._move_warnings.append(self._warning(
                node, f"{what} is at the edge of stability at {rate}: a closed-loop pole at "
                      f"|z| = {result.spectral_radius:.6f}",
                "the position loop, the rate and the gains do not fit together; check omega and the rate"))
        elif result.nearly_unstable:
            self._move_warnings.append(self._warning(
                node, f"{what} is nearly unstable at {rate}: the gains are {1 / result.gain_margin:.0%} of the "
                      f"stability limit (limit: {_scaled(law, result.gain_margin).describe()})",
                "lower the gains (e.g. `speed = 50 %`) or raise the rate"))
        if result.stable and result.stable_with_one_more_tick is False:
            ticks = self.robot.loop_delay + 1
            self._move_warnings.append(self._warning(
                node, f"{what} becomes unstable with one more tick of computation delay "
                      f"({ticks} tick{'s' if ticks > 1 else ''} = {ticks * self.robot.period * 1000:.3g} ms at {rate}), "
                      "as a real controller may have",
                f"with that delay the largest stable gains are "
                f"{_scaled(law, result.margin_one_more_tick).describe()}; lower the gains, or declare the "
                "robot's real `delay`"))

    def visit_Until(self, node: ast.Until, scope: _Scope) -> list[UntilPlan]:
        return [self.visit(line, scope) for line in node.lines]

    def visit_UntilLine(self, node: ast.UntilLine, scope: _Scope) -> UntilPlan:
        cond = self.visit(node.cond, scope)
        duration = None
        if node.duration is not None:
            duration = self._number(node.duration, scope.values, (TIME,), "the `for` duration")
        outcome = node.outcome  # Outcome: handled here
        return UntilPlan(node.span.line, node.span.col, cond, duration, outcome.kind, outcome.message)

    def visit_Compare(self, node: ast.Compare, scope: _Scope) -> ast.Compare:
        return ast.Compare(node.op, self._resolve(node.left, scope.values),
                           self._resolve(node.right, scope.values), node.span)

    def visit_BoolOp(self, node: ast.BoolOp, scope: _Scope) -> ast.BoolOp:
        return ast.BoolOp(node.op, self.visit(node.left, scope), self.visit(node.right, scope), node.span)

    def visit_Not(self, node: ast.Not, scope: _Scope) -> ast.Not:
        return ast.Not(self.visit(node.operand, scope), node.span)

    def visit_Held(self, node: ast.Held, scope: _Scope) -> ast.Held:
        """``cond for D``: the duration becomes a constant in s for the runtime's timer."""
        seconds = self._number(node.duration, scope.values, (TIME,), "the `for` duration")
        return ast.Held(self.visit(node.cond, scope), ast.Quantity(seconds, "s", f"{seconds:g}", node.duration.span),
                        node.span)

    # ---- move analysis: warnings and move-level predictions ------------------------------------

    def _limit_words(self, kind: str, value: float, unit: str) -> str:
        """`the robot's force limit (60 N)`, or `the default force limit of 200 N (...)` when
        the program gives none and so relies on plan.DEFAULT_LIMITS."""
        if self.robot.limits.get(kind) is None:
            return f"the default {kind} limit of {value:g} {unit} (the robot block sets no `limit {kind}`)"
        named = "velocity limit" if kind == "velocity" else "limit"  # the setpoint names its kind
        return f"the robot's {named} ({value:g} {unit})"

    def _limit_hint(self, kind: str) -> str:
        if self.robot.limits.get(kind) is None:
            return f"lower the setpoint, or give the robot block a `limit {kind}` of its own"
        return "lower the setpoint or raise the limit"

    def _analyse_move(self, node: ast.MoveStmt, move: MovePlan, written: dict[str, ast.Node]) -> None:
        warnings: list[Warning_] = list(self._move_warnings)
        steady = self._steady
        limits = self.robot.supervision_limits()  # the defaults where the program gives none
        velocity_dirs = [d for d in move.directions.values() if d.mode == "velocity" and not d.rotational]
        moving = [d for d in velocity_dirs if d.setpoint or d.setpoint_expr is not None or steady.get(d.name)]
        for name, d in move.directions.items():
            source = written[name]
            vmax = limits.get("velocity")
            if d.mode == "velocity" and not d.rotational and vmax is not None:
                peak = max(abs(d.setpoint or 0.0), abs(steady.get(name, 0.0) or 0.0))
                if peak > vmax:
                    warnings.append(self._warning(
                        source.value, f"the velocity setpoint of `{name}` ({peak:g} mm/s) is above "
                                      f"{self._limit_words('velocity', vmax, 'mm/s')}: supervision "
                                      "will stop the robot", self._limit_hint("velocity")))
            if d.mode == "force":
                f_d = steady.get(name, d.setpoint or 0.0)
                peak = max(abs(f_d), abs(d.setpoint or 0.0))
                kind = "torque" if d.rotational else "force"
                limit = limits.get(kind)
                unit = "N*mm" if d.rotational else "N"
                if limit is not None and peak > limit:
                    warnings.append(self._warning(
                        source.value, f"the {kind} setpoint of `{name}` "
                                      f"({peak:g} {unit}) is above {self._limit_words(kind, limit, unit)}: "
                                      "supervision will stop the robot", self._limit_hint(kind)))
                vlimit = limits.get("angular_velocity" if d.rotational else "velocity")
                if vlimit is not None and d.approach_speed is not None and abs(d.approach_speed) > vlimit:
                    vunit = "rad/s" if d.rotational else "mm/s"
                    warnings.append(self._warning(
                        source, f"the approach speed of `{name}` (K_vx·F_d = {abs(d.approach_speed):.3g} {vunit}, "
                                f"eq. 15) is above {self._limit_words('velocity', vlimit, vunit)}",
                        (f"lower the force, or slow the law (e.g. `using {d.law.type}(speed = "
                         f"{max(1, math.floor(100 * vlimit / abs(d.approach_speed)))} %)`)") if d.law.designed else
                        f"lower the force or the integral gain (K_vx = c·ki) by "
                        f"{abs(d.approach_speed) / vlimit:.2g}x"))
                v0 = self.world.params.get("velocity")
                # the workpiece moves along y (wall, contour, a world file); wall3d's table along z
                along = "z" if self.world.name == "wall3d" and self.world.path is None else "y"
                if v0 is not None and name == along and d.K_vx:
                    # known workpiece motion fed forward (paper §3.5) leaves only the rest as error
                    v0 -= sum(_constant(f.value) for f in move.feedforward if f.direction == name)
                    d.predictions["moving_world_force_error"] = predict.moving_world_force_error(d.K_vx, v0)  # eq. (16)
                    # F_d known before the run (not a `let`); a speed cap bounds the speed it can follow
                    keep = predict.contact_loss_speed(d.K_vx, f_d, d.speed_limit) if name in steady else None
                    if keep is not None and v0 > keep:
                        capped = d.speed_limit is not None and keep < predict.contact_loss_speed(d.K_vx, f_d)
                        warnings.append(self._warning(
                            source, f"contact will be lost: the workpiece moves away at {v0:g} mm/s, faster than "
                                    + (f"the speed limit {keep:.3g} mm/s of the force law" if capped else
                                       f"K_vx·F_d = {keep:.3g} mm/s (eq. 17)"),
                            "raise the speed limit" if capped else "raise the force or the gains (K_vx)"))
            elif d.mode == "track" and d.source == "velocity" and not moving:
                warnings.append(self._warning(
                    source, f"`{name}` tracks on velocity, but every velocity direction of this move is zero: "
                            "the direction of motion, and so the tracking estimate, is undefined",
                    "give a velocity direction a nonzero setpoint, or `track on force`"))
            elif (d.mode == "track" and d.source == "velocity"
                  and not any(v.name in PERPENDICULAR.get(name, ()) for v in moving)):
                # six directions: it tracks from the translations perpendicular to its axis only;
                # a motion along its axis gives it no direction (`ax` with `x` moving, `y` at 0)
                tangent = next((v.name for v in velocity_dirs if v.name in PERPENDICULAR.get(name, ())), None)
                warnings.append(self._warning(
                    source, f"`{name}` tracks on velocity from `{tangent}`, the velocity direction perpendicular "
                            f"to its axis, but `{tangent}` is zero: the moving directions lie along the axis, so "
                            "the tracking estimate is undefined",
                    f"give `{tangent}` a nonzero setpoint, track about another axis, or `track on force`"))
        self._contour_prediction(move, written, warnings)
        if node.until is None and node.span.line not in self._checker_warning_lines:
            warnings.append(self._warning(node, "this move has no `until`: it never ends",
                                          "add an end condition, e.g. `until time > 10 s`"))
        move.warnings = _dedupe_warnings(warnings)

    def _contour_arcs(self):
        """(pieces to model, arc radius for eq. 25, stylus radius), or None: no arcs known.

        The built-in contour: its edge (``radius`` parameter, 80 mm by default); a planar world
        file: each arc it has, entered from a straight, turning towards and away from the
        material (which side the material lies on the file does not say).
        """
        if self.world.path is None:
            radius = predict.ARC_RADIUS.get(self.world.name or "")
            if radius is None:
                return None
            radius = self.world.params.get("radius", radius)
            if not radius > predict.STYLUS_RADIUS:
                return None
            return predict.contour_world_pieces(radius), radius, predict.STYLUS_RADIUS
        if not self.world.path.lower().endswith(".toml") or not self._world_file_exists(self.world.path):
            return None
        from pathlib import Path
        from ..errors import CtlError
        where = Path(self.world.path)
        if not where.is_absolute() and self.path not in ("<input>", "<stdin>", "-"):
            where = Path(self.path).parent / where
        try:
            arcs, stylus = predict.world_file_arcs(str(where))
        except (CtlError, OSError, ValueError):  # a broken file: `ctl run` says what is wrong
            return None
        if not arcs:
            return None
        pieces = []
        for r, sweep in sorted(set(arcs)):
            for convex in (True, False):
                if convex or r > stylus:
                    pieces += [predict.ContourPiece("arc", r * sweep, r, convex), predict.ContourPiece("line", 100.0)]
        return pieces, min(r for r, _ in arcs), stylus

    def _contour_model(self, f: DirectionPlan, tr: DirectionPlan, speed: float, force: float, arcs):
        """The tick-by-tick contour model of this move: its pieces' errors (cached: ``ctl check``
        runs it too)."""
        return self._contour_run(f, tr, speed, force, arcs)[0]

    def _contour_readings(self, f: DirectionPlan, tr: DirectionPlan, speed: float, force: float, arcs):
        """The force the model's sensor reads at each tick past the lead-in (the same run)."""
        return self._contour_run(f, tr, speed, force, arcs)[1]

    def _contour_run(self, f: DirectionPlan, tr: DirectionPlan, speed: float, force: float, arcs):
        """(pieces' errors, readings) of one run of the contour model, cached by its inputs."""
        pieces, _, stylus = arcs
        r = self.robot
        model = predict.ContourModel(stability.law_gains(f.law), f.compliance, stability.law_gains(tr.law),
                                     r.omega, r.zeta, r.period, r.loop_delay, r.damping, stylus, _hold(r))
        key = ("contour", tuple(pieces), speed, force, model)
        if key not in self._stability_cache:
            readings: list[float] = []
            errors = predict.contour_errors(pieces, speed, force, model, readings=readings)
            self._stability_cache[key] = (errors, readings)
        return self._stability_cache[key]

    def _force_lines_that_fire(self, move: MovePlan, f: DirectionPlan, readings: list[float], f_d: float):
        """(until line, threshold N, least force N, time below s) for each `until` line that
        waits for the force of ``f`` to fall below a constant which the modelled force stays
        below for longer than the line's (or the comparison's) `for`."""
        out = []
        if not readings:
            return out
        T = self.robot.period
        least = min(readings)
        for u in move.until:
            for threshold, held in _force_comparisons(u.cond, f.name):
                hold = max(held or 0.0, u.duration or 0.0)
                if not least < threshold < f_d:
                    continue
                run = longest = 0
                for value in readings:
                    run = run + 1 if value < threshold else 0
                    longest = max(longest, run)
                if longest * T > hold:
                    out.append((u, threshold, least, longest * T))
        return out

    def _contour_kept_speed(self, f: DirectionPlan, tr: DirectionPlan, speed: float, force: float, arcs) -> float:
        """The largest speed (within 3 % of ``speed``) at which the contour model keeps contact.

        Only asked when contact is lost at ``speed``: a bisection of a few model runs."""
        lo, hi = 0.0, speed
        while hi - lo > 0.03 * speed:
            mid = 0.5 * (lo + hi)
            if min(p.min_force for p in self._contour_model(f, tr, mid, force, arcs)) <= 0.0:
                hi = mid
            else:
                lo = mid
        return lo

    def _contour_prediction(self, move: MovePlan, written, warnings: list[Warning_]) -> None:
        arcs = self._contour_arcs()
        if arcs is None:
            return
        radius = arcs[1]
        track = [d for d in move.directions.values() if d.mode == "track" and d.K_vx]
        if not track:
            return
        # the tangent and the normal: the translations perpendicular to the tracking axis
        plane = set(PERPENDICULAR[track[0].name])  # the checker admits only rotations here
        velocity = [d for d in move.directions.values() if d.mode == "velocity" and d.name in plane]
        force = [d for d in move.directions.values() if d.mode == "force" and d.name in plane and d.K_vx]
        if not (velocity and force):
            return
        speed = max(abs(self._steady.get(d.name, d.setpoint or 0.0)) for d in velocity)
        if speed == 0:
            return
        f, tr = force[0], track[0]
        f_d = self._steady.get(f.name, f.setpoint or 0.0)
        error = predict.arc_force_error(speed, radius, f.K_vx, tr.K_vx)  # eq. (25)
        loss = predict.arc_contact_loss_speed(f_d, radius, f.K_vx, tr.K_vx)
        arc = {"radius": radius, "tangential_speed": speed, "force_direction": f.name,
               "tracking_direction": tr.name, "arc_force_error": error, "arc_contact_loss_speed": loss}
        move.predictions["contour"] = arc
        f.predictions["arc_force_error"] = error
        f.predictions["arc_force_error_with_lag"] = predict.arc_force_error_with_lag(
            speed, radius, f.K_vx, tr.K_vx, self.robot.omega, self.robot.zeta)
        modelled = None
        # the planar worlds and the ideal spatial robot (the same loop in the plane of the edge);
        # an arm's joint servos are h(s) too and its setpoint is held as the ideal robot's, so
        # the model holds for it (measured on the UR5e within 0.001 N of `arm point`), though
        # its own dynamics are not in it
        if (f.name == "y" and tr.name == "az"
                and f.law is not None
                and tr.law is not None and f_d):
            modelled = self._contour_model(f, tr, speed, abs(f_d), arcs)
        if modelled:
            # the world's own loop, tick by tick: lag, stylus radius, large angles, transients
            pieces = [{"kind": p.kind, "radius": p.radius if p.kind == "arc" else None,
                       "convex": p.convex if p.kind == "arc" else None, "force_error": round(p.mean, 4),
                       "peak_force_error": round(p.peak, 4), "least_force": round(p.min_force, 4)}
                      for p in modelled]
            on_arcs = [p for p in modelled if p.kind == "arc"]
            convex = [p.mean for p in on_arcs if p.convex]
            concave = [p.mean for p in on_arcs if not p.convex]
            peak = max(p.peak for p in modelled)
            lost = min(p.min_force for p in modelled) <= 0.0
            if self.space == "spatial" and self.robot.arm != "point":
                arc["modelled_as"] = "arm point"  # the ideal robot's loop stands for the arm's
            arc.update(pieces=pieces, force_error_convex=round(max(convex), 4) if convex else None,
                       force_error_concave=round(min(concave), 4) if concave else None,
                       peak_force_error=round(peak, 4), contact_lost=lost, stylus_radius=arcs[2])
            f.predictions["arc_force_error_model"] = arc["force_error_convex"]
            f.predictions["arc_peak_force_error"] = arc["peak_force_error"]
            if lost:
                kept = self._contour_kept_speed(f, tr, speed, abs(f_d), arcs)
                arc["contact_kept_below"] = round(kept, 3)
                warnings.append(self._warning(
                    written[f.name], f"contact will be lost on the arcs: modelled tick by tick, the force error "
                                     f"reaches the setpoint {abs(f_d):g} N (r = {radius:g} mm at {speed:g} mm/s; "
                                     f"eq. 25 alone says {error:.3g} N)",
                    f"go slower than {kept:.3g} mm/s (the model keeps contact there), or raise the force or "
                    "the gains (the tracking gain most)"))
            if not lost and f_d > 0:
                # an `until` line waiting for the force to drop (a lost-contact guard) that the
                # arcs themselves will trip: the program would fail where contact is kept
                readings = self._contour_readings(f, tr, speed, abs(f_d), arcs)
                for u, threshold, least, below in self._force_lines_that_fire(move, f, readings, f_d):
                    warnings.append(Warning_(
                        u.line, u.col,
                        f"`{u.text}` will fire on the arcs: modelled tick by tick, `{f.name} force` falls to "
                        f"{least:.3g} N, below {threshold:g} N for {below:.3g} s (r = {radius:g} mm at {speed:g} mm/s)",
                        "go slower, raise the force or the gains, or lower the threshold"))
        elif error >= abs(f_d):
            warnings.append(self._warning(
                written[f.name], f"contact will be lost on the arcs: the force error v²/(r·K_f·K_tr) = {error:.3g} N "
                                 f"(eq. 25, r = {radius:g} mm) is at least the setpoint {abs(f_d):g} N",
                f"go slower than {loss:.3g} mm/s, or raise the force or the gains"))


# ---- helpers -------------------------------------------------------------------------------------

def _force_comparisons(cond, direction: str, held: float | None = None):
    """(threshold, for) of each ``DIRECTION force < constant`` (or ``constant > DIRECTION
    force``) in a resolved condition, under `and`/`or` (not under `not`), with the duration of a
    per-condition ``for`` around it."""
    if isinstance(cond, ast.BoolOp):
        yield from _force_comparisons(cond.left, direction, held)
        yield from _force_comparisons(cond.right, direction, held)
    elif isinstance(cond, ast.Held):
        duration = cond.duration.value if isinstance(cond.duration, ast.Quantity) else None
        if duration is not None:
            yield from _force_comparisons(cond.cond, direction, duration)
    elif isinstance(cond, ast.Compare):
        sides = {"<": (cond.left, cond.right), "<=": (cond.left, cond.right),
                 ">": (cond.right, cond.left), ">=": (cond.right, cond.left)}[cond.op]
        measure, value = sides
        if (isinstance(measure, ast.Measure) and measure.direction == direction and measure.quantity == "force"
                and isinstance(value, ast.Quantity) and ex.is_constant(value) and value.unit == "N"):
            yield float(value.value), held


def _space_of(program: ast.Program) -> str:
    for node in ast.walk(program):
        if isinstance(node, (ast.VelocityDir, ast.ForceDir, ast.TrackDir)) and node.direction in ("z", "ax", "ay"):
            return "spatial"
    return "planar"


def _default_compliance(space: str) -> dict[str, float]:
    names = SPATIAL_DIRECTIONS if space == "spatial" else PLANAR_DIRECTIONS
    return {d: DEFAULT_ROTATIONAL_COMPLIANCE if is_rotation(d) else DEFAULT_TRANSLATIONAL_COMPLIANCE for d in names}


def _hold(robot: RobotPlan) -> str:
    """How the world's joint servos take the setpoint: held (``step``), or interpolated over the
    period (``ramp``) when they work in encoder counts (a position resolution; docs/laws.md)."""
    return "ramp" if robot.resolution > 0 else "step"


def _constant(node: ast.Node) -> float:
    """The steady value of a resolved node: a constant's value, a `ramp`'s final one (as for a
    setpoint, the value long after the start); 0 for one known only at run time (a `let`)."""
    if isinstance(node, ast.Quantity) and ex.is_constant(node):
        return float(node.value)

    def no_measure(direction, quantity):
        raise ex.DimensionError("a feedforward cannot depend on a measurement", node)
    try:
        value = float(ex.compile_expr(node)(1e9, no_measure))
    except Exception:  # a `let`, or no value: nothing known before the run
        return 0.0
    return value if math.isfinite(value) else 0.0


def _copy_frame(frame: FramePlan) -> FramePlan:
    return FramePlan(frame.name, frame.origin, frame.origin_point, frame.orientation, frame.angle)


def _unit_of(dim: Dim) -> str:
    from ..units import canonical_unit
    return canonical_unit(dim) or "a plain number"


def _scaled(law: LawPlan, factor: float) -> LawPlan:
    return LawPlan(law.type, kp=law.kp * factor, ki=law.ki * factor, speed=law.speed, designed=law.designed,
                   gains=tuple(g * factor for g in law.gains), poles=law.poles)


def _dedupe(items):
    """Warnings or diagnostics without repeats (same place, same message), in order."""
    seen, out = set(), []
    for item in items:
        key = (item.line, item.col, item.message)
        if key not in seen:
            seen.add(key)
            out.append(item)
    return out


def _dedupe_warnings(warnings: Iterable[Warning_]) -> list[Warning_]:
    return sorted(_dedupe(warnings), key=lambda w: (w.line, w.col))

