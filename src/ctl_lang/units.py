# units.py - one pint registry; canonical units mm, N, N*mm, s, rad; dimensions by name
"""Units of ctl_lang.

All quantities are carried in canonical units: mm, N, N*mm, s, rad (and their products). The
authority on what a unit string means is one pint registry built from four base dimensions —
length, force, time and angle. Angle is a dimension of its own here (pint's default treats the
radian as a pure number), so ``rad/s`` and ``/s`` are told apart.

Importing pint costs a noticeable fraction of a second, which ``ctl check`` cannot afford. So
each unit string's meaning (factor to canonical, dimension) is remembered in a small JSON file in
the user's cache folder; pint is imported only for a unit string not seen before.
"""

from __future__ import annotations

import functools
import json
import os
from pathlib import Path
from typing import NamedTuple

__all__ = ["Dim", "UnitInfo", "unit_info", "UnknownUnit", "describe", "canonical_unit",
           "DIMENSIONLESS", "LENGTH", "FORCE", "TIME", "ANGLE", "VELOCITY", "ANGULAR_VELOCITY",
           "TORQUE", "RATE", "COMPLIANCE_LINEAR", "COMPLIANCE_ANGULAR", "STIFFNESS_LINEAR",
           "format_quantity"]


class Dim(NamedTuple):
    """Exponents of the base dimensions: length, force, time, angle."""

    length: int = 0
    force: int = 0
    time: int = 0
    angle: int = 0

    def __mul__(self, other: "Dim") -> "Dim":  # type: ignore[override]
        return Dim(*(a + b for a, b in zip(self, other)))

    def __truediv__(self, other: "Dim") -> "Dim":
        return Dim(*(a - b for a, b in zip(self, other)))


DIMENSIONLESS = Dim()
LENGTH = Dim(length=1)
FORCE = Dim(force=1)
TIME = Dim(time=1)
ANGLE = Dim(angle=1)
VELOCITY = Dim(length=1, time=-1)
ANGULAR_VELOCITY = Dim(time=-1, angle=1)
TORQUE = Dim(length=1, force=1)
RATE = Dim(time=-1)
COMPLIANCE_LINEAR = Dim(length=1, force=-1)
COMPLIANCE_ANGULAR = Dim(length=-1, force=-1, angle=1)
STIFFNESS_LINEAR = Dim(length=-1, force=1)

_NAMES = {
    DIMENSIONLESS: ("a plain number", ""),
    LENGTH: ("a length", "mm"),
    FORCE: ("a force", "N"),
    TIME: ("a duration", "s"),
    ANGLE: ("an angle", "rad"),
    VELOCITY: ("a velocity", "mm/s"),
    ANGULAR_VELOCITY: ("an angular velocity", "rad/s"),
    TORQUE: ("a torque", "N*mm"),
    RATE: ("a rate", "1/s"),
    COMPLIANCE_LINEAR: ("a compliance", "mm/N"),
    COMPLIANCE_ANGULAR: ("a rotational compliance", "rad/(N*mm)"),
    STIFFNESS_LINEAR: ("a stiffness", "N/mm"),
    Dim(length=1, time=-2): ("an acceleration", "mm/s^2"),
    Dim(length=1, force=-1, time=-1): ("a velocity gain", "mm/(s*N)"),
}


def canonical_unit(dim: Dim) -> str:
    """The canonical unit string of a dimension, e.g. ``mm/s`` for a velocity."""
    if dim in _NAMES:
        return _NAMES[dim][1]
    num = [f"{u}^{e}" if e != 1 else u for u, e in zip(("mm", "N", "s", "rad"), dim) if e > 0]
    den = [f"{u}^{-e}" if e != -1 else u for u, e in zip(("mm", "N", "s", "rad"), dim) if e < 0]
    text = "*".join(num) or "1"
    if den:
        text += "/" + (den[0] if len(den) == 1 else "(" + "*".join(den) + ")")
    return text


def describe(dim: Dim) -> str:
    """A phrase for messages: ``a velocity (mm/s)``, ``a plain number``."""
    name = _NAMES.get(dim, ("a quantity",))[0]
    unit = canonical_unit(dim)
    return f"{name} ({unit})" if unit else name


def format_quantity(value: float, dim: Dim) -> str:
    """``10 mm/s``: a canonical magnitude with its unit, compactly."""
    unit = canonical_unit(dim)
    text = f"{value:.6g}"
    return f"{text} {unit}" if unit else text


class UnitInfo(NamedTuple):
    """What a written unit means: multiply the number by ``factor`` to get canonical units."""

    factor: float
    dim: Dim
    percent: bool = False


class UnknownUnit(ValueError):
    """A unit string that the registry does not know."""


_DEFINITIONS = [
    "meter = [length] = m",
    "newton = [force] = N",
    "second = [time] = s",
    "radian = [angle] = rad",
    "degree = 0.017453292519943295 * radian = deg",
    "hertz = 1 / second = Hz",
    "minute = 60 * second = min",
    "percent = 0.01 = pct",
    "milli- = 1e-3 = m-",
    "micro- = 1e-6 = u-",
    "centi- = 1e-2 = c-",
    "kilo- = 1e3 = k-",
]


@functools.lru_cache(maxsize=1)
def registry():
    """The one pint registry of ctl_lang (built on first use)."""
    import pint

    ureg = pint.UnitRegistry(None)
    for line in _DEFINITIONS:
        ureg.define(line)
    return ureg


def _cache_file() -> Path:
    base = Path(os.environ.get("XDG_CACHE_HOME", Path.home() / ".cache"))
    return base / "ctl_lang" / "units.json"


@functools.lru_cache(maxsize=1)
def _memo() -> dict:
    try:
        return json.loads(_cache_file().read_text())
    except (OSError, ValueError):
        return {}


def _remember(unit: str, info: UnitInfo) -> None:
    memo = _memo()
    memo[unit] = [info.factor, list(info.dim), info.percent]
    try:
        path = _cache_file()
        path.parent.mkdir(parents=True, exist_ok=True)
        tmp = path.with_suffix(f".{os.getpid()}.tmp")
        tmp.write_text(json.dumps(memo))
        tmp.replace(path)
    except OSError:
        pass  # the memo is only a speed-up


def _ask_pint(unit: str) -> UnitInfo:
    import pint

    ureg = registry()
    text = unit.strip()
    percent = text == "%"
    if percent:
        text = "pct"
    if text.startswith("/"):
        text = "1" + text
    try:
        q = ureg.Quantity(1.0, text)
    except (pint.errors.UndefinedUnitError, pint.errors.DefinitionSyntaxError, AttributeError, TypeError, ValueError) as exc:
        raise UnknownUnit(unit) from exc
    dims = q.dimensionality
    dim = Dim(int(dims.get("[length]", 0)), int(dims.get("[force]", 0)),
              int(dims.get("[time]", 0)), int(dims.get("[angle]", 0)))
    target = canonical_unit(dim)
    target_text = target if target and target != "1" else ""
    if target_text.startswith("1/"):
        target_text = "1" + target_text[1:]
    factor = float(q.to(target_text or "dimensionless").magnitude)
    return UnitInfo(factor, dim, percent)


@functools.lru_cache(maxsize=None)
def unit_info(unit: str | None) -> UnitInfo:
    """Factor to canonical units and dimension of a unit string (None: a plain number)."""
    if unit is None:
        return UnitInfo(1.0, DIMENSIONLESS)
    hit = _memo().get(unit)
    if hit is not None:
        return UnitInfo(float(hit[0]), Dim(*hit[1]), bool(hit[2]))
    info = _ask_pint(unit)
    _remember(unit, info)
    return info
