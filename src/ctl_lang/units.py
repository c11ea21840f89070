# units.py - one pint registry; canonical units mm, N, N*mm, s, rad; dimensions by name
"""Units of ctl_lang.

All quantities are carried in canonical units: mm, N, N*mm, s, rad (and their products). The
authority on what a unit string means is one pint registry built from four base dimensions —
length, force, time and angle. Angle is a dimension of its own here (pint's default treats the
radian as a pure number), so ``rad/s`` and ``/s`` are told apart.

Importing pint costs a noticeable fraction of a second, which ``ctl check`` cannot afford. So
each unit string's meaning (factor to canonical, dimension) is remembered in a small JSON file in
the user's cache folder; pint is imported only for a unit string not seen before.

That file decides what every number means (a wrong factor for ``N`` would scale every force), so
it is trusted only when :func:`private_cache_dir` finds its folder private to the user, and only
when its version, its hash of the unit definitions and its own checksum match and the base
units read as they must; anything else is ignored (and rebuilt). :func:`private_cache_dir` also
decides where the parser keeps the grammar's tables.
"""

from __future__ import annotations

import functools
import hashlib
import json
import os
import stat
from pathlib import Path
from typing import NamedTuple, Optional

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


def private_cache_dir(create: bool = True) -> Optional[Path]:
    """``$XDG_CACHE_HOME/ctl_lang`` (or ``~/.cache/ctl_lang``) when only this user can write it.

    Created with mode 0700 when missing. None — use no cache — when it cannot be made, is a
    symbolic link, belongs to someone else, or is writable by group or others: a file another
    user could plant there would otherwise be loaded (the grammar cache is a pickle).
    """
    try:
        base = Path(os.environ.get("XDG_CACHE_HOME") or Path.home() / ".cache")
        folder = base / "ctl_lang"
        if create and not folder.exists():
            folder.mkdir(mode=0o700, parents=True, exist_ok=True)
        return folder if _private(folder, stat.S_ISDIR) else None
    except (OSError, RuntimeError):  # RuntimeError: no home folder
        return None


def private_file(path: Path) -> bool:
    """True when ``path`` is missing, or a regular file of this user that only they can write."""
    try:
        return _private(path, stat.S_ISREG)
    except FileNotFoundError:
        return True
    except OSError:
        return False


def _private(path: Path, kind) -> bool:
    info = os.lstat(path)
    if not kind(info.st_mode):
        return False  # a symbolic link, or the wrong kind of file
    if hasattr(os, "getuid") and info.st_uid != os.getuid():
        return False
    return not info.st_mode & (stat.S_IWGRP | stat.S_IWOTH)


#: Bumped when the memo's layout changes; the definitions' hash covers their content.
_MEMO_VERSION = 2
_DEFINITIONS_HASH = hashlib.sha256("\n".join(_DEFINITIONS).encode()).hexdigest()[:16]
#: What the memo must say about the base units, or it is not trusted.
_BASE_UNITS = {"N": (1.0, (0, 1, 0, 0)), "mm": (1.0, (1, 0, 0, 0)), "m": (1000.0, (1, 0, 0, 0)),
               "s": (1.0, (0, 0, 1, 0)), "rad": (1.0, (0, 0, 0, 1))}


def _cache_file() -> Optional[Path]:
    folder = private_cache_dir(create=False)
    return None if folder is None else folder / "units.json"


def _checksum(units: dict) -> str:
    return hashlib.sha256(json.dumps(units, sort_keys=True).encode()).hexdigest()


@functools.lru_cache(maxsize=1)
def _memo() -> dict:
    """The remembered unit meanings, or {} when there is no trustworthy memo."""
    path = _cache_file()
    if path is None or not private_file(path):
        return {}
    try:
        data = json.loads(path.read_text(encoding="utf-8"))
    except (OSError, ValueError):
        return {}
    return _valid_units(data) or {}


def _valid_units(data) -> Optional[dict]:
    """The ``units`` table of a memo whose version, hashes and entries all check out."""
    if not isinstance(data, dict) or data.get("version") != _MEMO_VERSION \
            or data.get("definitions") != _DEFINITIONS_HASH:
        return None
    units = data.get("units")
    if not isinstance(units, dict) or data.get("checksum") != _checksum(units):
        return None
    for entry in units.values():
        if not (isinstance(entry, list) and len(entry) == 3 and isinstance(entry[0], (int, float))
                and 0.0 < entry[0] < 1e300 and isinstance(entry[1], list) and len(entry[1]) == 4
                and all(isinstance(e, int) for e in entry[1])):
            return None
    for unit, (factor, dim) in _BASE_UNITS.items():
        entry = units.get(unit)
        if entry is not None and (abs(entry[0] - factor) > 1e-12 * factor or tuple(entry[1]) != dim):
            return None
    return dict(units)


def _remember(unit: str, info: UnitInfo) -> None:
    memo = _memo()
    memo[unit] = [info.factor, list(info.dim), info.percent]
    folder = private_cache_dir()
    if folder is None:
        return  # no private place: no memo on disk
    path = folder / "units.json"
    data = {"version": _MEMO_VERSION, "definitions": _DEFINITIONS_HASH, "units": memo,
            "checksum": _checksum(memo)}
    try:
        if not private_file(path):
            return
        tmp = path.with_suffix(f".{os.getpid()}.tmp")
        fd = os.open(tmp, os.O_WRONLY | os.O_CREAT | os.O_TRUNC | getattr(os, "O_NOFOLLOW", 0), 0o600)
        with os.fdopen(fd, "w", encoding="utf-8") as out:
            out.write(json.dumps(data))
        os.replace(tmp, path)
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
