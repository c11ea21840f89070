# dimensions.py - the checker's rules of values: dimensions, units, ranges; the world, robot and frames
"""The checker's rules of values: dimensions, units, ranges; the world, robot and frames."""

from __future__ import annotations

from typing import Callable, Optional

from .. import units as U
from ..expr import DimensionError, Value, infer
from ..space import SPATIAL
from ..syntax import ast
from ..syntax.printer import expr_text
from ..units import Dim, describe
from .rules import (ANGLE, FORCE, LENGTH, ROBOT, ROBOT_CHOICES, ROTATIONS, TORQUE, WORLDS, Want,
                    _Sym, _constant_value, _is_percent, _quiet_value, _signed, _suggest, _within,
                    _world_sizes, setpoint_want)


_ROTATION_STIFFNESS = Dim(length=1, force=1, angle=-1)  # N*mm/rad, read as 1/compliance (compiler/lower.py)


def _unit_factor(unit: str) -> float:
    """How many canonical units one ``unit`` is (``deg``: 0.01745 rad); 1 for a plain number."""
    if not unit or unit == "%":
        return 1.0
    try:
        return U.unit_info(unit).factor or 1.0
    except Exception:  # a unit the registry cannot read: show the canonical number
        return 1.0


class _Dimensions:
    """The rules of values (dimensions, units, ranges) and of the world, robot and frames.

    A part of :class:`ctl_lang.check._Checker`, which mixes the four together.
    """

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
        given = [f"{n.id} = {self.overrides[n.id]}" for n in ast.walk(expr)
                 if isinstance(n, ast.Name) and n.id in getattr(self, "overrides", {})]
        if given:  # the value came from the command line (-p, --vary)
            shown += f" ({', '.join(dict.fromkeys(given))} from the command line)"
        if want.percent:
            if not (0 < m <= 1.0):
                self.error(expr, f"{place} must be more than 0 % and at most 100 %, got {shown}",
                           "`speed` scales the designed gains down; 100 % is the design itself", code="range")
        elif want.positive and not m > 0:
            self.error(expr, f"{place} must be positive, got {shown}", want.zero_why, code="range")
        elif want.nonnegative and m < 0:
            self.error(expr, f"{place} cannot be negative, got {shown}", want.zero_why, code="range")
        elif want.high is not None and not _within(m, want):
            unit = f" {want.unit}" if want.unit else ""
            scale = _unit_factor(want.unit)  # the bounds are canonical (rad); shown in the hint's unit (deg)
            high, low = want.high / scale, (0.0 if want.low is None else want.low / scale)
            if _signed(want):
                bounds = f"within ±{high:g}{unit}"
            else:
                bounds = f"between {low:g} and {high:g}{unit}"
            self.error(expr, f"{place} must be {bounds}, got {shown}",
                       want.why or "values outside this range are not physical for a robot and make the "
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
        if node.path is not None and node.path.lower().endswith(".xml"):
            # an MJCF world takes none (the backend refuses them): said here, at the parameter
            for kw in node.params:
                self.error(kw, f"an MJCF world takes no parameters, got `{kw.name}`",
                           "its workpieces, their poses and their friction are in the file itself",
                           code="unknown-name")
                for item in (kw.value.items if isinstance(kw.value, ast.Tuple) else (kw.value,)):
                    self.dim_of(item, scope)
            return
        if node.path is not None and node.path.lower().endswith(".toml"):
            # a world file takes what every world takes; its geometry (an arc's radius too) is
            # in the file, where the compiler reads it
            from ..backends.worlds import WORLD_PARAMS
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
        servo, arm = seen.get("servo"), seen.get("arm")
        if (self.space == "spatial" and servo is not None and servo.value in ROBOT_CHOICES["servo"]
                and (arm is None or arm.value == "point")):
            self.warn(self._find(servo, r"servo\s+(\w+)"),
                      f"`servo {servo.value}` has no effect: the robot is `arm point`, the ideal robot, which has no joints",
                      "a servo is a joint-space arm's: write `arm ur5e` to run on one", code="ignored")

    def visit_PositionLoop(self, node: ast.PositionLoop, scope) -> None:
        self._kwargs(node.params, {"omega": ROBOT["omega"], "zeta": ROBOT["zeta"]}, scope,
                     "`position_loop`", "parameter")

    def _compliance(self, expr: ast.Node, rotation: bool, scope, place: str, context_hint) -> None:
        """A compliance (mm/N, rad/(N*mm)) or, as the compiler also reads it, its stiffness
        (`3 N/mm`, N*mm/rad): a stiffness is checked as the compliance it stands for."""
        want = ROBOT["compliance rotation"] if rotation else ROBOT["compliance"]
        stiffness = _ROTATION_STIFFNESS if rotation else U.STIFFNESS_LINEAR
        compliance = want.dims[0]
        as_stiffness = want._replace(dims=(compliance, stiffness), low=None, high=None, positive=False)
        value = self.expect(expr, as_stiffness, scope, place, context_hint=context_hint)
        if value is None:
            return
        if value.dim == stiffness:
            if not value.magnitude > 0:
                self.error(expr, f"{place} must be positive, got {self.source(expr)}",
                           "a stiffness is the inverse of the compliance: force control needs a finite, "
                           "positive one", code="range")
                return
            value = Value(1.0 / value.magnitude, compliance)
            want = want._replace(why=f"a stiffness of {self.source(expr)} is a compliance of "
                                 f"{value.magnitude:g} {want.unit}")
        self._range(expr, want, value, place)

    def visit_Compliance(self, node: ast.Compliance, scope) -> None:
        if node.value is not None:
            self._compliance(node.value, False, scope, "the compliance",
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
            self._compliance(dv.value, rotation, scope, f"the compliance of `{dv.direction}`",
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
                for axis, item in zip(SPATIAL.rotations, node.angle.items):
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

