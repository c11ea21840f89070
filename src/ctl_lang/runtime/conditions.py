# conditions.py - `until` trees compiled to closures over the tick's measurement slots, with `for` timers
"""Termination conditions of a move.

The executor keeps the measurements of the current tick in one flat list ``S`` (the *slots*
below) and overwrites it every tick; a condition compiles to a closure with no arguments that
reads the slots it needs, so evaluating ``y force > 8 N`` costs one list read and one compare.

Measurements (DESIGN.md §2), all in canonical units:

=====================  ======================================================================
``time``               s since the move began
``distance``           path length of the task-frame origin since the move began
``<dir> force``        measured wrench in the task frame (about its origin): fx, fy, mz
``<dir> velocity``     measured tool twist, taken at the task-frame origin, in task-frame axes
``<dir> position``     tool pose in world coordinates: x, y (mm), az (rad)
``<dir> displacement`` tool motion since the move began along the task-frame axes (increments
                       projected on the axes of each tick, so a turning frame accumulates the
                       path along its own x); ``az``: tool rotation since the move began
=====================  ======================================================================

A line with ``for D`` fires when its condition has been true at every tick for at least ``D``
(from the first tick it was seen true). A ``for`` inside a condition (``a for 0.2 s or b``)
is a timer of its own on the comparison or group before it, updated at every tick (the
other side of its ``and``/``or`` is not allowed to short-circuit it). The first line in
source order that fires wins.
Comparisons of ``time`` with a constant treat times within 1 ns as equal, so that the float
noise of ``t − t_start`` does not move ``time >= 1 s`` to the next tick.
"""

from __future__ import annotations

from typing import Callable, Sequence

from ..expr import compile_expr, is_constant
from ..space import PLANAR, Space
from ..syntax import ast

__all__ = ["SLOT_TIME", "SLOT_DISTANCE", "SLOT_FORCE", "SLOT_VELOCITY", "SLOT_POSITION",
           "SLOT_DISPLACEMENT", "SLOT_THETA", "N_SLOTS", "slot_of", "compile_cond", "UntilSet"]

SLOT_TIME, SLOT_DISTANCE = 0, 1
# the planar slots (space.py numbers them for any space)
SLOT_FORCE = {d: PLANAR.slot(d, "force") for d in PLANAR.directions}
SLOT_VELOCITY = {d: PLANAR.slot(d, "velocity") for d in PLANAR.directions}
SLOT_POSITION = {d: PLANAR.slot(d, "position") for d in PLANAR.directions}
SLOT_DISPLACEMENT = {d: PLANAR.slot(d, "displacement") for d in PLANAR.directions}
SLOT_THETA = PLANAR.slot_theta  # the tracking estimate of this tick (for the trace)
N_SLOTS = PLANAR.n_slots


def slot_of(direction: str | None, quantity: str, space: Space = PLANAR) -> int:
    """The slot index of a measurement in ``space`` (the planar tables above are its special
    case); ValueError for one the space does not know."""
    return space.slot(direction, quantity)


Thunk = Callable[[], float]


def _operand(node: ast.Node, S: list, space: Space) -> tuple[str, object]:
    """('const', value) | ('slot', index) | ('fn', closure) for one side of a comparison."""
    if is_constant(node):
        return "const", float(compile_expr(node)(0.0, None))
    if isinstance(node, ast.Measure):
        return "slot", slot_of(node.direction, node.quantity, space)
    f = compile_expr(node)

    def measure(direction, quantity, _S=S):
        return _S[slot_of(direction, quantity, space)]

    return "fn", (lambda: f(S[SLOT_TIME], measure))


_TIME_EPS = 1e-9

_OPS = {
    "<": lambda a, b: a < b, ">": lambda a, b: a > b,
    "<=": lambda a, b: a <= b, ">=": lambda a, b: a >= b,
}


def _compare(op: str, left, right, S: list) -> Thunk:
    (lk, lv), (rk, rv) = left, right
    # the common shapes get a closure with the operation written out (no extra call per tick)
    if lk == "slot" and rk == "const":
        i, c = lv, rv
        if i == SLOT_TIME:  # times within 1 ns are equal: `time >= 1 s` fires on the 1 s tick
            c = c + _TIME_EPS if op in (">", "<=") else c - _TIME_EPS
        if op == ">":
            return lambda: S[i] > c
        if op == "<":
            return lambda: S[i] < c
        if op == ">=":
            return lambda: S[i] >= c
        return lambda: S[i] <= c
    if lk == "const" and rk == "slot":
        mirrored = {"<": ">", ">": "<", "<=": ">=", ">=": "<="}[op]
        return _compare(mirrored, right, left, S)
    get = {"const": lambda v: (lambda: v), "slot": lambda i: (lambda: S[i]), "fn": lambda f: f}
    a, b, fn = get[lk](lv), get[rk](rv), _OPS[op]
    return lambda: fn(a(), b())


def compile_cond(node: ast.Node, S: list, space: Space = PLANAR) -> Thunk:
    """A closure ``() -> bool`` for a resolved condition reading the slot list ``S``."""
    if isinstance(node, ast.Compare):
        return _compare(node.op, _operand(node.left, S, space), _operand(node.right, S, space), S)
    if isinstance(node, ast.Not):
        inner = compile_cond(node.operand, S, space)
        return lambda: not inner()
    if isinstance(node, ast.BoolOp):
        a, b = compile_cond(node.left, S, space), compile_cond(node.right, S, space)
        if _has_timer(node.right):
            # a `for` timer on the right must see every tick: both sides are evaluated
            if node.op == "and":
                return lambda: bool(a() & b())
            return lambda: bool(a() | b())
        if node.op == "and":
            return lambda: a() and b()
        return lambda: a() or b()
    if isinstance(node, ast.Held):
        return _line(compile_cond(node.cond, S, space), float(node.duration.value), S)
    raise TypeError(f"not a condition: {type(node).__name__}")


def _never() -> bool:
    return False


def _has_timer(node: ast.Node) -> bool:
    return any(isinstance(n, ast.Held) for n in ast.walk(node))


class UntilSet:
    """The `until` lines of one move, ready to be checked once per tick.

    ``check()`` returns the index of the first line (in source order) that fires at this tick,
    or -1. Lines are tried in order and the search stops at the first that fires: the move ends
    there, so the timers of the lines after it no longer matter.
    """

    __slots__ = ("lines", "check", "S")

    def __init__(self, lines: Sequence, S: list, space: Space = PLANAR, builtins: dict | None = None) -> None:
        """``builtins``: the closures of the ends a line names by ``builtin`` instead of a
        condition (``on_pose`` and ``stalled`` of a `move to`)."""
        self.S = S
        builtins = builtins or {}
        self.lines = [builtins.get(u.builtin, _never) if getattr(u, "builtin", None) else
                      _line(compile_cond(u.cond, S, space), float(u.duration or 0.0), S) for u in lines]
        self.check = _chain(self.lines)


def _line(cond: Thunk, duration: float, S: list) -> Thunk:
    """One line as a closure: its condition, or its condition held for ``duration``."""
    if duration <= 0.0:
        return cond
    since = None
    hold = duration - 1e-9

    def held() -> bool:
        nonlocal since
        if cond():
            if since is None:
                since = S[SLOT_TIME]
            return S[SLOT_TIME] - since >= hold
        since = None
        return False
    return held


def _chain(lines: list) -> Callable[[], int]:
    """``() -> index of the first line that fires, or -1``, unrolled for the usual 1-3 lines."""
    n = len(lines)
    if n == 0:
        return lambda: -1
    if n == 1:
        a, = lines
        return lambda: 0 if a() else -1
    if n == 2:
        a, b = lines
        return lambda: 0 if a() else (1 if b() else -1)
    if n == 3:
        a, b, c = lines
        return lambda: 0 if a() else (1 if b() else (2 if c() else -1))

    def check() -> int:
        for i, line in enumerate(lines):
            if line():
                return i
        return -1
    return check
