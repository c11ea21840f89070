# targets.py - what a sweep may vary in a program, and how a value is put into its syntax tree
"""The parameters of a program that ``ctl sweep`` can vary, and how one run's values are applied.

Three kinds of parameter, named as on the command line:

* a program ``param`` by its name (``speed``);
* a parameter of the world statement by its name (``tilt``, ``friction``), or ``world.NAME``
  when a param of the same name hides it (a bare name means the param: the program's own name
  wins, and the world statement usually reads it anyway); one number of a tuple parameter of a
  spatial world as ``NAME.x`` / ``NAME.y`` (``tilt.x`` of ``tilt = (2 deg, -1.5 deg)``);
* a robot setting as ``robot.NAME``: ``robot.compliance`` (every translation),
  ``robot.compliance.x`` (one direction), ``robot.omega``, ``robot.zeta``, ``robot.rate``,
  ``robot.noise``, ``robot.resolution``, ``robot.limit_force`` ... (the checker's robot table).

All three are applied the same way: the value replaces the expression in the parsed program
(or a statement is added where the program has none), and the changed tree goes through the
checker and the compiler as if the user had written it. So the compiler designs the laws with
the varied compliance, and the world is built with the varied tilt.
"""

from __future__ import annotations

import difflib
from dataclasses import dataclass, replace
from typing import Mapping, Optional

from ..errors import CtlError, Diagnostic
from ..syntax import ast
from ..units import Dim, describe

__all__ = ["Target", "Variables", "variables_of", "apply_values", "USAGE_FILE"]

USAGE_FILE = "<command line>"

_COMPONENTS = ("x", "y", "z")  # names of the components of a tuple world parameter
# Robot table keys (ctl_lang.check.ROBOT) that are not a plain `NAME value` setting.
_POSITION_LOOP = ("omega", "zeta")
_LIMIT_PREFIX = "limit "


@dataclass(frozen=True)
class Target:
    """One parameter a sweep may vary.

    ``kind`` is ``param``, ``world`` or ``robot``; ``key`` the name inside that kind (``tilt``,
    ``compliance.x``, ``limit force``); ``dims`` the dimensions its value may have; ``percent``
    marks a param written in %; ``positive`` / ``nonnegative`` the range the checker demands.
    """

    name: str  # as written on the command line
    kind: str
    key: str
    dims: tuple[Dim, ...]
    what: str  # "an angle in rad or deg", for messages
    positive: bool = False
    nonnegative: bool = False
    component: Optional[tuple[int, int]] = None  # (index, size) of one number of a tuple parameter
    want: Optional[object] = None  # the checker's Want of this place: its sane range (low, high)

    def dim_text(self) -> str:
        return self.what or " or ".join(describe(d) for d in self.dims)


@dataclass(frozen=True)
class Variables:
    """Everything a program lets a sweep vary, by command-line name."""

    targets: dict[str, Target]
    world: str
    directions: tuple[str, ...]

    def lookup(self, name: str) -> Target:
        """The target named ``name``, or a usage error listing what may vary."""
        target = self.targets.get(name)
        if target is not None:
            return target
        parts = [n for n in self.targets if n.startswith(name + ".") and self.targets[n].component]
        close = difflib.get_close_matches(name, list(self.targets), n=1)
        if parts:  # a tuple parameter: one number at a time
            hint = f"`{name}` has {len(parts)} numbers: vary " + " or ".join(f"`{n}`" for n in parts) + "; "
        else:
            hint = f"did you mean `{close[0]}`? " if close else ""
        raise CtlError(Diagnostic(f"`{name}` is not a parameter this program can vary",
                                  file=USAGE_FILE, hint=hint + "may vary: " + self.listing()))

    def listing(self) -> str:
        """``params speed, press; world `insertion`: tilt, ...; robot: robot.noise, ...``."""
        groups = []
        for kind, title in (("param", "params"), ("world", f"world `{self.world}`"), ("robot", "robot")):
            names = [n for n, t in self.targets.items() if t.kind == kind and not n.startswith("world.")]
            if names:
                groups.append(f"{title}: " + ", ".join(names))
        return "; ".join(groups)


def variables_of(checked) -> Variables:
    """What the checked program ``checked`` (a :class:`ctl_lang.check.Checked`) lets vary."""
    from ..check import ROBOT, ROTATIONS, WORLDS
    from ..backends.worlds import WORLD_PARAMS

    targets: dict[str, Target] = {}
    for name, value in checked.params.items():
        what = "a percentage" if value.percent else describe(value.dim)
        targets[name] = Target(name, "param", name, (value.dim,), what)
    world_table = WORLDS.get(checked.world)
    if world_table is None:  # a world file: the parameters every user world takes
        file_table = WORLD_PARAMS.get("file", {})
        world_table = {k: _want_of(spec.dim) for k, spec in file_table.items() if spec.size == 1}
    sizes = {k: spec.size for k, spec in WORLD_PARAMS.get(checked.world, {}).items()}
    for key, want in world_table.items():
        size = sizes.get(key, 1)
        # a tuple parameter (`tilt = (2 deg, -1 deg)`) varies one component at a time: tilt.x, tilt.y
        names = [(key, key, None)] if size == 1 else \
            [(f"{key}.{axis}", f"{key}.{axis}", (i, size)) for i, axis in enumerate(_COMPONENTS[:size])]
        for name, target_key, component in names:
            target = Target(name, "world", target_key, want.dims, want.what, want.positive, want.nonnegative,
                            component, want)
            targets[f"world.{name}"] = replace(target, name=f"world.{name}")
            targets.setdefault(name, target)  # a param of the same name wins the bare name
    for key, want in ROBOT.items():
        if key == "compliance rotation":
            continue
        name = "robot." + key.replace(" ", "_")
        targets[name] = Target(name, "robot", key, want.dims, want.what, want.positive, want.nonnegative,
                               want=want)
    for d in checked.directions:
        want = ROBOT["compliance rotation" if d in ROTATIONS else "compliance"]
        name = f"robot.compliance.{d}"
        targets[name] = Target(name, "robot", f"compliance.{d}", want.dims, want.what, want.positive,
                               want=want)
    return Variables(targets, checked.world, tuple(checked.directions))


def _want_of(dim: Dim):
    from ..check import Want

    return Want((dim,), describe(dim), "")


# ---- applying one run's values to the syntax tree --------------------------------------------

def apply_values(program: ast.Program, values: Mapping[Target, ast.Node],
                 directions: tuple[str, ...]) -> ast.Program:
    """``program`` with each target's expression replaced by the given node (a literal).

    A param must exist (it is listed by :func:`variables_of`); a world parameter or robot
    setting the program does not write is added to its ``world`` or ``robot`` statement, which
    is itself added when missing (a program with no ``world`` statement runs in the wall world).
    """
    statements = list(program.statements)
    by_kind: dict[str, dict[str, ast.Node]] = {"param": {}, "world": {}, "robot": {}}
    components: dict[str, dict[int, ast.Node]] = {}
    sizes: dict[str, int] = {}
    for target, node in values.items():
        if target.component is not None:
            index, sizes[_base(target.key)] = target.component
            components.setdefault(_base(target.key), {})[index] = node
        else:
            by_kind[target.kind][target.key] = node
    for key, parts in components.items():  # after the program's own tuple: see _set_world
        by_kind["world"][key] = _TupleParts(parts, sizes[key])
    if by_kind["param"]:
        statements = [_set_param(s, by_kind["param"]) for s in statements]
    if by_kind["world"]:
        statements = _set_world(statements, by_kind["world"])
    if by_kind["robot"]:
        statements = _set_robot(statements, by_kind["robot"], directions)
    return replace(program, statements=tuple(statements))


def _set_param(statement, values: Mapping[str, ast.Node]):
    if isinstance(statement, ast.ParamStmt) and statement.name in values:
        return replace(statement, value=values[statement.name])
    return statement


def _base(key: str) -> str:
    return key.split(".", 1)[0]


@dataclass(frozen=True)
class _TupleParts:
    """Some components of a tuple world parameter; the others keep the program's values."""

    parts: dict
    size: int

    def over(self, written: Optional[ast.Node]) -> ast.Tuple:
        if isinstance(written, ast.Tuple):
            items = list(written.items)
        else:  # one value stands for (value, 0, ...), as in the world statement
            items = [written] if written is not None else []
        unit_of = next(iter(self.parts.values()))
        zero = _zero_like(unit_of)
        items += [zero] * (self.size - len(items))
        for index, node in self.parts.items():
            items[index] = node
        return ast.Tuple(tuple(items))


def _zero_like(node: ast.Node) -> ast.Node:
    """0 in the unit of the literal ``node`` (a Quantity, or its negation)."""
    quantity = node.operand if isinstance(node, ast.Neg) else node
    return ast.Quantity(0.0, getattr(quantity, "unit", None), "0")


def _set_kwargs(kwargs: tuple[ast.Kwarg, ...], values: Mapping) -> tuple[ast.Kwarg, ...]:
    """Keyword arguments with ``values`` replacing (or added after) the written ones."""
    def value(name, written=None):
        given = values[name]
        return given.over(written) if isinstance(given, _TupleParts) else given

    out = [replace(kw, value=value(kw.name, kw.value)) if kw.name in values else kw for kw in kwargs]
    written = {kw.name for kw in kwargs}
    out += [ast.Kwarg(name, value(name)) for name in values if name not in written]
    return tuple(out)


def _set_world(statements: list, values: Mapping[str, ast.Node]) -> list:
    for i, s in enumerate(statements):
        if isinstance(s, ast.WorldStmt):
            statements[i] = replace(s, params=_set_kwargs(s.params, values))
            return statements
    return [ast.WorldStmt("wall", None, _set_kwargs((), values)), *statements]


def _set_robot(statements: list, values: Mapping[str, ast.Node], directions: tuple[str, ...]) -> list:
    for i, s in enumerate(statements):
        if isinstance(s, ast.RobotStmt):
            statements[i] = replace(s, items=_robot_items(s.items, values, directions))
            return statements
    return [ast.RobotStmt(_robot_items((), values, directions)), *statements]


def _robot_items(items: tuple, values: Mapping[str, ast.Node], directions: tuple[str, ...]) -> tuple:
    """The robot block's items with the varied settings in place."""
    items = list(items)
    loop = {k: v for k, v in values.items() if k in _POSITION_LOOP}
    compliance = {k: v for k, v in values.items() if k == "compliance" or k.startswith("compliance.")}
    rest = {k: v for k, v in values.items() if k not in loop and k not in compliance}
    if loop:
        items = _replace_or_add(items, ast.PositionLoop,
                                lambda old: replace(old, params=_set_kwargs(old.params, loop)),
                                lambda: ast.PositionLoop(_set_kwargs((), loop)))
    if compliance:
        items = _replace_or_add(items, ast.Compliance,
                                lambda old: _set_compliance(old, compliance, directions),
                                lambda: _set_compliance(None, compliance, directions))
    for key, node in rest.items():
        if key.startswith(_LIMIT_PREFIX):
            kind = key[len(_LIMIT_PREFIX):]
            items = _replace_or_add(items, ast.Limit, lambda old, n=node: replace(old, value=n),
                                    lambda k=kind, n=node: ast.Limit(k, n),
                                    match=lambda item, k=kind: item.kind == k)
        else:
            items = _replace_or_add(items, ast.Setting, lambda old, n=node: replace(old, value=n),
                                    lambda k=key, n=node: ast.Setting(k, n),
                                    match=lambda item, k=key: item.key == k)
    return tuple(items)


def _replace_or_add(items: list, cls, change, make, match=lambda item: True) -> list:
    for i, item in enumerate(items):
        if isinstance(item, cls) and match(item):
            items[i] = change(item)
            return items
    return [*items, make()]


def _set_compliance(old: Optional[ast.Compliance], values: Mapping[str, ast.Node],
                    directions: tuple[str, ...]) -> ast.Compliance:
    """The compliance written per direction, with the varied directions' values.

    ``compliance`` (one value) sets every translation, as ``compliance 0.2 mm/N`` does;
    ``compliance.D`` sets direction D. Directions neither written nor varied keep the
    compiler's defaults.
    """
    from ..check import TRANSLATIONS

    per: dict[str, ast.Node] = {}
    if old is not None:
        if old.value is not None:
            per.update({d: old.value for d in directions if d in TRANSLATIONS})
        per.update({dv.direction: dv.value for dv in old.per_direction})
    if "compliance" in values:
        per.update({d: values["compliance"] for d in directions if d in TRANSLATIONS})
    per.update({k.split(".", 1)[1]: v for k, v in values.items() if k.startswith("compliance.")})
    ordered = [d for d in directions if d in per] + [d for d in per if d not in directions]
    items = tuple(ast.DirValue(d, per[d]) for d in ordered)
    centre = old.centre if old is not None else None
    return ast.Compliance(None, items, centre)
