# mujoco_scenes.py - the workpieces of the spatial worlds as MJCF, and MJCF user worlds
"""The spatial worlds' workpieces (DESIGN.md §8) as MJCF, built here, nothing downloaded.

Each builder returns a :class:`Scene`: the MJCF elements of the workpieces (``<worldbody>``
children and ``<asset>`` children, in metres), the tool that touches them, and what a plot or a
test needs (an outline, the insertion hole's frame). The robot, the compliant wrist and the
tool are added by :mod:`ctl_lang.backends.mujoco_world`.

Frames: the scene is written in the protocol's world frame W, which is the tool's start frame:
the tool tip starts at the origin with its axes along W; +z points at the table (``wall3d``,
``contour3d``) or into the hole (``insertion3d``), +y at the contour plate's edge. Lengths are in
mm at the builders' arguments and in m in the MJCF.

This module imports neither mujoco nor numpy (plain strings and ``xml.etree``), so that building a
scene can be tested cheaply.
"""

from __future__ import annotations

import math
import os
import xml.etree.ElementTree as ET
from dataclasses import dataclass, field
from typing import Mapping, Optional

from .base import BackendError
from .worlds import INSERTION3D_TILT_MAX, STYLUS_RADIUS, WORLD_PARAMS, contour

__all__ = ["Scene", "ToolGeom", "build_scene", "world_params", "wall3d", "contour3d", "insertion3d",
           "user_scene"]

MM = 1e-3  # m per mm
TABLE_HALF = 0.6  # m: half the side of the tables
CONTACT_CLASS = "workpiece"  # the <default> class the built-in workpieces' geoms use


@dataclass(frozen=True)
class ToolGeom:
    """The tool's shape in tool axes, tip at the origin: a ``sphere`` stylus or a ``box`` peg.

    ``size`` is in mm: (radius,) for the sphere; (half width x, half width y, length) for the
    box peg, which reaches from the tip back along -z (towards the flange).
    """

    kind: str
    size: tuple[float, ...]

    def mjcf(self, friction: float) -> str:
        """The tool's ``<geom>`` (in the tool body, whose origin is the tip)."""
        common = f'name="tool_geom" class="tool" friction="{friction:g} 0.005 0.0001"'
        if self.kind == "sphere":
            return f'<geom {common} type="sphere" size="{self.size[0] * MM:.9g}"/>'
        hx, hy, length = self.size
        return (f'<geom {common} type="box" size="{hx * MM:.9g} {hy * MM:.9g} {length / 2 * MM:.9g}" '
                f'pos="0 0 {-length / 2 * MM:.9g}"/>')


@dataclass(frozen=True)
class Scene:
    """The workpieces of one world and what the backend and plots need to know about them.

    ``bodies``/``assets`` are MJCF fragments; ``moving`` names the body (with a slide joint
    ``<name>_slide`` along ``moving_axis``) that moves at ``velocity`` mm/s; ``outline`` holds
    polylines in mm (tool start frame) for plots; ``hole`` is the insertion hole's frame
    ``(rotation row-major 3x3, mouth centre mm)`` in W, its +z into the hole.
    """

    name: str
    bodies: str
    tool: ToolGeom
    friction: float
    assets: str = ""
    params: Mapping[str, object] = field(default_factory=dict)
    moving: Optional[str] = None
    moving_axis: tuple[float, float, float] = (0.0, 0.0, 1.0)
    velocity: float = 0.0  # mm/s
    outline: tuple[tuple[tuple[float, ...], ...], ...] = ()
    hole: Optional[tuple[tuple[float, ...], tuple[float, float, float]]] = None
    hole_depth: float = 0.0  # mm
    # what a plot draws (runtime/plot3d.py): polylines in mm of the start frame, seen from
    # above ((x, y) points) and from the side ((x, z) points)
    top: tuple[tuple[tuple[float, float], ...], ...] = ()
    side: tuple[tuple[tuple[float, float], ...], ...] = ()
    # concave arcs held exactly: <tendon> children (a limited spatial tendon from the arc's
    # centre to the tool's "tip" site each), and per tendon (name, centre x, y, radius, start
    # angle, sweep) in mm and rad, so the backend lets each act only over its own arc
    tendons: str = ""
    hollows: tuple[tuple, ...] = ()
    # the user file's own <option>, <default>, <asset>, ... (a whole parsed MJCF), or None
    user_root: Optional[ET.Element] = None


# ---- parameters -----------------------------------------------------------------------------

def world_params(name: str, given: Mapping[str, object]) -> dict[str, object]:
    """The world's parameters with defaults from :data:`WORLD_PARAMS`; unknown names are errors."""
    specs = WORLD_PARAMS[name]
    unknown = sorted(set(given) - set(specs))
    if unknown:
        raise BackendError(f"the {name} world has no parameter `{unknown[0]}` "
                           f"(its parameters are {', '.join(sorted(specs))})")
    out: dict[str, object] = {}
    for key, spec in specs.items():
        value = given.get(key, spec.default)
        if spec.size > 1:
            values = tuple(value) if isinstance(value, (tuple, list)) else (value,) + (0.0,) * (spec.size - 1)
            if len(values) != spec.size:
                raise BackendError(f"world parameter `{key}` takes {spec.size} values, got {len(values)}")
            value = tuple(_finite(key, v) for v in values)
        else:
            value = _finite(key, value)
        out[key] = value
    if out.get("friction", 0.0) < 0:
        raise BackendError(f"world parameter `friction` must be >= 0, got {out['friction']:g}")
    return out


def _finite(key: str, value: object) -> float:
    try:
        number = float(value)  # type: ignore[arg-type]
    except (TypeError, ValueError):
        raise BackendError(f"world parameter `{key}` must be a number, got {value!r}") from None
    if not math.isfinite(number):
        raise BackendError(f"world parameter `{key}` must be finite, got {number}")
    return number


def _box(name: str, centre, half, quat=None, cls: str = CONTACT_CLASS) -> str:
    """A ``<geom type="box">``; ``centre`` and ``half`` in mm."""
    q = f' quat="{" ".join(f"{v:.12g}" for v in quat)}"' if quat is not None else ""
    return (f'<geom name="{name}" class="{cls}" type="box" pos="{_m(centre)}" size="{_m(half)}"{q}/>')


def _m(values) -> str:
    return " ".join(f"{v * MM:.9g}" for v in values)


def _zquat(angle: float) -> tuple[float, float, float, float]:
    return (math.cos(angle / 2), 0.0, 0.0, math.sin(angle / 2))


# ---- wall3d ---------------------------------------------------------------------------------

def wall3d(params: Mapping[str, object]) -> Scene:
    """A table under the tool: its surface ``gap`` beyond the stylus along +z, moving at ``velocity``."""
    p = world_params("wall3d", params)
    if p["gap"] < 0:
        raise BackendError(f"wall3d: `gap` must be >= 0 mm, got {p['gap']:g}")
    surface = p["gap"] + STYLUS_RADIUS
    half = TABLE_HALF / MM
    table = _box("table", (0.0, 0.0, surface + 10.0), (half, half, 10.0))
    bodies = (f'<body name="table" pos="0 0 0" gravcomp="1">'
              f'<joint name="table_slide" type="slide" axis="0 0 1" armature="1e6" damping="0"/>'
              f'<inertial pos="0 0 0" mass="1" diaginertia="1 1 1"/>{table}</body>')
    outline = (((-100.0, 0.0, surface), (100.0, 0.0, surface)),)
    return Scene("wall3d", bodies, ToolGeom("sphere", (STYLUS_RADIUS,)), p["friction"], params=p,
                 moving="table", velocity=p["velocity"], outline=outline,
                 side=(((-100.0, surface), (100.0, surface)),))


# ---- contour3d ------------------------------------------------------------------------------

def contour3d(params: Mapping[str, object]) -> Scene:
    """The planar contour plate (worlds.contour) standing on a table, a stylus pressing on both.

    The edge: straights are box faces, the convex half circles are cylinders (exact). The concave
    one is exact too: a spatial tendon from the arc's centre to the stylus centre, limited to
    ``R - r``, one-sided like a contact (the backend switches it on only over its own arc). A
    tendon limit has no friction, so the concave arc is frictionless whatever ``friction`` says
    (boxes tangent to the arc every half degree, tried first, jolted the light stylus at each
    facet: with friction 0.1 its measured speed rippled by 6 mm/s std at 10 mm/s; docs/mujoco.md).
    The plate stands on the table and reaches 20 mm above the stylus centre; the table's surface
    is ``table_gap`` beyond the stylus along +z.
    """
    p = world_params("contour3d", params)
    for key in ("gap", "table_gap"):
        if p[key] < 0:
            raise BackendError(f"contour3d: `{key}` must be >= 0 mm, got {p[key]:g}")
    plane = contour(gap=p["gap"])
    surface = p["table_gap"] + STYLUS_RADIUS
    top = -20.0  # the plate's far face (z), above the stylus
    zc, zh = 0.5 * (top + surface), 0.5 * (surface - top)
    half = TABLE_HALF / MM
    geoms = [_box("table", (100.0, 200.0, surface + 10.0), (half, half, 10.0))]
    sites: list[str] = []
    tendons: list[str] = []
    hollows: list[tuple] = []
    n = 0
    for piece in plane.pieces:
        if piece.kind == "line":
            (x0, y0), (x1, y1) = piece.p0, piece.p1
            # the plate lies on the left of the direction of travel; extend the straights backwards
            # 150 mm past their free end (the plate goes on there) and stop at the arc's centre line
            dx, dy = x1 - x0, y1 - y0
            length = math.hypot(dx, dy)
            ux, uy = dx / length, dy / length
            nx, ny = -uy, ux  # into the plate
            start = -150.0 if piece.s0 == 0 else 0.0
            end = length if piece.s0 == 0 else length + 150.0
            mid = 0.5 * (start + end)
            cx, cy = x0 + ux * mid + nx * 20.0, y0 + uy * mid + ny * 20.0
            geoms.append(_box(f"edge{n}", (cx, cy, zc), (0.5 * (end - start), 20.0, zh),
                              _zquat(math.atan2(uy, ux))))
        elif piece.sweep > 0:  # convex: the disc of the arc (its far half lies in the plate)
            cx, cy = piece.centre
            geoms.append(f'<geom name="edge{n}" class="{CONTACT_CLASS}" type="cylinder" '
                         f'pos="{_m((cx, cy, zc))}" size="{piece.radius * MM:.9g} {zh * MM:.9g}"/>')
        else:  # concave: a tendon limit keeps the stylus centre inside the circle, exactly
            cx, cy = piece.centre
            sites.append(f'<site name="hollow{n}_centre" pos="{_m((cx, cy, p["table_gap"]))}"/>')
            # built inactive: the backend switches it on over its arc (see _switch_hollows)
            tendons.append(f'<spatial name="hollow{n}" limited="false" '
                           f'range="0 {(piece.radius - STYLUS_RADIUS) * MM:.9g}">'
                           f'<site site="hollow{n}_centre"/><site site="tip"/></spatial>')
            hollows.append((f"hollow{n}", cx, cy, piece.radius, piece.angle0, piece.sweep))
        n += 1
    # the plate's bulk behind the edge, well clear of the stylus (it only closes the plate)
    geoms.append(_box("plate_bulk", (-25.0, 240.0 + p["gap"] + STYLUS_RADIUS, zc), (125.0, 200.0, zh)))
    edge = tuple(plane.edge_path())
    outline = (tuple((x, y, 0.0) for x, y in edge),)
    return Scene("contour3d", "".join(geoms + sites), ToolGeom("sphere", (STYLUS_RADIUS,)), p["friction"],
                 params=p, outline=outline, top=(edge,), tendons="".join(tendons), hollows=tuple(hollows),
                 side=(((-150.0, surface), (300.0, surface)), ((-150.0, top), (300.0, top))))


# ---- insertion3d ----------------------------------------------------------------------------

def _rot_xy(ax: float, ay: float) -> list[list[float]]:
    """R = Ry(ay)·Rx(ax) (fixed-axis x then y, as Pose6's angles)."""
    cx, sx, cy, sy = math.cos(ax), math.sin(ax), math.cos(ay), math.sin(ay)
    return [[cy, sy * sx, sy * cx], [0.0, cx, -sx], [-sy, cy * sx, cy * cx]]


def _quat(R: list[list[float]]) -> tuple[float, float, float, float]:
    """Unit quaternion (w, x, y, z) of a rotation matrix (Shepperd's method)."""
    t = R[0][0] + R[1][1] + R[2][2]
    if t > 0:
        s = 2.0 * math.sqrt(1.0 + t)
        return (0.25 * s, (R[2][1] - R[1][2]) / s, (R[0][2] - R[2][0]) / s, (R[1][0] - R[0][1]) / s)
    i = max(range(3), key=lambda k: R[k][k])
    j, k = (i + 1) % 3, (i + 2) % 3
    s = 2.0 * math.sqrt(1.0 + R[i][i] - R[j][j] - R[k][k])
    q = [0.0, 0.0, 0.0, 0.0]
    q[0] = (R[k][j] - R[j][k]) / s
    q[1 + i] = 0.25 * s
    q[1 + j] = (R[j][i] + R[i][j]) / s
    q[1 + k] = (R[k][i] + R[i][k]) / s
    return tuple(q)  # type: ignore[return-value]


def insertion3d(params: Mapping[str, object]) -> Scene:
    """A square peg (the tool) over a square chamfered hole, tilted and offset against it.

    Square, not round: the hole is then four wall boxes and four convex chamfer prisms, and
    MuJoCo's box-box collider gives the peg face and edge contacts with several points each,
    exactly; a round hole would be a polygon of many boxes met by a cylinder through the
    general convex collider, with more contacts and less exact clearance. The hole's frame H
    has its origin at the mouth's centre, +z into the hole; the peg's start pose in H is the
    tilt ``Ry(tilt_y)·Rx(tilt_x)`` with its tip at ``(offset_x, offset_y)``, its lowest corner
    ``gap`` above the mouth. W is the peg's start frame, so the hole is placed at the inverse.
    """
    p = world_params("insertion3d", params)
    w, depth, ch, clearance = p["peg_width"], p["depth"], p["chamfer"], p["clearance"]
    if w <= 0 or depth <= 0:
        raise BackendError("insertion3d: `peg_width` and `depth` must be > 0 mm")
    for key in ("clearance", "chamfer", "gap"):
        if p[key] < 0:
            raise BackendError(f"insertion3d: `{key}` must be >= 0 mm, got {p[key]:g}")
    tx, ty = p["tilt"]
    if max(abs(tx), abs(ty)) >= INSERTION3D_TILT_MAX:
        raise BackendError(f"insertion3d: `tilt` must be within +-{math.degrees(INSERTION3D_TILT_MAX):g} deg "
                           "about each axis")
    R_HE = _rot_xy(tx, ty)
    # lowest point of the peg's tip face in H: the corner that the tilt lowers most
    drop = max(sum(R_HE[2][i] * c[i] for i in range(2)) for c in
               ((w / 2, w / 2), (w / 2, -w / 2), (-w / 2, w / 2), (-w / 2, -w / 2)))
    p_HE = (p["offset"][0], p["offset"][1], -(p["gap"] + drop))
    # X_WH = X_HE^-1: R_WH = R_HE^T, p_WH = -R_HE^T p_HE
    R_WH = [[R_HE[j][i] for j in range(3)] for i in range(3)]
    p_WH = tuple(-sum(R_WH[i][j] * p_HE[j] for j in range(3)) for i in range(3))
    hw = 0.5 * (w + clearance)
    far = max(100.0, 3 * w)
    bottom = depth + 20.0  # the walls reach below the floor of the hole
    assets, geoms = [], []
    # four sides, each a wall box below the chamfer, a top slab beside it and the chamfer between
    # them, a convex triangular prism (a mesh); u points away from the hole axis, v along the side
    for k in range(4):
        c, s = math.cos(k * math.pi / 2), math.sin(k * math.pi / 2)
        quat = _zquat(k * math.pi / 2)

        def at(u: float, v: float, z: float) -> tuple[float, float, float]:
            return (u * c - v * s, u * s + v * c, z)

        geoms.append(_box(f"hole_wall{k}", at(0.5 * (hw + far), 0.0, 0.5 * (ch + bottom)),
                          (0.5 * (far - hw), far, 0.5 * (bottom - ch)), quat))
        if ch > 0:
            geoms.append(_box(f"hole_top{k}", at(0.5 * (hw + ch + far), 0.0, 0.5 * ch),
                              (0.5 * (far - hw - ch), far, 0.5 * ch), quat))
            verts = [at(u, v, z) for v in (-far, far) for u, z in ((hw, ch), (hw + ch, 0.0), (hw + ch, ch))]
            assets.append(f'<mesh name="hole_chamfer{k}" vertex="{" ".join(_m(v) for v in verts)}"/>')
            geoms.append(f'<geom name="hole_chamfer{k}" class="{CONTACT_CLASS}" type="mesh" '
                         f'mesh="hole_chamfer{k}"/>')
    geoms.append(_box("hole_floor", (0.0, 0.0, depth + 5.0), (hw, hw, 5.0)))  # the hole's bottom at `depth`
    quat = _quat(R_WH)
    bodies = (f'<body name="hole" pos="{_m(p_WH)}" quat="{" ".join(f"{q:.12g}" for q in quat)}">'
              + "".join(geoms) + "</body>")
    length = depth + 30.0
    outline = tuple(tuple(_apply(R_WH, p_WH, pt) for pt in square) for square in (
        [(sx * hw, sy * hw, 0.0) for sx, sy in ((1, 1), (-1, 1), (-1, -1), (1, -1), (1, 1))],
        [(sx * hw, sy * hw, depth) for sx, sy in ((1, 1), (-1, 1), (-1, -1), (1, -1), (1, 1))]))
    hole = (tuple(v for row in R_WH for v in row), p_WH)
    # the hole's section through its axis (y = 0 in H), 40 mm of plate on each side
    section = [(-hw - 40.0, 0.0), (-hw - ch, 0.0), (-hw, ch), (-hw, depth), (hw, depth), (hw, ch),
               (hw + ch, 0.0), (hw + 40.0, 0.0)]
    side = (tuple((q[0], q[2]) for q in (_apply(R_WH, p_WH, (u, 0.0, z)) for u, z in section)),)
    top = tuple(tuple((q[0], q[1]) for q in square) for square in outline)
    return Scene("insertion3d", bodies, ToolGeom("box", (w / 2, w / 2, length)), p["friction"],
                 assets="".join(assets), params=p, outline=outline, hole=hole, hole_depth=depth,
                 top=top, side=side)


def _apply(R, p, pt):
    return tuple(p[i] + sum(R[i][j] * pt[j] for j in range(3)) for i in range(3))


# ---- user worlds ----------------------------------------------------------------------------

def user_scene(path: str, base_dir: Optional[str] = None, params: Optional[Mapping[str, object]] = None) -> Scene:
    """A user's MJCF file: its ``<worldbody>`` holds the workpieces, in metres, in the tool's start frame.

    The robot, wrist and stylus (5 mm sphere) are added at the origin. Relative mesh, texture and
    asset paths and the files of its ``<include>`` elements are resolved against the file's folder. A missing file, a folder, or XML that does
    not parse raise :class:`BackendError` naming the file (and line:col for a parse error).
    """
    if params:
        raise BackendError(f"an MJCF world takes no parameters, got `{sorted(params)[0]}`")
    full = path if os.path.isabs(path) or not base_dir else os.path.join(base_dir, path)
    if not os.path.exists(full):
        raise BackendError(f"{path}: no such world file (looked for {os.path.abspath(full)})")
    if not os.path.isfile(full):
        raise BackendError(f"{path}: the world file is not a regular file")
    root = _read_mjcf(full, path)
    folder = os.path.dirname(os.path.abspath(full))
    expand_includes(root, folder, path)  # read from the file's folder, not from where ctl runs
    if root.find("worldbody") is None:
        raise BackendError(f"{path}: the MJCF file has no <worldbody> (the workpieces go there)")
    compiler = root.find("compiler")
    if compiler is None:
        compiler = ET.SubElement(root, "compiler")
    for key in ("meshdir", "texturedir", "assetdir"):
        value = compiler.get(key)
        compiler.set(key, os.path.join(folder, value) if value else folder)
    return Scene(os.path.basename(path), "", ToolGeom("sphere", (STYLUS_RADIUS,)), 0.0, user_root=root)


def _read_mjcf(file: str, label: str):
    """The ``<mujoco>`` root element of ``file``; ``label`` names it in the errors."""
    try:
        root = ET.parse(file).getroot()
    except ET.ParseError as exc:
        line, col = exc.position
        raise BackendError(f"{label}:{line}:{col + 1}: not valid XML: {exc.msg if hasattr(exc, 'msg') else exc}") from None
    except OSError as exc:
        raise BackendError(f"{label}: cannot read the file: {exc.strerror or exc}") from None
    if root.tag != "mujoco":
        raise BackendError(f"{label}: not an MJCF file: the root element is <{root.tag}>, expected <mujoco>")
    return root


def expand_includes(root, folder: str, path: str, _open: tuple = ()) -> None:
    """Replace each ``<include file=…/>`` under ``root`` by the children of that file's
    ``<mujoco>``, nested includes too, as MuJoCo does; relative names are read from ``folder``
    (the world file's, as MuJoCo reads them from the main file's). A missing, broken or
    self-including file raises :class:`BackendError` naming it."""
    for parent in list(root.iter()):
        for index, child in reversed(list(enumerate(parent))):
            if child.tag != "include":
                continue
            name = child.get("file")
            if not name:
                raise BackendError(f"{path}: an <include> without a file")
            file = os.path.normpath(name if os.path.isabs(name) else os.path.join(folder, name))
            if file in _open:
                raise BackendError(f"{path}: {name} includes itself")
            if not os.path.isfile(file):
                raise BackendError(f"{path}: included file {name} not found (looked for {file})")
            included = _read_mjcf(file, f"{path}: included file {name}")
            expand_includes(included, folder, path, _open + (file,))
            parent.remove(child)
            for k, element in enumerate(list(included)):
                parent.insert(index + k, element)


BUILDERS = {"wall3d": wall3d, "contour3d": contour3d, "insertion3d": insertion3d}


def build_scene(world, base_dir: Optional[str] = None) -> Scene:
    """The scene of a WorldPlan: a built-in spatial world by name, or an MJCF file by path."""
    if world is None:
        return wall3d({})
    if getattr(world, "path", None):
        return user_scene(world.path, base_dir, world.params)
    name = world.name or "wall3d"
    if name not in BUILDERS:
        raise BackendError(f"the MuJoCo backend has no world `{name}` (spatial worlds: "
                           f"{', '.join(sorted(BUILDERS))}, or an MJCF file)")
    return BUILDERS[name](dict(world.params or {}))
