# moves.py - the checker's rules of moves: each direction once, setpoints, laws, tracking, until
"""The checker's rules of moves: each direction once, setpoints, laws, tracking, until."""

from __future__ import annotations

from .. import units as U
from ..expr import DimensionError
from ..space import PERPENDICULAR
from ..syntax import ast
from ..units import Dim, describe
from .rules import (ANGULAR_VELOCITY, DURATION, FORCE, LAWS, ROTATIONS, SPACES, TORQUE,
                    TRANSLATIONS, VELOCITY, _head, _in_units, _plural, _quiet_value, _suggest,
                    measure_dim, setpoint_want)


class _Moves:
    """The rules of moves, directions, laws, tracking and `until` conditions.

    A part of :class:`ctl_lang.check._Checker`, which mixes the four together.
    """

    def _file_space(self) -> str:
        """For a world file, how its space is told (``bench.mjcf`` is read as planar)."""
        world = str(self.world or "")
        if "." not in world and "/" not in world:
            return ""
        return "; a world file is spatial when it is MJCF, named `….xml`, and planar otherwise (TOML)"

    def _alias_hint(self, direction: str, quantity: str | None = None) -> str | None:
        """A hint for a component named as elsewhere: `mx`, `wx`, `rx` (the rotation `ax`) and
        `fx`, `vx` (the translation `x`); `mx force` was told "did you mean `x`?"."""
        if len(direction) != 2 or direction[1] not in "xyz":
            return None
        axis = direction[1]
        if direction[0] in "mwr" and f"a{axis}" in self.directions:
            what = {"force": "the moment about ", "velocity": "the angular velocity about ",
                    "position": "the angle about ", "displacement": "the rotation about "}.get(quantity or "")
            if what:
                unit = {"force": "N*mm", "velocity": "rad/s"}.get(quantity, "rad")
                return (f"{what}{axis} is `a{axis} {quantity}` ({unit}): the rotations are "
                        f"{', '.join(d for d in self.directions if d.startswith('a'))}")
            return f"the rotation about {axis} is `a{axis}`"
        if direction[0] in "fv" and axis in self.directions:
            return f"the translation along {axis} is `{axis}`" + (f": `{axis} {quantity}`" if quantity else "")
        return None

    def _known_direction(self, where, direction: str) -> bool:
        if direction in self.directions:
            return True
        space = ", ".join(self.directions)
        if direction in SPACES["spatial"]:
            self.error(where, f"direction `{direction}` is not in the {self.space} space",
                       f"the world `{self.world}` is {self.space}: its directions are {space}" + self._file_space(),
                       code="unknown-direction")
        else:
            self.error(where, f"unknown direction `{direction}`",
                       self._alias_hint(direction) or _suggest(direction, self.directions, f"the directions are {space}"),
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
            want = setpoint_want(node.direction, "velocity")._replace(
                positive=True, zero_why="the largest speed the force law may command, e.g. `limit 30 mm/s`")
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

    def _measure_dim(self, m: ast.Measure) -> Dim:
        if m.direction is not None and m.direction not in self.directions:
            space = ", ".join(self.directions)
            if m.direction in SPACES["spatial"]:
                raise DimensionError(f"direction `{m.direction}` is not in the {self.space} space", m,
                                     f"the world `{self.world}` is {self.space}: its directions are {space}"
                                     + self._file_space())
            raise DimensionError(f"unknown direction `{m.direction}`", m,
                                 self._alias_hint(m.direction, m.quantity)
                                 or _suggest(m.direction, self.directions, f"the directions are {space}"))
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
                              "`time` and `distance` count up from 0 at the move's start; check the comparison's "
                              "direction (`>` or `<`) and its sign", code="never-fires")

    def visit_UntilLine(self, node: ast.UntilLine, scope) -> None:
        self.visit(node.cond, scope)
        if node.duration is not None:
            self.expect(node.duration, DURATION, scope, "a `for` duration")
            self._line_for_reads_two_ways(node)
        self.visit(node.outcome, scope)

    def _line_for_reads_two_ways(self, node: ast.UntilLine) -> None:
        """`a or b for D`: the `for` that ends the line holds the whole line (as it did before
        each comparison could have its own), where DESIGN §9's rule — a `for` belongs to the
        comparison just before it — reads it as holding `b` alone. Say which it is."""
        cond = node.cond
        if not isinstance(cond, (ast.BoolOp, ast.Not)) or not self.text:
            return
        after = self.text[cond.span.end_pos:cond.span.end_pos + 200].lstrip()
        if after.startswith(")"):  # `(a or b) for D`: written as holding the group
            return
        whole, duration = self.source(cond), self.source(node.duration)
        last = cond
        while isinstance(last, (ast.BoolOp, ast.Not)):
            last = last.right if isinstance(last, ast.BoolOp) else last.operand
        self.warn(node, f"`for {duration}` holds the whole line `{whole}`, not only `{self.source(last)}`",
                  f"write `({whole}) for {duration}` to say so, or put the `for` in parentheses with the "
                  f"comparison it belongs to: `… ({self.source(last)} for {duration})`", code="for-scope")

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


def _compare(a: float, op: str, b: float) -> bool:
    return {"<": a < b, ">": a > b, "<=": a <= b, ">=": a >= b}[op]


def _ever_true(cond: ast.Node, checker: _Checker, scope) -> bool:
    return _views(cond, checker, scope)[0]
