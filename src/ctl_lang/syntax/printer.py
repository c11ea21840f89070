# printer.py - expressions and conditions back to ctl_lang source text
"""Print expression and condition nodes as source, with the fewest parentheses that keep the
meaning. The formatter uses it for whole programs; plans and messages use it for one value."""

from __future__ import annotations

from . import ast

__all__ = ["expr_text", "cond_text"]

_PREC = {"+": 1, "-": 1, "*": 2, "/": 2}


def _number(value: float, text: str) -> str:
    if text:
        return text
    return f"{value:.12g}"


def expr_text(e: ast.Node, parent: int = 0, right: bool = False) -> str:
    """Source text of an expression node."""
    if isinstance(e, ast.Quantity):
        num = _number(e.value, e.text)
        if e.unit is None:
            return num
        sep = "" if e.unit == "%" else " "
        return f"{num}{sep}{e.unit}" if not e.unit.startswith("/") else f"{num} {e.unit}"
    if isinstance(e, ast.Name):
        return e.id
    if isinstance(e, ast.Measure):
        return e.quantity if e.direction is None else f"{e.direction} {e.quantity}"
    if isinstance(e, ast.Neg):
        inner = expr_text(e.operand, 3)
        return f"-{inner}"
    if isinstance(e, ast.BinOp):
        prec = _PREC[e.op]
        text = f"{expr_text(e.left, prec)} {e.op} {expr_text(e.right, prec, right=True)}"
        if prec < parent or (right and prec == parent):
            return f"({text})"
        return text
    if isinstance(e, ast.Call):
        return f"{e.func}({', '.join(expr_text(a) for a in e.args)})"
    if isinstance(e, ast.Tuple):
        return f"({', '.join(expr_text(a) for a in e.items)})"
    raise TypeError(f"not an expression: {type(e).__name__}")


_COND_PREC = {"or": 1, "and": 2}


def cond_text(c: ast.Node, parent: int = 0, tail: bool = False) -> str:
    """Source text of a condition node (``and`` binds tighter than ``or``).

    ``tail``: the text ends an ``until`` line, where a last ``for`` would hold the whole line;
    a ``Held`` there is written in parentheses so that it keeps to its own condition.
    """
    if isinstance(c, ast.Compare):
        return f"{expr_text(c.left)} {c.op} {expr_text(c.right)}"
    if isinstance(c, ast.Not):
        inner = cond_text(c.operand, 3, tail)
        return f"not {inner}"
    if isinstance(c, ast.BoolOp):
        prec = _COND_PREC[c.op]
        wrapped = prec < parent
        text = f"{cond_text(c.left, prec)} {c.op} {cond_text(c.right, prec + 0.5, tail and not wrapped)}"
        return f"({text})" if wrapped else text
    if isinstance(c, ast.Held):
        inner = cond_text(c.cond) if isinstance(c.cond, ast.Compare) else f"({cond_text(c.cond)})"
        text = f"{inner} for {expr_text(c.duration)}"
        return f"({text})" if tail else text
    raise TypeError(f"not a condition: {type(c).__name__}")
