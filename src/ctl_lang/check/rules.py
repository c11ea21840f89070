# rules.py - what each place of a program expects: the tables of the checker and its shared helpers
"""What each place of a program expects: the tables of the checker and its shared helpers."""

from __future__ import annotations

import difflib
from dataclasses import dataclass, field
from typing import Iterable, NamedTuple, Optional

from .. import units as U
from ..errors import Diagnostic
from ..expr import DimensionError, Value, evaluate, is_constant
from ..space import SPACES as _SPACES
from ..space import SPATIAL
from ..syntax import ast
from ..units import Dim, describe


SPACES = {name: space.directions for name, space in _SPACES.items()}
TRANSLATIONS = frozenset(SPATIAL.translations)
ROTATIONS = frozenset(SPATIAL.rotations)
BUILTIN_WORLD_SPACE = "planar"


class Want(NamedTuple):
    """What a place in a program expects: the accepted dimensions and how to say it."""

    dims: tuple[Dim, ...]
    what: str  # "a force in N"
    unit: str  # the unit of the "write `10 N`" hint ("" for a plain number)
    positive: bool = False  # value must be > 0
    nonnegative: bool = False  # value must be >= 0
    percent: bool = False  # a value in % (only `speed`)
    low: Optional[float] = None  # sane range, canonical units (mm, N, s, rad), inclusive
    high: Optional[float] = None
    why: Optional[str] = None  # the hint of a range error, when the range has a reason of its own
    zero_why: Optional[str] = None  # the hint when a value must be positive (or >= 0) and is not


# `high` bounds the magnitude of every value of a kind (a signed one within ±high): far beyond
# any robot, and far below where the compiler's models overflow (a force of 1e308 N, a gain of
# 1e308 /s made the contour prediction fail with a math domain error).
FORCE = Want((U.FORCE,), "a force in N", "N", high=1e6)
TORQUE = Want((U.TORQUE,), "a torque in N*mm", "N*mm", high=1e9)
VELOCITY = Want((U.VELOCITY,), "a velocity in mm/s", "mm/s", high=1e5)
ANGULAR_VELOCITY = Want((U.ANGULAR_VELOCITY,), "an angular velocity in rad/s", "rad/s", high=1e3)
LENGTH = Want((U.LENGTH,), "a length in mm", "mm", high=1e7)
ANGLE = Want((U.ANGLE,), "an angle in rad or deg", "deg", high=1e4)
DURATION = Want((U.TIME,), "a duration in s", "s", positive=True, high=1e9,
                zero_why="a duration is above zero, e.g. `0.2 s`")
PLAIN = Want((U.DIMENSIONLESS,), "a plain number", "")
GAIN_RATE = Want((U.RATE, U.ANGULAR_VELOCITY), "a rate in 1/s", "/s", positive=True, high=1e4,
                 zero_why="a gain is positive; leave the gains out to have them designed")
PERCENT = Want((U.DIMENSIONLESS,), "a percentage", "%", positive=True, percent=True)


# Gains of each control law (DESIGN.md §4). With no gains a law is designed by the compiler;
# `speed` scales the designed gains and so cannot be combined with explicit ones.
LAWS: dict[str, dict[str, Want]] = {
    "I": {"ki": GAIN_RATE, "speed": PERCENT},
    "PI": {"kp": PLAIN._replace(what="a plain number", positive=True, high=1e3,
                                zero_why="a gain is positive; leave the gains out to have them designed"),
           "ki": GAIN_RATE,
           "speed": PERCENT},
    "state_feedback": {"speed": PERCENT},
}


TRACKING_LAWS = ("I", "PI")


# Robot settings: what each expects, and the sane range of each physical quantity (canonical
# units). Outside it the control design divides by nearly nothing or overflows, and the physics
# engine aborts the process (a compliance of 1e-320 mm/N gives an infinite spring mass ratio);
# the ranges are wide enough for any real robot and are named in the message.
ROBOT: dict[str, Want] = {
    "omega": Want((U.ANGULAR_VELOCITY, U.RATE), "an angular frequency in rad/s or 1/s", "rad/s",
                  positive=True, low=0.01, high=1000.0),
    "zeta": PLAIN._replace(positive=True, low=0.01, high=100.0),
    "rate": Want((U.RATE,), "a rate in Hz", "Hz", positive=True, low=0.1, high=10000.0),
    "resolution": LENGTH._replace(nonnegative=True, high=100.0),
    "noise": FORCE._replace(nonnegative=True, high=10000.0),
    "limit force": FORCE._replace(positive=True, low=1e-3, high=1e6),
    "limit torque": TORQUE._replace(positive=True, low=1e-3, high=1e9),
    "limit velocity": VELOCITY._replace(positive=True, low=1e-3, high=1e5),
    "compliance": Want((U.COMPLIANCE_LINEAR,), "a compliance in mm/N", "mm/N", positive=True,
                       low=1e-6, high=100.0),
    "compliance rotation": Want((U.COMPLIANCE_ANGULAR,), "a rotational compliance in rad/(N*mm)",
                                "rad/(N*mm)", positive=True, low=1e-10, high=1.0),
}


#: How deep tasks may run each other (a task that runs a task that runs ...).
MAX_TASK_DEPTH = 100


#: Measurements a name would hide: `param time = 5 s` could never be read (`time` is the
#: measurement wherever a value is written), so such a name is an error.
MEASUREMENT_NAMES = ("time", "distance")


# `arm NAME` and `servo NAME` of a spatial robot (DESIGN.md §8)
ROBOT_CHOICES: dict[str, tuple[str, ...]] = {"arm": ("point", "ur5e"),
                                             "servo": ("computed_torque", "independent")}


# The compliance's damping, a time constant τ in s (the sensor reads k0·(δ + τ·dδ/dt)), and the
# computation delay from a reading to its command, in s (whole ticks: see docs/laws.md).
ROBOT["damping"] = DURATION._replace(positive=False, nonnegative=True)


ROBOT["delay"] = DURATION._replace(positive=False, nonnegative=True)

# what a robot setting is, for the hint of a value at or below zero
for _key, _why in {"omega": "the identified closed position loop, e.g. `position_loop omega = 11 rad/s, zeta = 0.75`",
                   "zeta": "the identified closed position loop, e.g. `position_loop omega = 11 rad/s, zeta = 0.75`",
                   "rate": "the robot's control rate, e.g. `rate 50 Hz`",
                   "compliance": "force control needs a passive compliance (paper §3.7), e.g. `compliance 0.32 mm/N`",
                   "compliance rotation": "force control needs a passive compliance (paper §3.7), "
                                          "e.g. `az: 0.0001 rad/(N*mm)`",
                   "resolution": "0 for an ideal position resolution", "noise": "0 for a noiseless sensor",
                   "damping": "0 for a pure spring", "delay": "0 for no computation delay",
                   "limit force": "a supervision limit is above zero; leave it out for the default (200 N)",
                   "limit torque": "a supervision limit is above zero; leave it out for the default (20000 N*mm)",
                   "limit velocity": "a supervision limit is above zero; leave it out for the default (500 mm/s)"}.items():
    ROBOT[_key] = ROBOT[_key]._replace(zero_why=_why)

#: what a world parameter is, for the hint of a value at or below zero
_WORLD_ZERO_WHY = {
    "gap": "the free distance between the tool and the workpiece at the start; 0 = touching",
    "table_gap": "the free distance between the stylus and the table at the start; 0 = touching",
    "friction": "a Coulomb friction coefficient; 0 for none",
    "clearance": "the hole's width minus the peg's: above 0, e.g. `0.1 mm`",
    "chamfer": "0 for a hole without chamfers",
    "peg_width": "the peg needs a width, e.g. `30 mm`", "depth": "the hole needs a depth, e.g. `40 mm`",
    "servo_stiffness": "the position servo's stiffness k_pp, e.g. `100 N/mm`",
    "disturbance_at": "the time after the start at which the disturbance steps on",
}


def _world_wants() -> dict[str, dict[str, Want]]:
    """What each built-in world's parameters expect, from the worlds' own table.

    The dimensions and defaults live with the worlds (:data:`ctl_lang.backends.worlds.WORLD_PARAMS`,
    which imports no physics); the checker adds only the ranges.
    """
    import math

    from ..backends.worlds import (CONTOUR_RADIUS_MAX, INSERTION3D_TILT_MAX, INSERTION_TILT_MAX, STYLUS_RADIUS,
                                   WORLD_PARAMS)

    by_dim = {U.FORCE: FORCE, U.LENGTH: LENGTH, U.ANGLE: ANGLE, U.VELOCITY: VELOCITY,
              U.TIME: DURATION._replace(positive=False), U.DIMENSIONLESS: PLAIN,
              U.STIFFNESS_LINEAR: Want((U.STIFFNESS_LINEAR,), "a stiffness in N/mm", "N/mm")}
    nonnegative = {"friction", "gap", "table_gap", "chamfer", "disturbance_at"}
    positive = {"clearance", "peg_width", "depth", "servo_stiffness"}
    # the limits the worlds themselves enforce when they are built (open at the ends they exclude)
    bounds = {("contour", "radius"): {
                  "low": math.nextafter(STYLUS_RADIUS, math.inf), "high": CONTOUR_RADIUS_MAX,
                  "why": f"the arcs must be larger than the stylus: more than {STYLUS_RADIUS:g} mm, "
                         f"and at most {CONTOUR_RADIUS_MAX:g} mm"},
              ("insertion", "tilt"): {
                  "high": math.nextafter(INSERTION_TILT_MAX, 0.0),
                  "why": f"the peg starts tilted by less than {math.degrees(INSERTION_TILT_MAX):g} deg "
                         "either way"},
              ("insertion3d", "tilt"): {  # each of the two, about x and about y
                  "high": math.nextafter(INSERTION3D_TILT_MAX, 0.0),
                  "why": f"the peg starts tilted by less than {math.degrees(INSERTION3D_TILT_MAX):g} deg "
                         "about each axis, either way"}}
    return {world: {name: by_dim[spec.dim]._replace(positive=name in positive,
                                                    nonnegative=name in nonnegative,
                                                    zero_why=_WORLD_ZERO_WHY.get(name),
                                                    **bounds.get((world, name), {}))
                    for name, spec in params.items()}
            for world, params in WORLD_PARAMS.items() if world != "file"}


WORLDS: dict[str, dict[str, Want]] = _world_wants()


def _world_sizes(world: Optional[str]) -> dict[str, int]:
    """The parameters of a built-in world written as tuples, and their lengths."""
    from ..backends.worlds import WORLD_PARAMS
    return {name: spec.size for name, spec in WORLD_PARAMS.get(world or "", {}).items() if spec.size > 1}


_MEASURES = ("force", "velocity", "position", "displacement")


def setpoint_want(direction: str, mode: str) -> Want:
    """What the setpoint of ``direction`` in ``mode`` (velocity | force) expects."""
    rotation = direction in ROTATIONS
    if mode == "force":
        return TORQUE if rotation else FORCE
    return ANGULAR_VELOCITY if rotation else VELOCITY


def measure_dim(direction: Optional[str], quantity: str) -> Dim:
    """The dimension of a measurement: ``y force`` is N, ``az force`` N*mm, ``time`` s, ..."""
    if direction is None:
        return U.TIME if quantity == "time" else U.LENGTH
    rotation = direction in ROTATIONS
    return {
        "force": U.TORQUE if rotation else U.FORCE,
        "velocity": U.ANGULAR_VELOCITY if rotation else U.VELOCITY,
        "position": U.ANGLE if rotation else U.LENGTH,
        "displacement": U.ANGLE if rotation else U.LENGTH,
    }[quantity]


@dataclass
class Checked:
    """A program that passed the checks, with the text it came from and its warnings.

    ``params`` holds every param's canonical value; ``space`` is ``planar`` or ``spatial`` and
    ``directions`` the directions of that space; ``world`` is the world's name (or file path).
    """

    program: ast.Program
    text: str
    path: str
    warnings: list[Diagnostic] = field(default_factory=list)
    params: dict[str, Value] = field(default_factory=dict)
    space: str = "planar"
    directions: tuple[str, ...] = SPACES["planar"]
    world: str = "wall"


class _Sym(NamedTuple):
    """A name in scope: its dimension and value (None when not known at check time)."""

    dim: Optional[Dim]
    value: Optional[Value]
    line: int
    kind: str  # param | argument


_UNIT_CODES = {"unit", "missing-unit"}


def _plural(words: list[str]) -> str:
    quoted = [f"`{w}`" for w in words]
    if len(quoted) == 1:
        return quoted[0]
    return ", ".join(quoted[:-1]) + " and " + quoted[-1]


def _suggest(word: str, choices: Iterable[str], fallback: str | None = None) -> str | None:
    close = difflib.get_close_matches(word, list(choices), n=1, cutoff=0.6)
    if close:
        return f"did you mean `{close[0]}`?"
    return fallback


def _in_units(dim: Dim) -> str:
    """``a force in N``: how messages name an expected dimension."""
    text = describe(dim)
    if text.endswith(")"):
        name, _, unit = text[:-1].partition(" (")
        return f"{name} in {unit}"
    return text


def _head(node: ast.Node, keyword: str) -> tuple[int, int, int]:
    """The place of the keyword that opens ``node`` (carets under `move`, not the whole move)."""
    return (node.span.line, node.span.col, node.span.col + len(keyword))


def _signed(want: Want) -> bool:
    """A kind whose values may be negative and whose range is ±high."""
    return want.low is None and not want.positive and not want.nonnegative


def _within(m: float, want: Want) -> bool:
    if _signed(want):
        return abs(m) <= want.high
    return (want.low is None or m >= want.low) and m <= want.high


def _is_percent(expr: ast.Node, scope) -> bool:
    """Written in %, directly or through a param (or argument) whose value is a percentage."""
    for n in ast.walk(expr):
        if isinstance(n, ast.Quantity) and n.unit == "%":
            return True
        if isinstance(n, ast.Name):
            sym = scope.get(n.id)
            if sym is not None and sym.value is not None and sym.value.percent:
                return True
    return False


def _constant_value(expr: ast.Node, scope) -> Optional[Value]:
    """The value of ``expr`` when it is a constant whose names are all known, else None.

    Raises :class:`DimensionError` for a constant that cannot be evaluated (division by zero).
    """
    if type(expr) is ast.Quantity:  # the common case: a literal, nothing to look up
        return evaluate(expr, {})
    if not is_constant(expr):
        return None
    values = {}
    for node in ast.walk(expr):
        if isinstance(node, ast.Name):
            sym = scope.get(node.id)
            if sym is None or sym.value is None:
                return None
            values[node.id] = sym.value
    return evaluate(expr, values)


def _quiet_value(expr: ast.Node, scope) -> Optional[float]:
    """Like :func:`_constant_value`, as a magnitude, and None instead of an error."""
    try:
        value = _constant_value(expr, scope)
    except DimensionError:
        return None
    return None if value is None else value.magnitude
