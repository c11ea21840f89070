# ast.py - the ctl_lang syntax tree: frozen dataclasses, one per construct, each with its span
"""Syntax tree of a ctl_lang program.

Every node is a frozen dataclass. Its ``span`` records where it was written and takes no part
in equality, so two programs that differ only in layout compare equal (the formatter's round
trip relies on it). Tuples hold sequences so that nodes stay hashable.
"""

from __future__ import annotations

from dataclasses import dataclass, field, fields
from typing import NamedTuple, Optional, Union

__all__ = [
    "Span", "Node", "Expr", "Cond", "Statement",
    "Quantity", "Name", "Measure", "BinOp", "Neg", "Call",
    "Compare", "BoolOp", "Not", "Held",
    "Kwarg", "DirValue",
    "WorldStmt", "RobotStmt", "PositionLoop", "Compliance", "Setting", "Limit",
    "Tuple", "RobotChoice", "ParamStmt", "FrameStmt", "OriginTool", "OriginWorld", "Orientation", "Constraint",
    "Feedforward", "TaskStmt", "TaskParam", "RunStmt", "CallArg",
    "MoveStmt", "MoveToStmt", "VelocityDir", "ForceDir", "TrackDir", "Law",
    "Until", "UntilLine", "Outcome", "RetryStmt", "IfStmt", "LetStmt", "Program",
    "node_classes", "iter_children", "walk",
]


class Span(NamedTuple):
    """Source position: 1-based line and column of the first character, and of the end.

    A named tuple rather than a frozen dataclass like the nodes: the parser makes one for every
    node, and a tuple is made three times faster (it is as immutable and compares the same).
    """

    line: int
    col: int
    end_line: int
    end_col: int
    start_pos: int = 0  # offsets into the source text
    end_pos: int = 0

    def __str__(self) -> str:
        return f"{self.line}:{self.col}"


NOWHERE = Span(0, 0, 0, 0)


def _span() -> Span:
    return field(default=NOWHERE, compare=False, repr=False)


@dataclass(frozen=True)
class Node:
    """Base class of every syntax node."""


# ---- expressions ---------------------------------------------------------------------------

@dataclass(frozen=True)
class Quantity(Node):
    """A number literal and its unit as written (``unit`` is None for a plain number)."""

    value: float
    unit: Optional[str]
    text: str = field(default="", compare=False)  # the number exactly as written
    span: Span = _span()


@dataclass(frozen=True)
class Name(Node):
    """A reference to a param or a task argument."""

    id: str
    span: Span = _span()


@dataclass(frozen=True)
class Measure(Node):
    """A measurement in an `until` condition: ``y force``, ``x displacement``, ``time``.

    ``direction`` is None for the global measurements ``distance`` and ``time``.
    """

    direction: Optional[str]
    quantity: str  # force | velocity | position | displacement | distance | time
    span: Span = _span()


@dataclass(frozen=True)
class BinOp(Node):
    """Arithmetic ``left op right`` with op one of ``+ - * /``."""

    op: str
    left: "Expr"
    right: "Expr"
    span: Span = _span()


@dataclass(frozen=True)
class Neg(Node):
    """Unary minus."""

    operand: "Expr"
    span: Span = _span()


@dataclass(frozen=True)
class Call(Node):
    """A call of a built-in function (``min max abs sin cos ramp``)."""

    func: str
    args: tuple["Expr", ...]
    span: Span = _span()


Expr = Union[Quantity, Name, Measure, BinOp, Neg, Call]


def _optional():
    """A field that spatial programs use and planar ones leave out: dumps show it only when set
    (so the syntax tree of a planar program reads as it always has)."""
    return field(default=None, metadata={"optional": True})


@dataclass(frozen=True)
class Tuple(Node):
    """``(a, b, …)``: a world parameter of several components, the three angles of
    ``fixed to world (ax, ay, az)``, the point of ``centre at (x, y, z)``."""

    items: tuple[Expr, ...]
    span: Span = _span()


# ---- conditions ----------------------------------------------------------------------------

@dataclass(frozen=True)
class Compare(Node):
    """``left op right`` with op one of ``< > <= >=``."""

    op: str
    left: Expr
    right: Expr
    span: Span = _span()


@dataclass(frozen=True)
class BoolOp(Node):
    """``left and right`` or ``left or right``."""

    op: str  # and | or
    left: "Cond"
    right: "Cond"
    span: Span = _span()


@dataclass(frozen=True)
class Not(Node):
    """``not operand``."""

    operand: "Cond"
    span: Span = _span()


@dataclass(frozen=True)
class Held(Node):
    """``cond for duration``: ``cond`` has been true at every tick for at least ``duration``.

    Written after a comparison or a parenthesised group inside a condition
    (``y force > 4.5 N for 0.2 s or time > 10 s``). A ``for`` that ends an ``until`` line holds
    the whole line instead and is kept in :attr:`UntilLine.duration`, as it always was.
    """

    cond: "Cond"
    duration: Expr
    span: Span = _span()


Cond = Union[Compare, BoolOp, Not, Held]


# ---- shared pieces -------------------------------------------------------------------------

@dataclass(frozen=True)
class Kwarg(Node):
    """``name = value`` in a world, position loop or law argument list."""

    name: str
    value: Expr
    span: Span = _span()


@dataclass(frozen=True)
class DirValue(Node):
    """``direction: value`` in a per-direction compliance."""

    direction: str
    value: Expr
    span: Span = _span()


# ---- statements ----------------------------------------------------------------------------

@dataclass(frozen=True)
class WorldStmt(Node):
    """``world NAME { params }`` or ``world "file.toml" { params }`` (``path`` set for a file)."""

    name: Optional[str]
    path: Optional[str]
    params: tuple[Kwarg, ...]
    span: Span = _span()


@dataclass(frozen=True)
class PositionLoop(Node):
    """``position_loop omega = …, zeta = …``: the identified closed position loop h(s)."""

    params: tuple[Kwarg, ...]
    span: Span = _span()


@dataclass(frozen=True)
class Compliance(Node):
    """``compliance VALUE`` (all translations) or ``compliance { dir: value … [centre at (x, y, z)] }``
    (``centre``: where the compliant wrist's centre sits relative to the tool tip, tool axes)."""

    value: Optional[Expr]
    per_direction: tuple[DirValue, ...]
    centre: Optional[Tuple] = _optional()
    span: Span = _span()


@dataclass(frozen=True)
class Setting(Node):
    """``rate``, ``resolution`` or ``noise`` followed by its value."""

    key: str
    value: Expr
    span: Span = _span()


@dataclass(frozen=True)
class Limit(Node):
    """``limit force|torque|velocity VALUE``: a supervision limit; exceeding it stops safely."""

    kind: str
    value: Expr
    span: Span = _span()


@dataclass(frozen=True)
class RobotChoice(Node):
    """``arm NAME`` (point | ur5e) or ``servo NAME`` (computed_torque | independent)."""

    key: str
    value: str
    span: Span = _span()


RobotItem = Union[PositionLoop, Compliance, Setting, Limit, RobotChoice]


@dataclass(frozen=True)
class RobotStmt(Node):
    """``robot { … }``: properties of the robot and its sensor."""

    items: tuple[RobotItem, ...]
    span: Span = _span()


@dataclass(frozen=True)
class ParamStmt(Node):
    """``param NAME = value``."""

    name: str
    value: Expr
    span: Span = _span()


@dataclass(frozen=True)
class OriginTool(Node):
    """``origin at tool``: the task-frame origin rides on the tool tip."""

    span: Span = _span()


@dataclass(frozen=True)
class OriginWorld(Node):
    """``origin at world (x, y)`` or ``(x, y, z)``: the origin is a fixed point of the world."""

    x: Expr
    y: Expr
    z: Optional[Expr] = _optional()
    span: Span = _span()


@dataclass(frozen=True)
class Orientation(Node):
    """``orientation tracked | fixed to tool | fixed to world [angle]``."""

    kind: str  # tracked | tool | world
    angle: Optional[Expr]
    span: Span = _span()


@dataclass(frozen=True)
class Constraint(Node):
    """``constrain tool|frame orientation fixed to world``: a motion constraint (part I)."""

    subject: str  # tool | frame
    span: Span = _span()


@dataclass(frozen=True)
class Feedforward(Node):
    """``feedforward DIR value [in world]``: known workpiece motion added to a direction."""

    direction: str
    value: Expr
    in_world: bool
    span: Span = _span()


FrameItem = Union[OriginTool, OriginWorld, Orientation, Constraint, Feedforward]


@dataclass(frozen=True)
class FrameStmt(Node):
    """``frame NAME { … }``: a task frame definition."""

    name: str
    items: tuple[FrameItem, ...]
    span: Span = _span()


@dataclass(frozen=True)
class Law(Node):
    """``using NAME(gain = value, …)``: a control law with optional explicit gains."""

    name: str
    args: tuple[Kwarg, ...]
    span: Span = _span()


@dataclass(frozen=True)
class VelocityDir(Node):
    """``DIR: velocity value``: a velocity-controlled direction."""

    direction: str
    value: Expr
    span: Span = _span()


@dataclass(frozen=True)
class ForceDir(Node):
    """``DIR: force value [using LAW] [limit SPEED]``: a force (or torque) controlled direction;
    ``limit`` caps the speed the law may command (saturation with anti-windup)."""

    direction: str
    value: Expr
    law: Optional[Law]
    limit: Optional[Expr] = _optional()
    span: Span = _span()


@dataclass(frozen=True)
class TrackDir(Node):
    """``DIR: track on velocity|force [using LAW]``: a tracking direction."""

    direction: str
    source: str  # velocity | force
    law: Optional[Law]
    span: Span = _span()


@dataclass(frozen=True)
class Outcome(Node):
    """What a fired condition does: ``next``, ``done`` or ``fail "message"``."""

    kind: str  # next | done | fail
    message: Optional[str]
    span: Span = _span()


@dataclass(frozen=True)
class UntilLine(Node):
    """``condition [for duration] => outcome``."""

    cond: Cond
    duration: Optional[Expr]
    outcome: Outcome
    span: Span = _span()


@dataclass(frozen=True)
class Until(Node):
    """The termination of a move: one line, or a block of lines (``block`` True)."""

    lines: tuple[UntilLine, ...]
    block: bool
    span: Span = _span()


MoveItem = Union[VelocityDir, ForceDir, TrackDir, Feedforward, Constraint]


@dataclass(frozen=True)
class MoveStmt(Node):
    """``move compliantly in FRAME { … } [until …]``."""

    frame: str
    items: tuple[MoveItem, ...]
    until: Optional[Until]
    span: Span = _span()


@dataclass(frozen=True)
class MoveToStmt(Node):
    """``move to world (x, y[, z], angles…) | tool (dx, dy, …) at SPEED [until …]``: a free-space
    position move (``frame`` world: a pose in world coordinates; tool: relative to the tool's
    pose when the move starts, in its axes)."""

    frame: str  # world | tool
    target: tuple[Expr, ...]
    speed: Expr
    until: Optional[Until]
    span: Span = _span()


@dataclass(frozen=True)
class CallArg(Node):
    """An argument of ``run``: ``value`` or ``name = value``."""

    name: Optional[str]
    value: Expr
    span: Span = _span()


@dataclass(frozen=True)
class RunStmt(Node):
    """``run TASK [(args)]``."""

    task: str
    args: tuple[CallArg, ...]
    span: Span = _span()


@dataclass(frozen=True)
class TaskParam(Node):
    """A task parameter with an optional default."""

    name: str
    default: Optional[Expr]
    span: Span = _span()


@dataclass(frozen=True)
class TaskStmt(Node):
    """``task NAME [(params)] { moves and runs }``."""

    name: str
    params: tuple[TaskParam, ...]
    body: tuple["Statement", ...]  # moves, runs, retry, if, let
    span: Span = _span()


@dataclass(frozen=True)
class RetryStmt(Node):
    """``retry N times { … } [on fail { … }]``: a ``fail`` inside ends a try; ``on fail`` runs
    between tries; after the last try the retry fails with the last message (DESIGN.md §9).
    ``on_fail`` is None when the statement has no ``on fail`` block."""

    times: Expr
    body: tuple["Statement", ...]
    on_fail: Optional[tuple["Statement", ...]]
    span: Span = _span()


@dataclass(frozen=True)
class IfStmt(Node):
    """``if COND { … } [else { … }]``: decided once, when reached, on the latest reading.
    ``orelse`` is None without ``else``; ``else if …`` is an ``else`` holding one IfStmt."""

    cond: Cond
    body: tuple["Statement", ...]
    orelse: Optional[tuple["Statement", ...]]
    span: Span = _span()


@dataclass(frozen=True)
class LetStmt(Node):
    """``let NAME = EXPR``: evaluated once when reached (it may read measurements), then a
    constant with the expression's dimension for the rest of its block."""

    name: str
    value: Expr
    span: Span = _span()


Statement = Union[WorldStmt, RobotStmt, ParamStmt, FrameStmt, TaskStmt, RunStmt, MoveStmt, MoveToStmt,
                  RetryStmt, IfStmt, LetStmt]


@dataclass(frozen=True)
class Program(Node):
    """A whole program: its statements in source order."""

    statements: tuple[Statement, ...]
    span: Span = _span()


# ---- walking -------------------------------------------------------------------------------

def node_classes() -> list[type[Node]]:
    """Every concrete node class (used by the tests that keep passes exhaustive)."""
    return [cls for cls in Node.__subclasses__()]


_CHILD_FIELDS: dict[type, tuple[str, ...]] = {}


def _child_fields(cls: type) -> tuple[str, ...]:
    """The fields of a node class that may hold nodes (looked up once per class: passes walk
    the tree often, and ``dataclasses.fields`` is slow)."""
    names = _CHILD_FIELDS.get(cls)
    if names is None:
        names = _CHILD_FIELDS[cls] = tuple(f.name for f in fields(cls) if f.name != "span")
    return names


def iter_children(node: Node):
    """Yield the direct child nodes of ``node`` in field order."""
    for name in _child_fields(type(node)):
        value = getattr(node, name)
        if isinstance(value, Node):
            yield value
        elif isinstance(value, tuple):
            for item in value:
                if isinstance(item, Node):
                    yield item


def walk(node: Node):
    """Yield ``node`` and all its descendants, depth first, in source order."""
    yield node
    for child in iter_children(node):
        yield from walk(child)
