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
(from the first tick it was seen true). The first line in source order that fires wins.
"""

from __future__ import annotations

from typing import Callable, Sequence

from ..expr import compile_expr, is_constant
from ..syntax import ast

__all__ = ["SLOT_TIME", "SLOT_DISTANCE", "SLOT_FORCE", "SLOT_VELOCITY", "SLOT_POSITION",
           "SLOT_DISPLACEMENT", "SLOT_THETA", "N_SLOTS", "slot_of", "compile_cond", "UntilSet"]

SLOT_TIME, SLOT_DISTANCE = 0, 1
SLOT_FORCE = {"x": 2, "y": 3, "az": 4}
SLOT_VELOCITY = {"x": 5, "y": 6, "az": 7}
SLOT_POSITION = {"x": 8, "y": 9, "az": 10}
SLOT_DISPLACEMENT = {"x": 11, "y": 12, "az": 13}
SLOT_THETA = 14  # the tracking estimate of this tick (for the trace)
N_SLOTS = 15

_BY_QUANTITY = {"force": SLOT_FORCE, "velocity": SLOT_VELOCITY, "position": SLOT_POSITION,
                "displacement": SLOT_DISPLACEMENT}


def slot_of(direction: str | None, quantity: str) -> int:
    """The slot index of a measurement; ValueError for one the planar runtime does not know."""
    if quantity == "time":
        return SLOT_TIME
    if quantity == "distance":
        return SLOT_DISTANCE
    table = _BY_QUANTITY.get(quantity)
    if table is None or direction not in table:
        raise ValueError(f"no measurement `{direction} {quantity}` in a planar task")
    return table[direction]


Thunk = Callable[[], float]


def _operand(node: ast.Node, S: list) -> tuple[str, object]:
    """('const', value) | ('slot', index) | ('fn', closure) for one side of a comparison."""
    if is_constant(node):
        return "const", float(compile_expr(node)(0.0, None))
    if isinstance(node, ast.Measure):
        return "slot", slot_of(node.direction, node.quantity)
    f = compile_expr(node)

    def measure(direction, quantity, _S=S):
        return _S[slot_of(direction, quantity)]

    return "fn", (lambda: f(S[SLOT_TIME], measure))


_OPS = {
    "<": lambda a, b: a < b, ">": lambda a, b: a > b,
    "<=": lambda a, b: a <= b, ">=": lambda a, b: a >= b,
}


def _compare(op: str, left, right, S: list) -> Thunk:
    (lk, lv), (rk, rv) = left, right
    # the common shapes get a closure with the operation written out (no extra call per tick)
    if lk == "slot" and rk == "const":
        i, c = lv, rv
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


def compile_cond(node: ast.Node, S: list) -> Thunk:
    """A closure ``() -> bool`` for a resolved condition reading the slot list ``S``."""
    if isinstance(node, ast.Compare):
        return _compare(node.op, _operand(node.left, S), _operand(node.right, S), S)
    if isinstance(node, ast.Not):
        inner = compile_cond(node.operand, S)
        return lambda: not inner()
    if isinstance(node, ast.BoolOp):
        a, b = compile_cond(node.left, S), compile_cond(node.right, S)
        if node.op == "and":
            return lambda: a() and b()
        return lambda: a() or b()
    raise TypeError(f"not a condition: {type(node).__name__}")


class UntilSet:
    """The `until` lines of one move, ready to be checked once per tick.

    ``check()`` returns the index of the first line (in source order) that fires at this tick,
    or -1. ``since[i]`` is the move time at which line i's condition became true (for ``for``).
    """

    __slots__ = ("conds", "durations", "since", "n", "S")

    def __init__(self, lines: Sequence, S: list) -> None:
        self.S = S
        self.conds = [compile_cond(u.cond, S) for u in lines]
        self.durations = [float(u.duration or 0.0) for u in lines]
        self.since: list = [None] * len(lines)
        self.n = len(lines)

    def reset(self) -> None:
        self.since = [None] * self.n

    def check(self) -> int:
        t = self.S[SLOT_TIME]
        since = self.since
        durations = self.durations
        fired = -1
        for i, cond in enumerate(self.conds):
            if cond():
                d = durations[i]
                if d <= 0.0:
                    if fired < 0:
                        fired = i
                    continue
                t0 = since[i]
                if t0 is None:
                    since[i] = t0 = t
                if fired < 0 and t - t0 >= d - 1e-9:
                    fired = i
            else:
                since[i] = None
        return fired
