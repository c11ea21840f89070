# dump.py - readable and JSON dumps of the syntax tree (`ctl parse`, AST golden files)
"""Dumps of a syntax tree.

:func:`dump_text` gives a stable indented outline, one node per line with its position::

    Program @2:1
      statements:
        - ParamStmt @11:1 name="speed"
            value: Quantity @11:15 value=10.0 unit="mm/s"

Scalar fields are written ``name=value`` on the node's line (strings in double quotes, numbers
as Python writes them, an absent child as ``None``); a child node follows on its own line as
``field: Node …``, a list of children as ``field:`` and one ``- Node …`` line per item. Fields that do
not take part in equality (a number's source text) are left out, so the dump shows exactly
what the round-trip tests compare, plus positions.

:func:`dump_json` gives the same tree as plain data: ``{"type": …, "span": {…}, field: …}``.
"""

from __future__ import annotations

import json
from dataclasses import fields

from . import ast

__all__ = ["dump_text", "dump_json"]


def _scalar(value) -> str:
    if isinstance(value, str):
        return json.dumps(value, ensure_ascii=False)
    return repr(value)


def _fields(node: ast.Node):
    return [f for f in fields(node) if f.compare
            and not (f.metadata.get("optional") and getattr(node, f.name) is None)]


def dump_text(node: ast.Node) -> str:
    """An indented outline of ``node`` with ``@line:col`` of every node."""
    out: list[str] = []
    _dump(node, "", out, "")
    return "\n".join(out) + "\n"


def _head(node: ast.Node) -> str:
    scalars = [f"{f.name}={_scalar(getattr(node, f.name))}" for f in _fields(node)
               if not _is_nodeish(getattr(node, f.name))]
    return " ".join([f"{type(node).__name__} @{node.span.line}:{node.span.col}", *scalars])


def _is_nodeish(value) -> bool:
    return isinstance(value, (ast.Node, tuple))


def _dump(node: ast.Node, indent: str, out: list[str], lead: str) -> None:
    out.append(f"{indent}{lead}{_head(node)}")
    inner = indent + ("    " if lead == "- " else "  ")
    for f in _fields(node):
        value = getattr(node, f.name)
        if isinstance(value, ast.Node):
            _dump(value, inner, out, f"{f.name}: ")
        elif isinstance(value, tuple):
            if not value:
                out.append(f"{inner}{f.name}: []")
                continue
            out.append(f"{inner}{f.name}:")
            for item in value:
                _dump(item, inner + "  ", out, "- ")


def dump_json(node: ast.Node) -> dict:
    """``node`` as plain data: its type, its span and its fields (children as dicts)."""
    span = node.span
    data: dict = {"type": type(node).__name__,
                  "span": {"line": span.line, "col": span.col, "end_line": span.end_line,
                           "end_col": span.end_col}}
    for f in _fields(node):
        data[f.name] = _json_value(getattr(node, f.name))
    return data


def _json_value(value):
    if isinstance(value, ast.Node):
        return dump_json(value)
    if isinstance(value, tuple):
        return [_json_value(v) for v in value]
    return value
