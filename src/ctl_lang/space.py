# space.py - the two spaces a task can live in: planar (x, y, az) and spatial (x, y, z, ax, ay, az)
"""The directions of a space and everything that follows from them.

A world declares its space (DESIGN.md §8); the checker, the compiler, the executor's
measurement slots and the trace columns all read their directions from the :class:`Space` here
rather than spelling them out. Planar is the special case of spatial with ``z``, ``ax`` and
``ay`` left out; its trace columns are kept exactly as they have always been.

Imports nothing heavy: ``ctl check`` uses it.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Optional

__all__ = ["Space", "PLANAR", "SPATIAL", "SPACES", "space_of", "PERPENDICULAR"]

#: The translations perpendicular to each rotation's axis, in right-handed order: a rotation
#: tracks from these two (one in velocity, one in force).
PERPENDICULAR = {"ax": ("y", "z"), "ay": ("z", "x"), "az": ("x", "y")}

_WRENCH = {"x": "fx", "y": "fy", "z": "fz", "ax": "mx", "ay": "my", "az": "mz"}
_TWIST = {"x": "vx", "y": "vy", "z": "vz", "ax": "wx", "ay": "wy", "az": "wz"}


@dataclass(frozen=True)
class Space:
    """One space: its directions, which of them are rotations, and the derived tables."""

    name: str
    directions: tuple[str, ...]

    @property
    def translations(self) -> tuple[str, ...]:
        return tuple(d for d in self.directions if not d.startswith("a"))

    @property
    def rotations(self) -> tuple[str, ...]:
        return tuple(d for d in self.directions if d.startswith("a"))

    @staticmethod
    def is_rotation(direction: str) -> bool:
        return direction.startswith("a")

    def index(self, direction: str) -> int:
        return self.directions.index(direction)

    # ---- measurement slots of the tick loop (runtime/conditions.py) --------------------------
    # S[0] time, S[1] distance, then per direction: force, velocity, position, displacement;
    # then the tracking estimate θ.

    def slot(self, direction: Optional[str], quantity: str) -> int:
        """The slot of ``<direction> <quantity>``, ``time`` or ``distance``; ValueError if none."""
        if quantity == "time":
            return 0
        if quantity == "distance":
            return 1
        try:
            k = ("force", "velocity", "position", "displacement").index(quantity)
            return 2 + k * len(self.directions) + self.directions.index(direction)
        except ValueError:
            raise ValueError(f"no measurement `{direction} {quantity}` in a {self.name} task") from None

    @property
    def slot_theta(self) -> int:
        return 2 + 4 * len(self.directions)

    @property
    def n_slots(self) -> int:
        return self.slot_theta + 1

    # ---- trace columns (runtime/trace.py) -----------------------------------------------------

    @property
    def trace_columns(self) -> tuple[str, ...]:
        """The numeric columns of a trace in this space (DESIGN.md §7)."""
        if self.name == "planar":
            return ("t", "move", "line", "x", "y", "az", "tf_x", "tf_y", "tf_az", "fx", "fy", "mz",
                    "vx", "vy", "wz", "mvx", "mvy", "mwz", "sp_x", "sp_y", "sp_az", "theta",
                    "distance", "cmd_x", "cmd_y", "cmd_az")
        d = self.directions
        return (("t", "move", "line") + d + tuple(f"tf_{k}" for k in d)
                + tuple(_WRENCH[k] for k in d) + tuple(_TWIST[k] for k in d)
                + tuple(f"m{_TWIST[k]}" for k in d) + tuple(f"sp_{k}" for k in d)
                + ("theta", "distance") + tuple(f"cmd_{k}" for k in d)
                + tuple(f"q{i}" for i in range(1, 7)))

    @staticmethod
    def wrench_column(direction: str) -> str:
        return _WRENCH[direction]

    @staticmethod
    def twist_column(direction: str) -> str:
        return _TWIST[direction]


PLANAR = Space("planar", ("x", "y", "az"))
SPATIAL = Space("spatial", ("x", "y", "z", "ax", "ay", "az"))
SPACES = {"planar": PLANAR, "spatial": SPATIAL}


def space_of(name: Optional[str]) -> Space:
    """The :class:`Space` called ``name`` (``planar`` when None)."""
    return SPACES[name or "planar"]
