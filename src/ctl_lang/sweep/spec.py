# spec.py - the values a sweep takes: `--vary` grids, `--sample` distributions, checked up front
"""Parameter specifications of ``ctl sweep``.

``--vary NAME=A..B:N``  N evenly spaced values from A to B (both included), e.g.
                        ``tilt=-3deg..3deg:13``; also ``NAME=V`` (one value) and
                        ``NAME=V1,V2,...`` (a list).
``--sample NAME=normal(MEAN,SD)`` / ``NAME=uniform(LOW,HIGH)``  one draw per Monte-Carlo run.

Values are written as in the language (a number and its unit, ``0.2mm/N``, ``-3 deg``, ``71 %``)
and kept in the unit written, which is also the unit of the CSV column. Everything is checked
against what the program lets vary (:mod:`.targets`) before a run starts: an unknown name, a
unit of the wrong kind or a malformed range is a usage error (exit 2) saying what was expected.
"""

from __future__ import annotations

import re
from dataclasses import dataclass
from typing import Optional

from ..errors import CtlError, CtlSyntaxError, Diagnostic
from ..syntax import ast
from ..units import UnknownUnit, describe, unit_info
from .targets import USAGE_FILE, Target, Variables

__all__ = ["Axis", "Sample", "parse_vary", "parse_sample", "grid_values", "literal"]

_VARY_FORMS = "write NAME=A..B:N (e.g. tilt=-3deg..3deg:13), NAME=V or NAME=V1,V2,..."
_SAMPLE_FORMS = "write NAME=normal(MEAN,SD) or NAME=uniform(LOW,HIGH), e.g. friction=normal(0.1,0.02)"


@dataclass(frozen=True)
class Axis:
    """A grid axis: the target and its values, in ``unit`` (None: a plain number)."""

    target: Target
    values: tuple[float, ...]
    unit: Optional[str]
    text: str  # as given, for messages and sweep.json

    def to_json(self) -> dict:
        return {"name": self.target.name, "kind": "grid", "unit": self.unit or "",
                "values": list(self.values), "given": self.text}


@dataclass(frozen=True)
class Sample:
    """A sampled parameter: ``normal`` (a = mean, b = standard deviation) or ``uniform`` [a, b)."""

    target: Target
    law: str
    a: float
    b: float
    unit: Optional[str]
    text: str

    def draw(self, rng) -> float:
        """One value from ``rng`` (a numpy Generator)."""
        if self.law == "normal":
            return float(rng.normal(self.a, self.b))
        return float(rng.uniform(self.a, self.b))

    def to_json(self) -> dict:
        return {"name": self.target.name, "kind": "sample", "unit": self.unit or "",
                "law": self.law, "a": self.a, "b": self.b, "given": self.text}


def literal(value: float, unit: Optional[str]) -> ast.Node:
    """The syntax node of a value in ``unit``, as the parser would build it for ``-3 deg``."""
    node = ast.Quantity(abs(value), unit, repr(abs(value)))
    return ast.Neg(node) if value < 0 else node


# ---- --vary ---------------------------------------------------------------------------------

def parse_vary(item: str, variables: Variables) -> Axis:
    """One ``--vary`` option, checked against the program's ``variables``."""
    name, body = _split(item, "--vary", _VARY_FORMS)
    target = variables.lookup(name)
    values, unit = grid_values(body, target, where=f"--vary {item}")
    return Axis(target, values, unit, item)


def grid_values(body: str, target: Optional[Target] = None, where: str = "") -> tuple[tuple[float, ...], Optional[str]]:
    """The values of ``A..B:N``, ``V`` or ``V1,V2,...`` and their unit (the first one written).

    With a ``target`` the unit must fit it and the values its range.
    """
    where = where or body
    if ".." in body:
        span, colon, count = body.rpartition(":")
        if not colon or ".." not in span:
            raise _usage(f"{where}: a range needs its number of values", _VARY_FORMS)
        low_text, _, high_text = span.partition("..")
        n = _count(count, where)
        (low, high), unit = _same_unit([low_text, high_text], where, target)
        if n == 1 and low != high:
            raise _usage(f"{where}: one value cannot span {low_text}..{high_text}", "give N >= 2, or write NAME=V")
        # 12 significant digits: 0.3, not 0.30000000000000004, in the CSV; the ends as written
        inner = tuple(float(f"{low + (high - low) * i / (n - 1):.12g}") for i in range(1, n - 1))
        values = (low, *inner, high) if n > 1 else (low,)
    else:
        values, unit = _same_unit(body.split(","), where, target)
        values = tuple(values)
    if target is not None:
        for v in values:
            _in_range(v, unit, target, where)
    return values, unit


def _count(text: str, where: str) -> int:
    try:
        n = int(text.strip())
    except ValueError:
        n = 0
    if n < 1:
        raise _usage(f"{where}: `{text.strip()}` is not a number of values", "N is a whole number >= 1, e.g. :13")
    return n


# ---- --sample -------------------------------------------------------------------------------

_SAMPLE = re.compile(r"^\s*(normal|uniform)\s*\((.*)\)\s*$")


def parse_sample(item: str, variables: Variables) -> Sample:
    """One ``--sample`` option, checked against the program's ``variables``."""
    name, body = _split(item, "--sample", _SAMPLE_FORMS)
    target = variables.lookup(name)
    where = f"--sample {item}"
    match = _SAMPLE.match(body)
    args = _top_level_split(match.group(2)) if match else []
    if not match or len(args) != 2:
        raise _usage(f"{where}: not a distribution", _SAMPLE_FORMS)
    law = match.group(1)
    (a, b), unit = _same_unit(args, where, target)
    if law == "normal" and b < 0:
        raise _usage(f"{where}: the standard deviation must be >= 0")
    if law == "uniform" and b < a:
        raise _usage(f"{where}: uniform(LOW,HIGH) needs LOW <= HIGH")
    if law == "uniform":
        _in_range(a, unit, target, where)
    return Sample(target, law, a, b, unit, item)


def _top_level_split(text: str) -> list[str]:
    """Split on commas outside parentheses (a unit such as ``rad/(N*mm)`` has its own)."""
    parts, depth, start = [], 0, 0
    for i, ch in enumerate(text):
        depth += ch == "("
        depth -= ch == ")"
        if ch == "," and depth == 0:
            parts.append(text[start:i])
            start = i + 1
    parts.append(text[start:])
    return parts


# ---- values and units -----------------------------------------------------------------------

def _split(item: str, option: str, forms: str) -> tuple[str, str]:
    name, sep, body = item.partition("=")
    if not sep or not name.strip() or not body.strip():
        raise _usage(f"bad {option} option `{item}`", forms)
    return name.strip(), body.strip()


def _number(text: str, where: str) -> tuple[float, Optional[str]]:
    """A number with an optional unit (``-3deg``, ``0.2 mm/N``) as (value as written, unit)."""
    from ..syntax import parse

    text = text.strip()
    try:
        statements = parse(f"param __v = {text}", "<command line>").statements
    except CtlSyntaxError:
        statements = ()
    except Exception:  # the parser tripping over a fragment is still the user's bad value
        statements = ()
    node = statements[0].value if len(statements) == 1 and isinstance(statements[0], ast.ParamStmt) else None
    sign = 1.0
    if isinstance(node, ast.Neg):
        sign, node = -1.0, node.operand
    if not isinstance(node, ast.Quantity) or not text:
        raise _usage(f"{where}: `{text}` is not a number with a unit", "write e.g. 3deg, -1.5 mm, 0.2mm/N, 71%")
    try:
        unit_info(node.unit)
    except UnknownUnit:
        raise _usage(f"{where}: unknown unit `{node.unit}`",
                     "units are built from mm, m, N, s, Hz, rad, deg, % with * and /") from None
    return sign * float(node.value), node.unit


def _same_unit(texts: list[str], where: str, target: Optional[Target]) -> tuple[list[float], Optional[str]]:
    """The numbers of ``texts`` in one unit (the first one written; a bare number takes it)."""
    parsed = [_number(t, where) for t in texts]
    units = [u for _, u in parsed if u is not None]
    unit = units[0] if units else None
    info = unit_info(unit)
    if target is not None and info.dim not in target.dims:
        raise CtlError(Diagnostic(
            f"{where}: `{target.name}` is {target.dim_text()}, got {describe(info.dim)}",
            file=USAGE_FILE, hint=_unit_hint(target)))
    values = []
    for value, u in parsed:
        if u is None or u == unit:
            values.append(value)
            continue
        other = unit_info(u)
        if other.dim != info.dim:
            raise _usage(f"{where}: `{u}` and `{unit}` are different kinds of unit")
        values.append(value * other.factor / info.factor)
    return values, unit


def _unit_hint(target: Target) -> str:
    from ..units import canonical_unit

    units = [canonical_unit(d) for d in target.dims]
    if target.what == "a percentage":
        return "write it in %, e.g. 50%..100%:6"
    if not any(units):
        return "write a plain number, e.g. 0.05..0.3:6"
    return "write it in " + " or ".join(u for u in units if u)


def _in_range(value: float, unit: Optional[str], target: Target, where: str) -> None:
    """The checker's range for the target (positive, non-negative), before anything runs."""
    canonical = value * unit_info(unit).factor
    if target.positive and not canonical > 0:
        raise _usage(f"{where}: `{target.name}` must be positive")
    if target.nonnegative and canonical < 0:
        raise _usage(f"{where}: `{target.name}` must be >= 0")
    want = target.want
    if want is not None and getattr(want, "high", None) is not None and not want.percent:
        from ..check.rules import _signed, _within
        if not _within(canonical, want):
            scale = unit_info(want.unit).factor if want.unit else 1.0
            unit_text = f" {want.unit}" if want.unit else ""
            low = 0.0 if want.low is None else want.low / scale
            bounds = (f"within ±{want.high / scale:g}{unit_text}" if _signed(want)
                      else f"between {low:g} and {want.high / scale:g}{unit_text}")
            raise _usage(f"{where}: `{target.name}` must be {bounds}", getattr(want, "why", None))


def _usage(message: str, hint: Optional[str] = None) -> CtlError:
    return CtlError(Diagnostic(message, file=USAGE_FILE, hint=hint))
