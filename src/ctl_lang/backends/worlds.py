# worlds.py - the workpieces of the planar world: wall, contour, insertion and TOML world files
"""Geometry of the planar worlds, independent of any physics engine.

A :class:`World` says where the tool starts, what the tool looks like and which polylines make up
the workpiece; :mod:`ctl_lang.backends.pymunk_world` turns that into pymunk bodies and shapes.
This module imports neither pymunk nor numpy, so ``ctl check`` can use :data:`WORLD_PARAMS` to
validate the parameters of a ``world`` statement cheaply.

Conventions (all worlds): units mm, N, s, rad; the tool pose is the pose of the tool tip (the
compliance centre); the tool starts clear of the workpiece with its +y axis pointing at it. A
moving workpiece (``velocity``) moves along the tool's start +y axis, away from the tool when
positive.

Built-in worlds, made by :func:`wall`, :func:`contour` and :func:`insertion`:

``wall``
    a flat surface perpendicular to y at ``y = gap + 2.5`` (a 5 mm stylus starts at the origin,
    so ``gap`` is the free distance; 0 = touching with zero force).
``contour``
    a plate on the +y side whose edge, traced from the tool's start along +x, is straight 200 mm,
    a convex half circle (r 80), a concave one, a convex one, then straight 200 mm (1154 mm).
``insertion``
    a peg (the tool, 30 mm wide) above a hole with 0.1 mm clearance, 40 mm deep, 1.5 mm chamfers.

A user world is a TOML file (``world "path.toml"``), read by :func:`load_world_file`; its format
is described there.
"""

from __future__ import annotations

import math
import re
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Callable, Mapping, NamedTuple, Optional

from ..errors import CtlRuntimeError, Diagnostic
from ..units import (ANGLE, DIMENSIONLESS, FORCE, LENGTH, STIFFNESS_LINEAR, TIME, VELOCITY, Dim,
                     UnknownUnit, describe, format_quantity, unit_info)
from .base import BackendError, Pose

__all__ = ["ParamSpec", "WORLD_PARAMS", "ToolShape", "World", "WallWorld", "ContourWorld",
           "InsertionWorld", "WorldError", "wall", "contour", "insertion", "build_world",
           "load_world_file", "BUILTIN_WORLDS", "STYLUS_RADIUS"]

Point = tuple[float, float]

STYLUS_RADIUS = 2.5  # mm: the 5 mm stylus of the wall and contour worlds
ARC_STEP = math.radians(1.0)  # longest arc piece: arcs become straight pieces of at most 1 degree
CONTOUR_RADIUS_MAX = 1000.0  # mm: the contour world's arcs, more than STYLUS_RADIUS and at most this
INSERTION_TILT_MAX = math.radians(30.0)  # rad: the insertion world's start tilt, |tilt| below this
INSERTION3D_TILT_MAX = math.radians(20.0)  # rad: insertion3d's start tilt about x and about y, below this


class WorldError(CtlRuntimeError, BackendError):
    """A world could not be built: unknown world or parameter, bad value, broken world file.

    It is both a :class:`~ctl_lang.errors.CtlError` (rendered ``file:line:col: message`` for a
    person) and a :class:`~ctl_lang.backends.base.BackendError` (what a backend raises).
    """


# ---- parameters ------------------------------------------------------------------------------

class ParamSpec(NamedTuple):
    """One world parameter: its dimension, default (canonical units) and meaning.

    ``size`` > 1: the parameter is written as a tuple, ``tilt = (2 deg, -1.5 deg)``, and its
    value is a tuple of that many numbers (a single value stands for ``(value, 0, ...)``).
    """

    dim: Dim
    default: Any
    doc: str
    size: int = 1


_COMMON = {
    "friction": ParamSpec(DIMENSIONLESS, 0.0, "Coulomb friction coefficient of the tool-workpiece contact"),
    "disturbance": ParamSpec(FORCE, 0.0, "actuation disturbance force along the tool's start +y (paper eq. 19)"),
    "disturbance_at": ParamSpec(TIME, 0.0, "time at which the actuation disturbance steps on"),
    "servo_stiffness": ParamSpec(STIFFNESS_LINEAR, 100.0,
                                 "position servo stiffness k_pp: a disturbance F shifts the loop by F/k_pp"),
}
_MOVING = {"velocity": ParamSpec(VELOCITY, 0.0, "workpiece velocity along the tool's start +y (away when > 0)")}

#: Parameters of each world (``file`` is any user world); the checker may use this table.
WORLD_PARAMS: dict[str, dict[str, ParamSpec]] = {
    "wall": {**_COMMON, **_MOVING,
             "gap": ParamSpec(LENGTH, 10.0, "start distance between stylus and wall (0 = touching)")},
    "contour": {**_COMMON, **_MOVING,
                "gap": ParamSpec(LENGTH, 5.0, "start distance between stylus and edge"),
                "radius": ParamSpec(LENGTH, 80.0, "radius of the three half circles of the edge")},
    "insertion": {**_COMMON,
                  "friction": ParamSpec(DIMENSIONLESS, 0.1, "Coulomb friction coefficient peg-hole"),
                  "tilt": ParamSpec(ANGLE, 0.0, "start angle of the peg against the hole axis"),
                  "offset": ParamSpec(LENGTH, 0.0, "sideways start offset of the peg tip from the hole axis"),
                  "clearance": ParamSpec(LENGTH, 0.1, "hole width minus peg width"),
                  "peg_width": ParamSpec(LENGTH, 30.0, "width of the peg"),
                  "depth": ParamSpec(LENGTH, 40.0, "depth of the hole"),
                  "chamfer": ParamSpec(LENGTH, 1.5, "size of the 45 degree chamfers at the hole mouth"),
                  "gap": ParamSpec(LENGTH, 5.0, "start distance between the lowest peg corner and the surface")},
    "file": {**_COMMON, **_MOVING},
    # spatial worlds (DESIGN.md §8), simulated by the MuJoCo backend (backends/mujoco_world.py)
    "wall3d": {"friction": _COMMON["friction"],
               "velocity": ParamSpec(VELOCITY, 0.0, "table velocity along the tool's start +z (away when > 0)"),
               "gap": ParamSpec(LENGTH, 10.0, "start distance between the tool tip and the table (0 = touching)")},
    "contour3d": {"friction": _COMMON["friction"],
                  "gap": ParamSpec(LENGTH, 5.0, "start distance between the stylus and the plate's edge (+y)"),
                  "table_gap": ParamSpec(LENGTH, 5.0, "start distance between the stylus and the table (+z)")},
    "insertion3d": {"friction": ParamSpec(DIMENSIONLESS, 0.1, "Coulomb friction coefficient peg-hole"),
                    "tilt": ParamSpec(ANGLE, (0.0, 0.0), "start tilt of the peg about x and about y", size=2),
                    "offset": ParamSpec(LENGTH, (0.0, 0.0), "start offset of the peg tip from the hole axis in x and y",
                                        size=2),
                    "clearance": ParamSpec(LENGTH, 0.1, "hole diameter minus peg diameter"),
                    "peg_width": ParamSpec(LENGTH, 30.0, "diameter of the peg"),
                    "depth": ParamSpec(LENGTH, 40.0, "depth of the hole"),
                    "chamfer": ParamSpec(LENGTH, 1.5, "size of the 45 degree chamfer at the hole mouth"),
                    "gap": ParamSpec(LENGTH, 5.0, "start distance between the peg tip and the hole mouth (+z)")},
}

#: The space of each built-in world; a world file is spatial when it is MJCF (``.xml``).
WORLD_SPACE: dict[str, str] = {name: ("spatial" if name.endswith("3d") else "planar")
                               for name in WORLD_PARAMS}


def world_space(name: Optional[str] = None, path: Optional[str] = None) -> str:
    """``planar`` or ``spatial``: the space of a built-in world or a world file."""
    if path:
        return "spatial" if str(path).lower().endswith(".xml") else "planar"
    return WORLD_SPACE.get(name or "wall", "planar")


def _resolve_params(world: str, given: Mapping[str, float], where: str) -> dict[str, float]:
    """Defaults filled in; an unknown parameter is an error naming the known ones."""
    specs = WORLD_PARAMS[world]
    unknown = sorted(set(given) - set(specs))
    if unknown:
        raise WorldError(Diagnostic(
            f"the {where} has no parameter `{unknown[0]}`", file=where if world == "file" else "<world>",
            hint="its parameters are " + ", ".join(sorted(specs))))
    out = {name: spec.default for name, spec in specs.items()}
    for name, value in given.items():
        value = float(value)
        if not math.isfinite(value):
            raise WorldError(f"world parameter `{name}` must be finite, got {value}")
        out[name] = value
    if out["friction"] < 0:
        raise WorldError(f"world parameter `friction` must be >= 0, got {out['friction']:g}")
    if out["servo_stiffness"] <= 0:
        raise WorldError(f"world parameter `servo_stiffness` must be > 0 N/mm, got {out['servo_stiffness']:g}")
    return out


# ---- shapes and worlds -----------------------------------------------------------------------

@dataclass(frozen=True)
class ToolShape:
    """The tool in tool coordinates: the tip (compliance centre) at the origin, +y forward.

    ``kind`` is ``circle`` (``radius``, centred on the tip) or ``polygon`` (convex ``points``;
    ``radius`` rounds its corners without changing its size).
    """

    kind: str
    radius: float = 0.0
    points: tuple[Point, ...] = ()

    def outline(self, pose: Pose, n: int = 48) -> list[Point]:
        """The tool's outline in world coordinates at ``pose`` (closed, for plotting)."""
        c, s = math.cos(pose.az), math.sin(pose.az)
        if self.kind == "circle":
            local = [(self.radius * math.cos(2 * math.pi * i / n), self.radius * math.sin(2 * math.pi * i / n))
                     for i in range(n + 1)]
        else:
            local = list(self.points) + [self.points[0]]
        return [(pose.x + c * x - s * y, pose.y + s * x + c * y) for x, y in local]


@dataclass(frozen=True)
class World:
    """A planar world: the tool's start pose and shape, and the workpiece as polylines.

    ``chains`` are polylines in world coordinates (a chain whose last point equals its first is
    closed); ``params`` holds every parameter with defaults filled in (canonical units).
    ``discs`` are solid circles ``(centre, radius)``: a physics engine may model a convex arc by
    one exactly instead of by straight pieces (see :meth:`collision_chains`). ``disc_sweeps``, if
    given, holds one ``(angle0, sweep)`` per disc: the part of its rim that is workpiece edge
    (the rest lies inside the workpiece), so that an engine may let the disc act only there and
    hand the tool over to the neighbouring pieces exactly where they join. ``hollows`` are the
    concave arcs ``(centre, radius, angle0, sweep)`` (the material lies outside the circle, over
    the polar angles ``angle0 .. angle0 + sweep``): an engine may keep a round tool inside such a
    circle exactly, or collide with :meth:`hollow_chains`, their straight pieces.
    """

    name: str
    start: Pose
    tool: ToolShape
    chains: tuple[tuple[Point, ...], ...]
    params: Mapping[str, float] = field(default_factory=dict)
    source: Optional[str] = None  # the TOML file of a user world
    discs: tuple[tuple[Point, float], ...] = ()
    # how far shapes may overlap before contacts push them apart (mm): room for a tool sliding
    # round a curve, whose straight steps drift it outwards, to stay in contact
    contact_slop: float = 0.05
    solid_chains: Optional[tuple[tuple[Point, ...], ...]] = None
    hollows: tuple[tuple[Point, float, float, float], ...] = ()
    disc_sweeps: tuple[tuple[float, float], ...] = ()

    def collision_chains(self) -> tuple[tuple[Point, ...], ...]:
        """The polylines to collide with: ``chains`` less the parts ``discs`` and ``hollows`` stand for."""
        return self.chains if self.solid_chains is None else self.solid_chains

    def hollow_chains(self) -> tuple[tuple[Point, ...], ...]:
        """The ``hollows`` as polylines of pieces of at most ``ARC_STEP``, for an engine that needs them."""
        return tuple(((c[0] + r * math.cos(a0), c[1] + r * math.sin(a0)), *_arc_points(c, r, a0, sweep))
                     for c, r, a0, sweep in self.hollows)

    @property
    def friction(self) -> float:
        return self.params.get("friction", 0.0)

    @property
    def velocity(self) -> float:
        """Workpiece speed along the tool's start +y (0: the workpiece is static)."""
        return self.params.get("velocity", 0.0)

    @property
    def approach_axis(self) -> Point:
        """Unit vector of the tool's start +y axis in world coordinates."""
        return (0.0 - math.sin(self.start.az), math.cos(self.start.az))  # 0.0 - : no -0.0

    def outline(self) -> list[list[Point]]:
        """The workpiece polylines, for plotting."""
        return [list(chain) for chain in self.chains]


@dataclass(frozen=True)
class WallWorld(World):
    """The ``wall`` world: a flat surface at ``y = surface_y`` (at the start; it may move)."""

    surface_y: float = 0.0


class _Piece(NamedTuple):
    """One piece of the contour edge: a line (p0 -> p1) or an arc about ``centre``."""

    kind: str  # line | arc
    s0: float  # arc length at the piece's start
    length: float
    p0: Point
    p1: Point = (0.0, 0.0)
    centre: Point = (0.0, 0.0)
    radius: float = 0.0
    angle0: float = 0.0  # polar angle of the start point about the centre
    sweep: float = 0.0  # signed: > 0 counter-clockwise


@dataclass(frozen=True)
class ContourWorld(World):
    """The ``contour`` world: the traced edge as exact lines and arcs (see :meth:`edge_path`)."""

    pieces: tuple[_Piece, ...] = ()
    radius: float = 80.0

    @property
    def length(self) -> float:
        """Length of the traced edge (mm): 400 + 3*pi*80, about 1154 mm."""
        last = self.pieces[-1]
        return last.s0 + last.length

    def point_at(self, s: float) -> Point:
        """The edge point at arc length ``s`` from the start (clamped to the edge)."""
        s = min(max(s, 0.0), self.length)
        for piece in self.pieces:
            if s <= piece.s0 + piece.length or piece is self.pieces[-1]:
                u = s - piece.s0
                if piece.kind == "line":
                    f = u / piece.length
                    return (piece.p0[0] + f * (piece.p1[0] - piece.p0[0]), piece.p0[1] + f * (piece.p1[1] - piece.p0[1]))
                a = piece.angle0 + math.copysign(u / piece.radius, piece.sweep)
                return (piece.centre[0] + piece.radius * math.cos(a), piece.centre[1] + piece.radius * math.sin(a))
        raise AssertionError("unreachable")

    def edge_path(self, step: float = ARC_STEP) -> list[Point]:
        """Points along the traced edge, arcs sampled every ``step`` radians (for plots and tests)."""
        points = [self.pieces[0].p0]
        for piece in self.pieces:
            if piece.kind == "line":
                points.append(piece.p1)
            else:
                n = max(1, math.ceil(abs(piece.sweep) / step - 1e-9))
                for i in range(1, n + 1):
                    a = piece.angle0 + piece.sweep * i / n
                    points.append((piece.centre[0] + piece.radius * math.cos(a),
                                   piece.centre[1] + piece.radius * math.sin(a)))
        return points

    def nearest(self, point: Point, offset: Point = (0.0, 0.0)) -> tuple[float, float]:
        """``(s, d)``: arc length of the edge point nearest to ``point`` and the distance to it.

        ``offset`` is how far the workpiece has moved (a moving contour).
        """
        px, py = point[0] - offset[0], point[1] - offset[1]
        best = (math.inf, 0.0)
        for piece in self.pieces:
            if piece.kind == "line":
                dx, dy = piece.p1[0] - piece.p0[0], piece.p1[1] - piece.p0[1]
                f = ((px - piece.p0[0]) * dx + (py - piece.p0[1]) * dy) / (dx * dx + dy * dy)
                f = min(max(f, 0.0), 1.0)
                d = math.hypot(px - piece.p0[0] - f * dx, py - piece.p0[1] - f * dy)
                s = piece.s0 + f * piece.length
            else:
                a = math.atan2(py - piece.centre[1], px - piece.centre[0])
                # angle travelled from the start, in the direction of the sweep, in [0, 2*pi)
                u = ((a - piece.angle0) * math.copysign(1.0, piece.sweep)) % (2 * math.pi)
                if u > abs(piece.sweep):  # outside the arc: nearer end point
                    u = abs(piece.sweep) if u - abs(piece.sweep) < 2 * math.pi - u else 0.0
                aa = piece.angle0 + math.copysign(u, piece.sweep)
                d = math.hypot(px - piece.centre[0] - piece.radius * math.cos(aa),
                               py - piece.centre[1] - piece.radius * math.sin(aa))
                s = piece.s0 + u * piece.radius
            if d < best[0]:
                best = (d, s)
        return best[1], best[0]

    def arc_length(self, point: Point, offset: Point = (0.0, 0.0)) -> float:
        """Arc-length position (mm from the start) of the edge point nearest to ``point``."""
        return self.nearest(point, offset)[0]

    def piece_at(self, s: float) -> str:
        """``straight``, ``convex`` or ``concave``: which kind of edge lies at arc length ``s``."""
        for piece in self.pieces:
            if s <= piece.s0 + piece.length:
                break
        if piece.kind == "line":
            return "straight"
        return "convex" if piece.sweep > 0 else "concave"


@dataclass(frozen=True)
class InsertionWorld(World):
    """The ``insertion`` world: hole axis x = 0, mouth at ``y = mouth_y``, depth along +y."""

    mouth_y: float = 0.0
    hole_width: float = 0.0
    hole_depth: float = 0.0

    def depth(self, pose: Pose) -> float:
        """Insertion depth of the peg tip (mm below the mouth; < 0 while above the hole)."""
        return pose.y - self.mouth_y


# ---- built-in worlds -------------------------------------------------------------------------

def _stylus() -> ToolShape:
    return ToolShape("circle", radius=STYLUS_RADIUS)


def wall(**params: float) -> WallWorld:
    """A flat wall perpendicular to y in front of a 5 mm stylus starting at the origin."""
    p = _resolve_params("wall", params, "wall")
    if p["gap"] < 0:
        raise WorldError(f"wall: `gap` must be >= 0 mm, got {p['gap']:g}")
    y = p["gap"] + STYLUS_RADIUS
    # wide enough that sideways motion in 1-D experiments never leaves it
    return WallWorld("wall", Pose(0.0, 0.0, 0.0), _stylus(), (((-2000.0, y), (2000.0, y)),), p, surface_y=y)


def _arc_points(centre: Point, radius: float, angle0: float, sweep: float) -> list[Point]:
    n = max(1, math.ceil(abs(sweep) / ARC_STEP - 1e-9))
    return [(centre[0] + radius * math.cos(angle0 + sweep * i / n), centre[1] + radius * math.sin(angle0 + sweep * i / n))
            for i in range(1, n + 1)]


def contour(**params: float) -> ContourWorld:
    """The contour plate of the paper's experiment (its Fig. 11), traced from the tool's start."""
    p = _resolve_params("contour", params, "contour")
    if p["gap"] < 0:
        raise WorldError(f"contour: `gap` must be >= 0 mm, got {p['gap']:g}")
    if not STYLUS_RADIUS < p["radius"] <= CONTOUR_RADIUS_MAX:
        raise WorldError(f"contour: `radius` must be more than the stylus radius ({STYLUS_RADIUS:g} mm) "
                         f"and at most {CONTOUR_RADIUS_MAX:g} mm, got {p['radius']:g} mm")
    r, straight, margin = p["radius"], 200.0, 150.0
    y0 = p["gap"] + STYLUS_RADIUS
    pieces: list[_Piece] = []
    s = 0.0

    def line(a: Point, b: Point) -> Point:
        nonlocal s
        n = math.hypot(b[0] - a[0], b[1] - a[1])
        pieces.append(_Piece("line", s, n, a, b))
        s += n
        return b

    def arc(start: Point, centre: Point, sweep: float) -> Point:
        nonlocal s
        a0 = math.atan2(start[1] - centre[1], start[0] - centre[0])
        end = (centre[0] + r * math.cos(a0 + sweep), centre[1] + r * math.sin(a0 + sweep))
        pieces.append(_Piece("arc", s, r * abs(sweep), start, end, centre, r, a0, sweep))
        s += r * abs(sweep)
        return end

    # the plate lies on the left of the direction of travel; convex arcs turn left (towards the
    # plate), the concave one turns right
    pt = line((0.0, y0), (straight, y0))
    pt = arc(pt, (straight, y0 + r), math.pi)          # convex, ends heading -x
    pt = arc(pt, (straight, y0 + 3 * r), -math.pi)     # concave, ends heading +x
    pt = arc(pt, (straight, y0 + 5 * r), math.pi)      # convex, ends heading -x
    end = line(pt, (0.0, y0 + 6 * r))
    world = ContourWorld("contour", Pose(0.0, 0.0, 0.0), _stylus(), (), p, pieces=tuple(pieces), radius=r)
    # one closed chain: the traced edge, extended backwards past the start and past the end by a
    # margin, closed along x = -margin far from anything the stylus touches
    chain = [(-margin, y0)] + world.edge_path() + [(-margin, end[1]), (-margin, y0)]
    # For collisions the arcs are exact. The convex ones are discs (their far halves lie inside
    # the plate): a stylus sliding round the corners between straight pieces drifts off them a
    # little at each corner (the step is straight, the path round) and, once clear, falls back
    # with a jolt; a disc has no corners. The concave one is a hollow, the inside of its circle:
    # on straight pieces the stylus centre path has a 1 degree kink at every joint, and each kink
    # is a velocity jolt that rings the tool's spring-damper, so the measured velocity chattered
    # there (about 2 mm/s tick to tick at 10 mm/s) and so did the tracking estimate. A disc
    # stands only for its half of the rim (disc_sweeps): the whole disc reaches a stylus that
    # rides the neighbouring piece a millimetre before the join, at a 1 degree kink.
    convex = [pc for pc in pieces if pc.kind == "arc" and pc.sweep > 0]
    concave = [pc for pc in pieces if pc.kind == "arc" and pc.sweep < 0]
    back = (pt, end, (-margin, end[1]), (-margin, y0), (straight, y0))
    return ContourWorld("contour", Pose(0.0, 0.0, 0.0), _stylus(), (tuple(chain),), p,
                        discs=tuple((pc.centre, r) for pc in convex), solid_chains=(back,),
                        disc_sweeps=tuple((pc.angle0, pc.sweep) for pc in convex),
                        hollows=tuple((pc.centre, r, pc.angle0, pc.sweep) for pc in concave),
                        pieces=tuple(pieces), radius=r)


def insertion(**params: float) -> InsertionWorld:
    """A peg (the tool) above a chamfered hole; the hole axis is x = 0, +y points into the hole."""
    p = _resolve_params("insertion", params, "insertion")
    for name in ("peg_width", "depth"):
        if p[name] <= 0:
            raise WorldError(f"insertion: `{name}` must be > 0 mm, got {p[name]:g}")
    for name in ("clearance", "chamfer", "gap"):
        if p[name] < 0:
            raise WorldError(f"insertion: `{name}` must be >= 0 mm, got {p[name]:g}")
    if abs(p["tilt"]) >= INSERTION_TILT_MAX:
        raise WorldError(f"insertion: `tilt` must be within +-{math.degrees(INSERTION_TILT_MAX):g} deg, got {math.degrees(p['tilt']):g} deg")
    w, depth, ch = p["peg_width"], p["depth"], p["chamfer"]
    hw = 0.5 * (w + p["clearance"])
    mouth = p["gap"]
    far, base = max(150.0, 3 * w), mouth + depth + 50.0
    left = [(-hw - ch, mouth), (-hw, mouth + ch)] if ch > 0 else [(-hw, mouth)]
    right = [(hw, mouth + ch), (hw + ch, mouth)] if ch > 0 else [(hw, mouth)]
    chain = ([(-far, mouth)] + left + [(-hw, mouth + depth), (hw, mouth + depth)] + right
             + [(far, mouth), (far, base), (-far, base), (-far, mouth)])
    # a peg as long as the hole is deep plus a margin, its rounded corners keep contacts smooth
    length = depth + 30.0
    rounding = min(0.2, 0.1 * w)
    points = ((-w / 2, 0.0), (-w / 2, -length), (w / 2, -length), (w / 2, 0.0))
    # start above the hole, the lowest corner of the tilted peg `gap` from the surface
    y_start = -0.5 * w * abs(math.sin(p["tilt"]))
    return InsertionWorld("insertion", Pose(p["offset"], y_start, p["tilt"]),
                          ToolShape("polygon", radius=rounding, points=points), (tuple(chain),), p,
                          contact_slop=max(1e-4, min(0.005, 0.05 * p["clearance"])),  # << clearance
                          mouth_y=mouth, hole_width=2 * hw, hole_depth=depth)


BUILTIN_WORLDS: dict[str, Callable[..., World]] = {"wall": wall, "contour": contour, "insertion": insertion}


def build_world(plan: Any, base_dir: Optional[str] = None) -> World:
    """The :class:`World` a WorldPlan names: built-in by name, or loaded from its TOML file.

    A plan with neither name nor path is the ``wall`` world.
    """
    params = dict(getattr(plan, "params", None) or {})
    path = getattr(plan, "path", None)
    if path:
        file = Path(path)
        if not file.is_absolute() and base_dir:
            file = Path(base_dir) / file
        return load_world_file(str(file), params)
    name = getattr(plan, "name", None) or "wall"
    if name not in BUILTIN_WORLDS:
        raise WorldError(Diagnostic(f"unknown world `{name}`", file="<world>",
                                    hint="the built-in worlds are " + ", ".join(sorted(BUILTIN_WORLDS))
                                    + '; a world file is written `world "path.toml"`'))
    return BUILTIN_WORLDS[name](**params)


# ---- user worlds from TOML -------------------------------------------------------------------

def load_world_file(path: str, params: Optional[Mapping[str, float]] = None) -> World:
    """Read a user world from a TOML file; ``params`` (from the ``world`` statement) override it.

    The format (numbers are canonical: mm, rad, s, N, mm/s; a string with a unit such as
    ``"30 deg"`` or ``"2 cm"`` is converted)::

        name = "step"                      # optional, for messages and plots

        [params]                           # optional defaults of the world parameters
        friction = 0.1                     #   friction, velocity, disturbance, disturbance_at,
                                           #   servo_stiffness

        [start]                            # tool tip start pose (default 0, 0, 0)
        x = 0.0
        y = 0.0
        az = "0 deg"                       # the tool's +y axis should point at the workpiece

        [tool]                             # default: a circle of radius 2.5 (the 5 mm stylus)
        shape = "circle"                   # circle: radius
        radius = 2.5                       # box: width, length (tip = centre of the front face)
                                           # polygon: points (convex, tool coordinates, tip at
                                           #   the origin, +y forward); optional rounding

        [[segment]]                        # a straight piece of workpiece edge
        a = [-100.0, 5.0]
        b = [100.0, 5.0]

        [[polyline]]                       # a chain of straight pieces; closed = true joins
        points = [[0, 5], [50, 5], [60, 0]]   #   the last point to the first

        [[arc]]                            # counter-clockwise from `start` to `end` when
        center = [100.0, 85.0]             #   end > start, clockwise otherwise
        radius = 80.0
        start = "-90 deg"
        end = "90 deg"

        [[box]]                            # a rectangle: center, size = [width, height],
        center = [0.0, 200.0]              #   optional angle
        size = [100.0, 20.0]

        [[polygon]]                        # a closed outline (need not be convex)
        points = [[0, 300], [50, 300], [25, 340]]

        [[path]]                           # turtle style, smooth by construction: from
        start = [-100.0, 5.0]              #   `start` heading `heading`; each step is a
        heading = "0 deg"                  #   straight `line = LENGTH` or an `arc = RADIUS`
        steps = [{ line = 200.0 },         #   turning by `turn` (> 0 to the left)
                 { arc = 20.0, turn = "-30 deg" }]

    Every problem raises :class:`WorldError` naming the file, the line where it can be told, and
    what was wrong.
    """
    text, data = _parsed_world_file(path)
    return _FileReader(path, text).world(data, dict(params or {}))


#: The largest world file read (bytes); 100,000 segments take about 5 MB.
MAX_WORLD_FILE_BYTES = 64 * 1024 * 1024
#: How far from the origin a world file's lengths may reach (mm): 10 km.
MAX_WORLD_LENGTH = 1e7
_parsed_cache: dict = {}


def _parsed_world_file(path: str) -> tuple[str, dict]:
    """The text and parsed TOML of a world file, read once per version of the file (the checker,
    the compiler's predictions and the backend each load it; a large file was parsed 5 times).

    Only a regular file is read (not ``/proc/self/environ``, a device or a FIFO), at most
    :data:`MAX_WORLD_FILE_BYTES`; errors about the file never show its lines, so a file that is
    not a world cannot leak what it holds through an error message.
    """
    import os
    import stat

    try:
        info = os.stat(path)
    except FileNotFoundError:
        raise WorldError(Diagnostic(f"no such world file: {path}", file=path,
                                    hint="a relative path is read from the program's folder")) from None
    except OSError as exc:
        raise WorldError(Diagnostic(f"cannot read the world file: {exc.strerror or exc}", file=path)) from None
    real = os.path.realpath(path)
    # /proc and /sys files pass for regular ones (/proc/self/environ holds the environment)
    if not stat.S_ISREG(info.st_mode) or real.startswith(("/proc/", "/sys/", "/dev/")):
        raise WorldError(Diagnostic("a world file must be a regular file (not a folder, device or pipe)",
                                    file=path))
    if info.st_size > MAX_WORLD_FILE_BYTES:
        raise WorldError(Diagnostic(f"the world file is larger than {MAX_WORLD_FILE_BYTES >> 20} MB", file=path))
    key = (real, info.st_mtime_ns, info.st_size)
    if key not in _parsed_cache:
        _parsed_cache.clear()  # one file at a time is all a run needs
        _parsed_cache[key] = _read_world_toml(path)
    return _parsed_cache[key]


def _read_world_toml(path: str) -> tuple[str, dict]:
    import tomllib

    try:
        with open(path, "rb") as f:
            raw = f.read(MAX_WORLD_FILE_BYTES + 1)
        text = raw.decode("utf-8")
    except OSError as exc:
        raise WorldError(Diagnostic(f"cannot read the world file: {exc.strerror or exc}", file=path)) from None
    except UnicodeDecodeError as exc:
        line = raw.count(b"\n", 0, exc.start) + 1
        raise WorldError(Diagnostic(f"the world file is not UTF-8 text (line {line})", line, 1, path)) from None
    try:
        data = tomllib.loads(text)
    except RecursionError:
        raise WorldError(Diagnostic("the world file is nested too deeply to be read", file=path)) from None
    except tomllib.TOMLDecodeError as exc:
        message = str(exc)
        where = re.search(r"\(at line (\d+), column (\d+)\)", message)
        line, col = (int(where.group(1)), int(where.group(2))) if where else (0, 0)
        if "(at end of document)" in message and text:
            lines = text.splitlines()
            line, col = len(lines), len(lines[-1]) + 1
        message = re.sub(r"\s*\(at (line \d+, column \d+|end of document)\)", "", message)
        raise WorldError(Diagnostic(f"not valid TOML: {message}", line, col, path,
                                    hint="see the world file format in the README (Worlds)")) from None
    return text, data


_PIECES = ("segment", "polyline", "arc", "box", "polygon", "path")


def _short_repr(raw: Any, limit: int = 40) -> str:
    text = repr(raw)
    return text if len(text) <= limit else text[:limit - 1] + "…"


class _FileReader:
    """Validates a parsed world file; errors name the file, the line and what was wrong."""

    def __init__(self, path: str, text: str):
        self.path, self.text = path, text
        self.lines = text.splitlines()

    # -- error reporting

    def _line_of(self, table: Optional[str], index: int, key: Optional[str]) -> tuple[int, int]:
        """Best-effort line and column of ``key`` in the ``index``-th ``[table]``/``[[table]]``."""
        start, end = 0, len(self.lines)
        if table is None and key is None:
            return 0, 0  # about the whole file
        if table is not None:
            header = re.compile(r"^\s*\[\[?\s*" + re.escape(table) + r"\s*\]\]?\s*(#.*)?$")
            found = [i for i, ln in enumerate(self.lines) if header.match(ln)]
            if index < len(found):
                start = found[index]
                nxt = [i for i, ln in enumerate(self.lines) if i > start and re.match(r"^\s*\[", ln)]
                end = nxt[0] if nxt else len(self.lines)
            elif key is None:
                return 0, 0
        if key is None:
            return start + 1, 1
        pattern = re.compile(r"^(\s*)" + re.escape(key) + r"\s*=")
        for i in range(start, end):
            m = pattern.match(self.lines[i])
            if m:
                return i + 1, len(m.group(1)) + 1
        return (start + 1, 1) if table is not None else (0, 0)

    def fail(self, message: str, table: Optional[str] = None, index: int = 0, key: Optional[str] = None,
             hint: Optional[str] = None) -> None:
        line, col = self._line_of(table, index, key)
        # no source text: the place is named by line and column, the file's lines are not shown
        raise WorldError(Diagnostic(message, line, col, self.path, hint))

    @staticmethod
    def _name(table: Optional[str], index: int, key: Optional[str] = None) -> str:
        where = f"[[{table}]] #{index + 1}" if table in _PIECES else (f"[{table}]" if table else "the file")
        return f"`{key}` in {where}" if key else where

    # -- values

    def number(self, tbl: dict, key: str, dim: Dim, table: Optional[str], index: int = 0,
               default: Optional[float] = None, positive: bool = False) -> float:
        if key not in tbl:
            if default is None:
                self.fail(f"{self._name(table, index)} needs `{key}` ({describe(dim)})", table, index)
            return default
        value = self._quantity(tbl[key], dim, table, index, key)
        if positive and value <= 0:
            self.fail(f"{self._name(table, index, key)} must be > 0, got {format_quantity(value, dim)}",
                      table, index, key)
        return value

    def _quantity(self, raw: Any, dim: Dim, table: Optional[str], index: int, key: str) -> float:
        name = self._name(table, index, key)
        if isinstance(raw, bool) or not isinstance(raw, (int, float, str)):
            self.fail(f"{name} must be a number, got {type(raw).__name__} {_short_repr(raw)}", table, index, key)
        if isinstance(raw, str):
            m = re.fullmatch(r"\s*([-+]?(?:\d+\.?\d*|\.\d+)(?:[eE][-+]?\d+)?)\s*(.*?)\s*", raw)
            if not m:
                self.fail(f"{name}: cannot read `{raw}` as a number with a unit", table, index, key,
                          hint='write e.g. 30 or "30 deg"')
            try:
                info = unit_info(m.group(2) or None)
            except UnknownUnit:
                self.fail(f"{name}: unknown unit `{m.group(2)}`", table, index, key)
            if info.dim != dim:
                self.fail(f"{name} must be {describe(dim)}, got {describe(info.dim)}", table, index, key)
            value = float(m.group(1)) * info.factor
        else:
            value = float(raw)
        if not math.isfinite(value):
            self.fail(f"{name} must be finite, got {_short_repr(raw)}", table, index, key)
        if dim == LENGTH and abs(value) > MAX_WORLD_LENGTH:
            self.fail(f"{name} is {value:g} mm, beyond the {MAX_WORLD_LENGTH / 1e6:g} km a world may reach",
                      table, index, key)
        if dim == ANGLE and abs(value) > 4.0 * math.pi:
            # an arc of 36,000,000 deg would be drawn as 10^7 points (2.8 GB, then MemoryError)
            self.fail(f"{name} is {math.degrees(value):g} deg; an angle here is at most 720 deg",
                      table, index, key)
        return value

    def point(self, tbl: dict, key: str, table: str, index: int, default: Optional[Point] = None) -> Point:
        if key not in tbl:
            if default is None:
                self.fail(f"{self._name(table, index)} needs `{key}` (a point [x, y] in mm)", table, index)
            return default
        return self._point(tbl[key], table, index, key)

    def _point(self, raw: Any, table: str, index: int, key: str) -> Point:
        if not isinstance(raw, list) or len(raw) != 2:
            self.fail(f"{self._name(table, index, key)} must be a point [x, y] in mm, got {_short_repr(raw)}", table, index, key)
        return (self._quantity(raw[0], LENGTH, table, index, key), self._quantity(raw[1], LENGTH, table, index, key))

    def points(self, tbl: dict, key: str, table: str, index: int, at_least: int) -> list[Point]:
        raw = tbl.get(key)
        if not isinstance(raw, list) or len(raw) < at_least:
            self.fail(f"{self._name(table, index, key)} must be a list of at least {at_least} points [[x, y], ...]",
                      table, index, key if key in tbl else None)
        pts = [self._point(p, table, index, key) for p in raw]
        for a, b in zip(pts, pts[1:]):
            if a == b:
                self.fail(f"{self._name(table, index, key)} repeats the point {list(a)}", table, index, key)
        return pts

    def keys(self, tbl: Any, allowed: tuple[str, ...], table: Optional[str], index: int = 0) -> dict:
        if not isinstance(tbl, dict):
            self.fail(f"{self._name(table, index)} must be a table", table, index)
        for key in tbl:
            if key not in allowed:
                self.fail(f"{self._name(table, index)} has an unknown key `{key}`", table, index, key,
                          hint="allowed here: " + ", ".join(allowed))
        return tbl

    # -- the file

    def world(self, data: dict, overrides: dict) -> World:
        self.keys(data, ("name", "description", "params", "start", "tool") + _PIECES, None)
        name = data.get("name", Path(self.path).stem)
        if not isinstance(name, str):
            self.fail("`name` must be a string", None, 0, "name")
        params: dict[str, float] = {}
        raw_params = self.keys(data.get("params", {}), tuple(WORLD_PARAMS["file"]), "params")
        for key in raw_params:
            params[key] = self.number(raw_params, key, WORLD_PARAMS["file"][key].dim, "params")
        params.update(overrides)
        params = _resolve_params("file", params, self.path)
        start_tbl = self.keys(data.get("start", {}), ("x", "y", "az"), "start")
        start = Pose(self.number(start_tbl, "x", LENGTH, "start", default=0.0),
                     self.number(start_tbl, "y", LENGTH, "start", default=0.0),
                     self.number(start_tbl, "az", ANGLE, "start", default=0.0))
        tool = self.tool(data.get("tool", {"shape": "circle", "radius": STYLUS_RADIUS}))
        chains: list[tuple[Point, ...]] = []
        for kind in _PIECES:
            items = data.get(kind, [])
            if isinstance(items, dict):
                self.fail(f"write `[[{kind}]]` (an array of tables), not `[{kind}]`", kind, 0,
                          hint=f"each [[{kind}]] table adds one {kind}")
            if not isinstance(items, list):
                self.fail(f"`{kind}` must be an array of tables `[[{kind}]]`", None, 0, kind)
            for i, tbl in enumerate(items):
                chains.append(tuple(getattr(self, "piece_" + kind)(tbl, i)))
        if not chains:
            self.fail("the world has no workpiece", hint="add a [[segment]], [[arc]], [[box]], [[polygon]], "
                      "[[polyline]] or [[path]] table")
        return World(name, start, tool, tuple(chains), params, source=self.path)

    def tool(self, raw: Any) -> ToolShape:
        tbl = self.keys(raw, ("shape", "radius", "width", "length", "points", "rounding"), "tool")
        shape = tbl.get("shape", "circle")
        if shape == "circle":
            self.keys(tbl, ("shape", "radius"), "tool")
            return ToolShape("circle", radius=self.number(tbl, "radius", LENGTH, "tool", positive=True))
        if shape == "box":
            self.keys(tbl, ("shape", "width", "length", "rounding"), "tool")
            w = self.number(tbl, "width", LENGTH, "tool", positive=True)
            n = self.number(tbl, "length", LENGTH, "tool", positive=True)
            pts: list[Point] = [(-w / 2, 0.0), (-w / 2, -n), (w / 2, -n), (w / 2, 0.0)]
        elif shape == "polygon":
            self.keys(tbl, ("shape", "points", "rounding"), "tool")
            pts = self.points(tbl, "points", "tool", 0, 3)
            if not _convex(pts):
                self.fail("the tool polygon must be convex (and not degenerate)", "tool", 0, "points",
                          hint="split a concave tool into a convex outline, or use a box")
        else:
            self.fail(f"unknown tool shape `{shape}`", "tool", 0, "shape", hint="use circle, box or polygon")
        rounding = self.number(tbl, "rounding", LENGTH, "tool", default=0.0)
        if rounding < 0:
            self.fail("`rounding` in [tool] must be >= 0", "tool", 0, "rounding")
        return ToolShape("polygon", radius=rounding, points=tuple(pts))

    def piece_segment(self, tbl: Any, i: int) -> list[Point]:
        self.keys(tbl, ("a", "b"), "segment", i)
        a, b = self.point(tbl, "a", "segment", i), self.point(tbl, "b", "segment", i)
        if a == b:
            self.fail(f"[[segment]] #{i + 1} has zero length", "segment", i, "b")
        return [a, b]

    def piece_polyline(self, tbl: Any, i: int) -> list[Point]:
        self.keys(tbl, ("points", "closed"), "polyline", i)
        pts = self.points(tbl, "points", "polyline", i, 2)
        closed = tbl.get("closed", False)
        if not isinstance(closed, bool):
            self.fail("`closed` in [[polyline]] must be true or false", "polyline", i, "closed")
        return pts + [pts[0]] if closed and pts[-1] != pts[0] else pts

    def piece_arc(self, tbl: Any, i: int) -> list[Point]:
        self.keys(tbl, ("center", "radius", "start", "end"), "arc", i)
        c = self.point(tbl, "center", "arc", i)
        r = self.number(tbl, "radius", LENGTH, "arc", i, positive=True)
        a0 = self.number(tbl, "start", ANGLE, "arc", i)
        a1 = self.number(tbl, "end", ANGLE, "arc", i)
        if a0 == a1 or abs(a1 - a0) > 2 * math.pi + 1e-9:
            self.fail(f"[[arc]] #{i + 1}: `end` must differ from `start` by at most 360 deg", "arc", i, "end")
        return [(c[0] + r * math.cos(a0), c[1] + r * math.sin(a0))] + _arc_points(c, r, a0, a1 - a0)

    def piece_box(self, tbl: Any, i: int) -> list[Point]:
        self.keys(tbl, ("center", "size", "angle"), "box", i)
        c = self.point(tbl, "center", "box", i)
        raw = tbl.get("size")
        if not isinstance(raw, list) or len(raw) != 2:
            self.fail(f"[[box]] #{i + 1} needs `size = [width, height]` in mm", "box", i, "size" if "size" in tbl else None)
        w, h = (self._quantity(v, LENGTH, "box", i, "size") for v in raw)
        if w <= 0 or h <= 0:
            self.fail(f"`size` in [[box]] #{i + 1} must be positive, got {_short_repr(raw)}", "box", i, "size")
        a = self.number(tbl, "angle", ANGLE, "box", i, default=0.0)
        ca, sa = math.cos(a), math.sin(a)
        corners = [(-w / 2, -h / 2), (w / 2, -h / 2), (w / 2, h / 2), (-w / 2, h / 2), (-w / 2, -h / 2)]
        return [(c[0] + ca * x - sa * y, c[1] + sa * x + ca * y) for x, y in corners]

    def piece_polygon(self, tbl: Any, i: int) -> list[Point]:
        self.keys(tbl, ("points",), "polygon", i)
        pts = self.points(tbl, "points", "polygon", i, 3)
        return pts + [pts[0]] if pts[-1] != pts[0] else pts

    def piece_path(self, tbl: Any, i: int) -> list[Point]:
        self.keys(tbl, ("start", "heading", "steps"), "path", i)
        x, y = self.point(tbl, "start", "path", i)
        heading = self.number(tbl, "heading", ANGLE, "path", i, default=0.0)
        steps = tbl.get("steps")
        if not isinstance(steps, list) or not steps:
            self.fail(f"[[path]] #{i + 1} needs `steps`, a list like [{{ line = 100 }}, {{ arc = 20, turn = \"90 deg\" }}]",
                      "path", i, "steps" if "steps" in tbl else None)
        pts: list[Point] = [(x, y)]
        for step in steps:
            if not isinstance(step, dict) or not ({"line"} == set(step) or {"arc", "turn"} == set(step)):
                self.fail(f"[[path]] #{i + 1}: each step is {{ line = LENGTH }} or {{ arc = RADIUS, turn = ANGLE }}, "
                          f"got {step!r}", "path", i, "steps")
            if "line" in step:
                n = self._quantity(step["line"], LENGTH, "path", i, "steps")
                if n <= 0:
                    self.fail(f"[[path]] #{i + 1}: a line step must be longer than 0 mm", "path", i, "steps")
                x, y = x + n * math.cos(heading), y + n * math.sin(heading)
                pts.append((x, y))
            else:
                r = self._quantity(step["arc"], LENGTH, "path", i, "steps")
                turn = self._quantity(step["turn"], ANGLE, "path", i, "steps")
                if r <= 0 or turn == 0 or abs(turn) > 2.0 * math.pi + 1e-9:
                    self.fail(f"[[path]] #{i + 1}: an arc step needs a radius > 0 and a turn != 0 of at most 360 deg",
                              "path", i, "steps")
                side = math.copysign(1.0, turn)  # centre on the left for a left turn
                c = (x - side * r * math.sin(heading), y + side * r * math.cos(heading))
                a0 = math.atan2(y - c[1], x - c[0])
                arc = _arc_points(c, r, a0, turn)
                pts.extend(arc)
                x, y = arc[-1]
                heading += turn
        return pts


def _convex(pts: list[Point]) -> bool:
    """Whether the polygon (in order, either orientation) is strictly convex."""
    n = len(pts)
    signs = set()
    for k in range(n):
        (ax, ay), (bx, by), (cx, cy) = pts[k], pts[(k + 1) % n], pts[(k + 2) % n]
        cross = (bx - ax) * (cy - by) - (by - ay) * (cx - bx)
        if abs(cross) < 1e-12:
            return False
        signs.add(cross > 0)
    return len(signs) == 1
