# check/__init__.py - semantic checks of a parsed program: names, directions, units, laws, outcomes
"""Semantic checking of a ctl_lang program.

``check(program, text, path)`` returns a :class:`Checked` program or raises
:class:`~ctl_lang.errors.CtlSemanticError` (:class:`~ctl_lang.errors.CtlUnitError` when every
problem is one of units) carrying *every* problem found, sorted by position. Warnings (a move
that can never end, ...) come back in ``Checked.warnings``.

The rules, in the order a reader meets them in a program:

* **world** — one ``world`` statement at most (none: the ``wall`` world's planar space). Built-in
  worlds and their parameters are in :data:`WORLDS`; a world given by file (``world "x.toml"``)
  accepts any parameter. Every world of this project is planar (directions ``x y az``); a
  spatial backend may pass ``space="spatial"``.
* **robot** — one block; each setting at most once; dimensions and ranges in :data:`ROBOT`.
* **param** — defined once; its value is a constant (no measurement, no ``ramp``, no ``%``)
  and may use the params above it. Params are global: tasks and moves see every param.
* **frame**, **task** — defined once; may be used before their definition (they are
  declarations). Task arguments shadow params of the same name inside the task; a default may
  use params only. An argument without a default takes its dimension from the ``run`` calls.
* **run** — a known task, known arguments, none missing, none twice; a task may not run itself.
* **move** — a known frame; each direction of the space exactly once; the setpoint dimension
  fits the direction (:func:`setpoint_want`); laws and gains from :data:`LAWS`; a tracking
  direction is a rotation, needs a translation of the mode it tracks and a ``tracked`` frame.
* **until** — measurements only here (``<dir> force|velocity|position|displacement``,
  ``distance``, ``time``); both sides of a comparison of one dimension; ``for`` durations
  constant and positive; a ``fail`` message not empty. A move without ``until``, or whose every
  ``until`` line can never become true, is warned about.
* **units** — a number without a unit where one is needed is a "missing unit" error; ``%`` only
  in ``speed``; ``ramp`` only in setpoints and feedforward.
"""

from __future__ import annotations

from ..errors import CtlSemanticError, CtlUnitError
from ..syntax import ast
from .dimensions import _Dimensions
from .flow import _Flow
from .moves import _Moves
from .names import _Names
from .rules import (BUILTIN_WORLD_SPACE, LAWS, ROBOT, ROBOT_CHOICES, ROTATIONS, SPACES,  # noqa: F401
                    TRANSLATIONS, WORLDS, Checked, Want, _UNIT_CODES, measure_dim, setpoint_want)

__all__ = ["Checked", "check", "Want", "WORLDS", "LAWS", "ROBOT", "SPACES", "TRANSLATIONS",
           "ROTATIONS", "setpoint_want", "measure_dim", "BUILTIN_WORLD_SPACE"]


class _Checker(_Names, _Dimensions, _Moves, _Flow):
    """One pass over a program collecting errors and warnings; one method per node class.

    The rules live by concern in this package's modules: :mod:`.names` (the pass, reports,
    names and scopes), :mod:`.dimensions` (values, units, ranges; world, robot, frames),
    :mod:`.moves` (directions, laws, tracking, until) and :mod:`.flow` (retry, if, let,
    move to); the tables they share are in :mod:`.rules`.
    """


def check(program: ast.Program, text: str = "", path: str = "<input>", *,
          space: str | None = None, overrides: dict[str, str] | None = None) -> Checked:
    """Check ``program``; return it with its warnings or raise every error at once.

    ``overrides``: ``-p name=value`` texts; a param given one is checked with that value in every
    place it reaches (a range, a world's limit), as if the program had been written with it."""
    checker = _Checker(program, text, path, space)
    checker.overrides = dict(overrides or {})
    try:
        checker.run()
    except RecursionError:
        from ..syntax.parser import too_deep
        raise CtlSemanticError(too_deep(path), text) from None
    if checker.errors:
        cls = CtlUnitError if all(d.code in _UNIT_CODES for d in checker.errors) else CtlSemanticError
        raise cls(checker.errors, text)
    return Checked(program, text, path, sorted(checker.warnings, key=lambda d: (d.line, d.col)),
                   dict(checker.param_values), checker.space, checker.directions, checker.world)
