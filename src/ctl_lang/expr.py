# expr.py - the expression language: dimensions, constant folding, and fast evaluation
"""ctl_lang's small expression language (no Python is ever evaluated).

An expression is an AST node of :mod:`ctl_lang.syntax.ast` (Quantity, Name, Measure, BinOp,
Neg, Call). This module gives three views of it:

* :func:`infer` — its dimension, given the dimensions of the names and measurements in scope;
  a mismatch raises :class:`DimensionError` pointing at the offending node;
* :func:`resolve` — the same expression with every name replaced by its canonical value and
  constant parts folded; the result is what a TaskPlan stores;
* :func:`compile_expr` — a Python closure ``f(t, measure) -> float`` for the tick loop, where
  ``t`` is the time since the move began and ``measure(direction, quantity)`` reads the state.

Functions: ``min max abs sin cos ramp``; ``ramp(a, b, T)`` goes linearly from a to b over the
first T seconds of the move, then stays at b.

Arithmetic is safe in all three views: a literal too large for a float (``1e309``), a division
by zero, an overflow to infinity, a NaN (``1e999 N - 1e999 N``) or a function outside its domain
(``sin(inf)``) never escapes as a Python exception. At check time :func:`evaluate` raises a
:class:`DimensionError` for the offending node; in the tick loop a compiled expression raises
:class:`UndefinedValue` (a DimensionError too), which the executor turns into a safe stop that
names the line.
"""

from __future__ import annotations

import math
from typing import Callable, Mapping, NamedTuple

from .syntax import ast
from .units import ANGLE, DIMENSIONLESS, TIME, Dim, UnknownUnit, canonical_unit, describe, unit_info

__all__ = ["Value", "DimensionError", "UndefinedValue", "FUNCTIONS", "infer", "resolve", "evaluate", "is_constant",
           "compile_expr", "quantity_of"]

FUNCTIONS = {"min": (2, None), "max": (2, None), "abs": (1, 1), "sin": (1, 1), "cos": (1, 1),
             "ramp": (3, 3)}


class Value(NamedTuple):
    """A canonical magnitude with its dimension; ``percent`` marks a value written in %."""

    magnitude: float
    dim: Dim
    percent: bool = False


class DimensionError(Exception):
    """A problem in an expression, with the node it concerns (for file:line:col)."""

    def __init__(self, message: str, node: ast.Node, hint: str | None = None):
        super().__init__(message)
        self.message, self.node, self.hint = message, node, hint


class UndefinedValue(DimensionError):
    """An expression without a finite value: division by zero, overflow, NaN, a domain error.

    ``line`` is the source line of the expression (0 when unknown).
    """

    @property
    def line(self) -> int:
        span = getattr(self.node, "span", None)
        return getattr(span, "line", 0) or 0


def _finite(x: float) -> bool:
    return x - x == 0.0  # false for inf and nan; cheaper than math.isfinite in the tick loop


def _checked(magnitude: float, node: ast.Node, what: str) -> float:
    """``magnitude`` when finite, else a :class:`DimensionError` saying what went wrong."""
    if _finite(magnitude):
        return magnitude
    raise UndefinedValue(f"{what} has no finite value ({_nonfinite_word(magnitude)})", node,
                         "keep values within about ±1e300 in canonical units; "
                         "a division by a value that can be zero is undefined")


def _nonfinite_word(x: float) -> str:
    return "not a number" if x != x else "infinite"


def quantity_of(node: ast.Quantity) -> Value:
    """The canonical value of a literal (finite: ``1e309`` is an error, not infinity)."""
    try:
        info = unit_info(node.unit)
    except UnknownUnit:
        raise DimensionError(f"unknown unit `{node.unit}`", node,
                             "units are built from mm, m, N, s, Hz, rad, deg, % with * and /") from None
    if not _finite(node.value):
        raise UndefinedValue(f"the number `{_short(node.text)}` is too large", node,
                             "a number must be finite (at most about 1.8e308)")
    return Value(_checked(node.value * info.factor, node, f"`{_short(node.text)}`"), info.dim,
                 info.percent)


def _short(text, limit: int = 40) -> str:
    text = str(text)
    return text if len(text) <= limit else text[:limit - 1] + "…"


MeasureDims = Callable[[ast.Measure], Dim]


def infer(expr: ast.Node, names: Mapping[str, Dim], measure_dim: MeasureDims | None = None) -> Dim:
    """The dimension of ``expr``; raises :class:`DimensionError` on a mismatch or unknown name."""
    if isinstance(expr, ast.Quantity):
        return quantity_of(expr).dim
    if isinstance(expr, ast.Name):
        if expr.id not in names:
            raise DimensionError(f"unknown name `{expr.id}`", expr)
        return names[expr.id]
    if isinstance(expr, ast.Measure):
        if measure_dim is None:
            raise DimensionError(f"a measurement (`{_measure_text(expr)}`) is only allowed in `until`", expr)
        return measure_dim(expr)
    if isinstance(expr, ast.Neg):
        return infer(expr.operand, names, measure_dim)
    if isinstance(expr, ast.BinOp):
        left = infer(expr.left, names, measure_dim)
        right = infer(expr.right, names, measure_dim)
        if expr.op in "+-":
            if left != right and not _is_zero(expr.right) and not _is_zero(expr.left):
                raise DimensionError(
                    f"cannot {'add' if expr.op == '+' else 'subtract'} {describe(right)} "
                    f"{'to' if expr.op == '+' else 'from'} {describe(left)}", expr,
                    "both sides of + and - need the same kind of unit")
            return right if _is_zero(expr.left) else left
        return left * right if expr.op == "*" else left / right
    if isinstance(expr, ast.Call):
        return _infer_call(expr, names, measure_dim)
    raise DimensionError(f"not an expression: {type(expr).__name__}", expr)


def _is_zero(expr) -> bool:
    return isinstance(expr, ast.Quantity) and expr.value == 0 and expr.unit is None


def _infer_call(expr: ast.Call, names, measure_dim) -> Dim:
    if expr.func not in FUNCTIONS:
        import difflib
        close = difflib.get_close_matches(expr.func, FUNCTIONS, n=1)
        raise DimensionError(f"unknown function `{expr.func}`", expr,
                             f"did you mean `{close[0]}`?" if close else
                             "the functions are " + ", ".join(FUNCTIONS))
    low, high = FUNCTIONS[expr.func]
    n = len(expr.args)
    if n < low or (high is not None and n > high):
        want = str(low) if low == high else f"at least {low}"
        raise DimensionError(f"`{expr.func}` takes {want} argument{'s' if low != 1 else ''}, got {n}", expr)
    dims = [infer(a, names, measure_dim) for a in expr.args]
    if expr.func in ("min", "max"):
        for arg, d in zip(expr.args[1:], dims[1:]):
            if d != dims[0]:
                raise DimensionError(f"`{expr.func}` needs arguments of one kind: {describe(dims[0])} and {describe(d)}", arg)
        return dims[0]
    if expr.func == "abs":
        return dims[0]
    if expr.func in ("sin", "cos"):
        if dims[0] not in (ANGLE, DIMENSIONLESS):
            raise DimensionError(f"`{expr.func}` expects an angle, got {describe(dims[0])}", expr.args[0])
        return DIMENSIONLESS
    # ramp(a, b, T)
    if dims[1] != dims[0]:
        raise DimensionError(f"`ramp` goes between values of one kind: {describe(dims[0])} and {describe(dims[1])}", expr.args[1])
    if dims[2] != TIME:
        raise DimensionError(f"the third argument of `ramp` is its duration: expected a duration (s), got {describe(dims[2])}",
                             expr.args[2])
    return dims[0]


def _measure_text(m: ast.Measure) -> str:
    return m.quantity if m.direction is None else f"{m.direction} {m.quantity}"


def is_constant(expr: ast.Node) -> bool:
    """True when ``expr`` depends on neither time (``ramp``) nor a measurement."""
    if isinstance(expr, ast.Measure):
        return False
    if isinstance(expr, ast.Call) and expr.func == "ramp":
        return False
    return all(is_constant(c) for c in ast.iter_children(expr))


def evaluate(expr: ast.Node, values: Mapping[str, Value]) -> Value:
    """The value of a constant expression, names looked up in ``values``.

    Always finite: a non-finite intermediate result raises :class:`UndefinedValue` on its node.
    """
    value = _evaluate(expr, values)
    _checked(value.magnitude, expr, "this expression")
    return value


def _evaluate(expr: ast.Node, values: Mapping[str, Value]) -> Value:
    if isinstance(expr, ast.Quantity):
        return quantity_of(expr)
    if isinstance(expr, ast.Name):
        if expr.id not in values:
            raise DimensionError(f"unknown name `{expr.id}`", expr)
        return values[expr.id]
    if isinstance(expr, ast.Neg):
        v = _evaluate(expr.operand, values)
        return Value(-v.magnitude, v.dim, v.percent)
    if isinstance(expr, ast.BinOp):
        a, b = _evaluate(expr.left, values), _evaluate(expr.right, values)
        percent = a.percent or b.percent
        if expr.op in "+-":
            m = a.magnitude + b.magnitude if expr.op == "+" else a.magnitude - b.magnitude
            dim = a.dim if a.dim != DIMENSIONLESS else b.dim
        elif expr.op == "*":
            m, dim = a.magnitude * b.magnitude, a.dim * b.dim
        else:
            if b.magnitude == 0:
                raise UndefinedValue("division by zero", expr, "the divisor of `/` is zero here")
            m, dim = a.magnitude / b.magnitude, a.dim / b.dim
        return Value(_checked(m, expr, f"the result of `{expr.op}`"), dim, percent)
    if isinstance(expr, ast.Call):
        args = [_evaluate(a, values) for a in expr.args]
        f = expr.func
        if f == "min":
            return min(args, key=lambda v: v.magnitude)
        if f == "max":
            return max(args, key=lambda v: v.magnitude)
        if f == "abs":
            return Value(abs(args[0].magnitude), args[0].dim, args[0].percent)
        if f in ("sin", "cos"):
            x = _checked(args[0].magnitude, expr.args[0], f"the argument of `{f}`")
            return Value((math.sin if f == "sin" else math.cos)(x), DIMENSIONLESS)
        if f == "ramp":
            raise DimensionError("`ramp` depends on time and has no single value here", expr)
        raise DimensionError(f"unknown function `{f}`", expr)
    if isinstance(expr, ast.Measure):
        raise DimensionError(f"a measurement (`{_measure_text(expr)}`) has no value before the move runs", expr)
    raise DimensionError(f"not an expression: {type(expr).__name__}", expr)


def _literal(value: Value, like: ast.Node) -> ast.Quantity:
    unit = canonical_unit(value.dim) or None
    magnitude = float(value.magnitude)
    if unit == "rad":  # an angle reads in degrees, as programs write them (`3 deg`, not 0.0523… rad)
        magnitude, unit = math.degrees(magnitude), "deg"
    return ast.Quantity(magnitude, unit, f"{magnitude:.12g}", like.span)


def resolve(expr: ast.Node, values: Mapping[str, Value]) -> ast.Node:
    """``expr`` in canonical units with names replaced by values and constant parts folded."""
    if is_constant(expr):
        return _literal(evaluate(expr, values), expr)
    if isinstance(expr, ast.Neg):
        return ast.Neg(resolve(expr.operand, values), expr.span)
    if isinstance(expr, ast.BinOp):
        return ast.BinOp(expr.op, resolve(expr.left, values), resolve(expr.right, values), expr.span)
    if isinstance(expr, ast.Call):
        return ast.Call(expr.func, tuple(resolve(a, values) for a in expr.args), expr.span)
    return expr  # a Measure


Measurement = Callable[[str | None, str], float]


def compile_expr(expr: ast.Node) -> Callable[[float, Measurement], float]:
    """A closure ``f(t, measure)`` evaluating a resolved expression in canonical units.

    ``expr`` must come from :func:`resolve` (no names left). Constants become a closure that
    returns the number, so a constant setpoint costs one call per tick. The closure either
    returns a finite float or raises :class:`UndefinedValue` naming ``expr`` (a division by
    zero, an overflow, a NaN or a domain error anywhere inside it): one guard per expression,
    not per operation, so the common case costs one subtraction and one compare.
    """
    if isinstance(expr, ast.Quantity):
        value = quantity_of(expr).magnitude  # finite, or UndefinedValue now
        return lambda t, m: value
    inner = _compile(expr)

    def guarded(t, m):
        try:
            v = inner(t, m)
        except (ArithmeticError, ValueError) as exc:
            raise UndefinedValue(f"`{_text(expr)}` has no value here ({_reason(exc)})", expr) from None
        if v - v == 0.0:
            return v
        raise UndefinedValue(f"`{_text(expr)}` has no finite value here ({_nonfinite_word(v)})", expr)
    return guarded


def _text(expr: ast.Node) -> str:
    from .syntax.printer import expr_text
    return _short(expr_text(expr), 60)


def _reason(exc: BaseException) -> str:
    if isinstance(exc, ZeroDivisionError):
        return "division by zero"
    if isinstance(exc, OverflowError):
        return "overflow"
    return "outside the domain of a function"


def _compile(expr: ast.Node) -> Callable[[float, Measurement], float]:
    """The unguarded closure of :func:`compile_expr` (Python's float errors pass through)."""
    if isinstance(expr, ast.Quantity):
        value = quantity_of(expr).magnitude
        return lambda t, m: value
    if isinstance(expr, ast.Measure):
        direction, quantity = expr.direction, expr.quantity
        return lambda t, m: m(direction, quantity)
    if isinstance(expr, ast.Neg):
        inner = _compile(expr.operand)
        return lambda t, m: -inner(t, m)
    if isinstance(expr, ast.BinOp):
        a, b = _compile(expr.left), _compile(expr.right)
        return {
            "+": lambda t, m: a(t, m) + b(t, m),
            "-": lambda t, m: a(t, m) - b(t, m),
            "*": lambda t, m: a(t, m) * b(t, m),
            "/": lambda t, m: a(t, m) / b(t, m),
        }[expr.op]
    if isinstance(expr, ast.Call):
        args = [_compile(a) for a in expr.args]
        f = expr.func
        if f == "ramp":
            start, end, length = args

            def ramp(t, m):
                a, b, T = start(t, m), end(t, m), length(t, m)
                return b if T <= 0 or t >= T else a + (b - a) * t / T
            return ramp
        if f in ("min", "max"):
            pick = min if f == "min" else max
            return lambda t, m: pick(g(t, m) for g in args)
        one = args[0]
        fn = {"abs": abs, "sin": math.sin, "cos": math.cos}[f]
        return lambda t, m: fn(one(t, m))
    raise TypeError(f"cannot compile {type(expr).__name__}; resolve the expression first")
