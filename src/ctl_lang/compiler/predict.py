# predict.py - what part II's theory says a move will do: approach speed, tracking errors, limit cycles
"""Predictions attached to the plan (DESIGN.md §4, paper §3 and §5.2).

The closed forms of the paper (eq. 15-25) take canonical numbers (mm, N, N*mm, s, rad) and return
one. Signs: a force setpoint is the force the tool exerts along +axis, so a positive setpoint
approaches along +axis. The contour is also modelled tick by tick (:func:`contour_errors`): the
world's own loop with the contact idealised, the prediction ``ctl compile`` prints (eq. 25 is
10-40 % off on the built-in worlds, this model within 1 %; docs/laws.md).
"""

from __future__ import annotations

import math
from typing import NamedTuple

__all__ = ["approach_speed", "contact_loss_speed", "moving_world_force_error", "limit_cycle_bound",
           "arc_force_error", "arc_force_error_with_lag", "arc_contact_loss_speed", "ARC_RADIUS",
           "ContourPiece", "ContourModel", "PieceError", "contour_errors", "contour_world_pieces",
           "world_file_arcs", "ARC_WINDOW", "STYLUS_RADIUS"]

# Radius of the arcs of the built-in `contour` world (DESIGN.md §6; its `radius` parameter).
ARC_RADIUS = {"contour": 80.0, "contour3d": 80.0}  # contour3d: the same S-edge, standing on a table
STYLUS_RADIUS = 2.5  # mm, the stylus of the built-in worlds (backends/worlds.py, not imported here)


def approach_speed(K_vx: float, force: float, limit: float | None = None) -> float:
    """Steady approach speed in free space under force control, eq. (15): ``K_vx·F_d``; with a
    speed cap (``limit 30 mm/s``) the law saturates, so ``min(K_vx·|F_d|, limit)`` with its sign."""
    speed = K_vx * force
    if limit is not None and abs(speed) > limit:
        return math.copysign(limit, speed)
    return speed


def contact_loss_speed(K_vx: float, force: float, limit: float | None = None) -> float:
    """Workpiece speed (away from the tool) above which contact is lost, eq. (17): ``K_vx·F_d``
    (a speed cap lowers it to the cap: the tool cannot follow faster)."""
    speed = K_vx * abs(force)
    return min(speed, limit) if limit is not None else speed


def moving_world_force_error(K_vx: float, v0: float) -> float:
    """Steady force error against a workpiece moving at ``v0``, eq. (16): ``v0 / K_vx``."""
    return v0 / K_vx if K_vx else math.inf


def limit_cycle_bound(compliance: float, resolution: float) -> float:
    """Upper bound of the static force limit cycle with position resolution Δx, eq. (21): ``k0·Δx``."""
    return resolution / compliance if compliance else math.inf


def arc_force_error(speed: float, radius: float, K_vx_force: float, K_vx_track: float) -> float:
    """Force error on an arc of radius r at tangential speed v, eq. (25): ``v²/(r·K_f·K_tr)``."""
    denominator = radius * K_vx_force * K_vx_track
    return speed * speed / denominator if denominator else math.inf


def arc_force_error_with_lag(speed: float, radius: float, K_vx_force: float, K_vx_track: float,
                             omega: float, zeta: float) -> float:
    """Eq. (25) with the position loop's lag: ``v²/(r·K_f)·(1/K_tr + 2ζ/ωp)``.

    Eq. (25) takes the motion to follow the commanded velocity at once. The position loop
    realises it ``2ζ/ωp`` later (the steady ramp lag of h(s)), by which time the tracked frame
    has turned by ``ω·2ζ/ωp`` (``ω = v/r``); the force law must make up that angle too, adding
    ``v²/(r·K_f)·2ζ/ωp``. A refinement, not in the paper: ``arc_force_error`` stays eq. (25).
    """
    denominator = radius * K_vx_force
    if not (denominator and K_vx_track and omega):
        return math.inf
    return speed * speed / denominator * (1.0 / K_vx_track + 2.0 * zeta / omega)


def arc_contact_loss_speed(force: float, radius: float, K_vx_force: float, K_vx_track: float) -> float:
    """Tangential speed at which the arc force error of eq. (25) equals the setpoint."""
    return math.sqrt(abs(force) * radius * K_vx_force * K_vx_track)


# ---- the contour, modelled tick by tick ----------------------------------------------------------
#
# Eq. (25) is the steady state of a small-angle, continuous-time picture. The loop the world runs
# differs in four ways that move the arc error by 10-40 %: the position loop realises a turning
# velocity command late (its lag 2ζ/ωp); the stylus centre runs on r ± r_s, not on r; at speed the
# frame's lag angle θ is large (the force law must cancel v·sin θ, and the sensor's y axis sees
# F·cos θ); and an arc entered from a straight (or from an arc curving the other way) is a
# transient whose peak error exceeds the steady one. The model below is the world's loop itself,
# with the contact idealised: the tool rests on its path (a rigid, frictionless workpiece), the
# flange follows the twists through h(s) per world axis, the sensor reads k0·(δ + τ·dδ/dt) along
# the contact normal, and the frame and the laws do exactly what the runtime does.

class ContourPiece(NamedTuple):
    """One piece of the edge as the stylus centre runs it: a straight or an arc.

    ``length`` (mm) along the stylus centre's path; ``radius`` the edge's radius (mm, arcs);
    ``convex`` True when the arc turns towards the material (the stylus centre then runs on
    ``radius + r_s``), False when it turns away (on ``radius - r_s``).
    """

    kind: str  # line | arc
    length: float
    radius: float = 0.0
    convex: bool = True


class PieceError(NamedTuple):
    """What the model predicts on one piece: force errors ``F_d − F`` in N (> 0: less force).

    ``mean`` over the window of the piece where the claims measure it (:data:`ARC_WINDOW`),
    ``peak`` the largest error (the least force) anywhere on the piece, ``trough`` the most
    negative (the largest force), ``min_force`` the least force along the normal.
    """

    kind: str
    radius: float
    convex: bool
    mean: float
    peak: float
    trough: float
    min_force: float


ARC_WINDOW = (0.35, 0.95)  # the part of an arc over which its error is averaged (after the transient)


class ContourModel(NamedTuple):
    """The loops of a contour move: the force law of the normal, the tracking law, the robot."""

    force_law: tuple  # (type, gains) as stability.law_gains gives them
    compliance: float  # mm/N of the force direction
    track_law: tuple  # (type, gains) of the tracking direction
    omega: float
    zeta: float
    period: float
    delay: int = 0
    damping: float = 0.0
    stylus_radius: float = 0.0
    hold: str = "step"  # how the setpoint reaches the position loop (stability.LoopModel.hold)


def contour_errors(pieces, speed: float, force: float, model: ContourModel, lead_in: float = 3.0,
                   max_ticks: int = 40000, readings: list | None = None) -> list[PieceError]:
    """Simulate the contour move over ``pieces`` (after ``lead_in`` s on a straight) tick by tick.

    Plain Python (``ctl check`` runs it too): a few microseconds per tick. Stops early, with the
    pieces reached so far, after ``max_ticks`` ticks or when contact is lost (the normal force
    reaches zero: the model's rigid contact no longer holds; ``min_force`` says so).
    ``readings``, when given, receives the force the sensor reads along the force direction at
    each tick after the lead-in (what an `until` line on that force would see).
    """
    from .stability import LoopModel, _plant

    T = model.period
    Phi, Gam, _ = _plant(LoopModel(model.omega, model.zeta, T, hold=model.hold))
    (a00, a01, a02), (a10, a11, a12), (a20, a21, a22) = Phi
    g0, g1, g2 = Gam[0][0], Gam[1][0], Gam[2][0]
    c, tau, k0 = model.compliance, model.damping, 1.0 / model.compliance
    f_type, f_gains = model.force_law
    t_type, t_gains = model.track_law
    # every force law as u = c·(g1·e − g2·Ḟ − g3·F̈) on the measured force (runtime/laws.py):
    # I is (ki, 0, 0), PI (ki, kp, 0), state feedback its three gains
    if f_type == "I":
        g_e, g_d, g_dd = f_gains[0], 0.0, 0.0
    elif f_type == "PI":
        g_e, g_d, g_dd = f_gains[1], f_gains[0], 0.0
    else:
        g_e, g_d, g_dd = f_gains
    t_kp = t_gains[0] if t_type == "PI" else 0.0
    t_ki = t_gains[-1]
    path = _tool_path([ContourPiece("line", speed * lead_in + 1.0)] + list(pieces), model.stylus_radius)
    # start in steady contact on the straight: flange pressed by F_d·c, frame along the edge
    x = [0.0, 0.0, 0.0]
    y = [force * c, force * c, 0.0]
    queue = [(0.0, 0.0)] * model.delay
    phi = 0.0
    F_prev = F_prev2 = theta_prev = None
    index, records = 0, [[] for _ in path]
    for _ in range(max_ticks):
        piece = path[index]
        px, py, vx, vy = x[1], y[1], x[2], y[2]
        u, psi, nx, ny, delta = piece.project(px, py)
        while u > piece.length and index + 1 < len(path):
            index += 1
            piece = path[index]
            u, psi, nx, ny, delta = piece.project(px, py)
        if u > piece.length:
            break
        normal = k0 * (delta + tau * (vx * nx + vy * ny))  # spring and damper along the normal
        theta = (psi - phi + math.pi) % (2 * math.pi) - math.pi  # what atan2 of the velocity gives
        fy = normal * math.cos(theta)  # the sensor's y axis in the task frame
        records[index].append((u / piece.length, force - fy, normal))
        if readings is not None and index:
            readings.append(fy)
        if normal <= 0.0:
            break
        e = force - fy
        if F_prev is None:  # the move's first tick: no derivative kick (docs/laws.md)
            F_prev = F_prev2 = fy
        uy = c * (g_e * e - g_d * (fy - F_prev) / T - g_dd * (fy - 2.0 * F_prev + F_prev2) / (T * T))
        F_prev, F_prev2 = fy, F_prev
        w = t_ki * theta + (t_kp * (theta - theta_prev) / T if theta_prev is not None else 0.0)
        theta_prev = theta
        mid = phi + 0.5 * T * w  # the twist is expressed at the frame's mid-period orientation
        cm, sm = math.cos(mid), math.sin(mid)
        queue.append((cm * speed - sm * uy, sm * speed + cm * uy))
        wx, wy = queue.pop(0)
        phi += T * w
        for s, cmd in ((x, wx), (y, wy)):
            d = s[0] + T * cmd
            s[0], s[1], s[2] = (d, a10 * s[0] + a11 * s[1] + a12 * s[2] + g1 * cmd,
                                a20 * s[0] + a21 * s[1] + a22 * s[2] + g2 * cmd)
    out = []
    for piece, rec in zip(path[1:], records[1:]):
        if not rec:
            break
        window = [e for f, e, _ in rec if ARC_WINDOW[0] <= f <= ARC_WINDOW[1]] or [e for _, e, _ in rec]
        out.append(PieceError(piece.kind, piece.edge_radius, piece.convex, sum(window) / len(window),
                              max(e for _, e, _ in rec), min(e for _, e, _ in rec), min(n for _, _, n in rec)))
    return out


class _PathPiece:
    """A piece of the stylus centre's path in the plane, with the projection of a point on it."""

    __slots__ = ("kind", "length", "edge_radius", "convex", "x0", "y0", "h0", "cx", "cy", "R", "a0", "sign",
                 "sweep")

    def project(self, px: float, py: float):
        """(distance along the piece, tangent heading, left normal, depth of the point beyond it)."""
        if self.kind == "line":
            ch, sh = math.cos(self.h0), math.sin(self.h0)
            dx, dy = px - self.x0, py - self.y0
            return dx * ch + dy * sh, self.h0, -sh, ch, dy * ch - dx * sh
        dx, dy = px - self.cx, py - self.cy
        a = math.atan2(dy, dx)
        # the angle travelled, unwrapped about the middle of the sweep
        half = 0.5 * self.sweep
        u = ((a - self.a0) * self.sign - half + math.pi) % (2 * math.pi) - math.pi + half
        psi = a + self.sign * 0.5 * math.pi
        nx, ny = -math.sin(psi), math.cos(psi)
        rho = math.hypot(dx, dy)
        depth = (self.R - rho) if self.sign > 0 else (rho - self.R)
        return u * self.R, psi, nx, ny, depth


def _tool_path(pieces, stylus_radius: float) -> list[_PathPiece]:
    """The stylus centre's path: from the origin heading +x, the material on the left."""
    out = []
    x, y, h = 0.0, 0.0, 0.0
    for piece in pieces:
        p = _PathPiece()
        p.kind, p.edge_radius, p.convex = piece.kind, piece.radius, piece.convex
        p.x0, p.y0, p.h0 = x, y, h
        if piece.kind == "line":
            p.length = piece.length
            x, y = x + piece.length * math.cos(h), y + piece.length * math.sin(h)
        else:
            sign = 1.0 if piece.convex else -1.0  # convex turns left, towards the material
            R = piece.radius + stylus_radius if piece.convex else piece.radius - stylus_radius
            p.R, p.sign = R, sign
            p.cx, p.cy = x - sign * R * math.sin(h), y + sign * R * math.cos(h)
            p.a0 = math.atan2(y - p.cy, x - p.cx)
            sweep = piece.length / piece.radius  # the edge's angle
            p.length, p.sweep = R * sweep, sweep
            a = p.a0 + sign * sweep
            x, y, h = p.cx + R * math.cos(a), p.cy + R * math.sin(a), h + sign * sweep
        out.append(p)
    return out


def contour_world_pieces(radius: float) -> list[ContourPiece]:
    """The built-in ``contour`` world's edge after its first straight (DESIGN.md §6)."""
    half = math.pi * radius
    return [ContourPiece("arc", half, radius, True), ContourPiece("arc", half, radius, False),
            ContourPiece("arc", half, radius, True), ContourPiece("line", 200.0)]


def world_file_arcs(path: str) -> tuple[list[tuple[float, float]], float]:
    """The arcs of a planar world file as ``(radius, |sweep|)`` pairs, and its stylus radius.

    Reads ``[[arc]]`` tables and the arc steps of ``[[path]]`` tables (the world file format of
    :func:`ctl_lang.backends.worlds.load_world_file`); raises ``WorldError`` for a broken file.
    """
    from ..backends.worlds import _FileReader, _parsed_world_file, load_world_file
    from ..units import ANGLE, LENGTH

    world = load_world_file(path)  # validates the whole file first
    text, data = _parsed_world_file(path)  # parsed once per version of the file, not again here
    reader = _FileReader(path, text)
    arcs = []
    for i, tbl in enumerate(data.get("arc", [])):
        r = reader.number(tbl, "radius", LENGTH, "arc", i)
        sweep = abs(reader.number(tbl, "end", ANGLE, "arc", i) - reader.number(tbl, "start", ANGLE, "arc", i))
        arcs.append((r, sweep))
    for i, tbl in enumerate(data.get("path", [])):
        for step in tbl.get("steps", []):
            if "arc" in step:
                arcs.append((reader._quantity(step["arc"], LENGTH, "path", i, "steps"),
                             abs(reader._quantity(step.get("turn", 0.0), ANGLE, "path", i, "steps"))))
    stylus = world.tool.radius if world.tool.kind == "circle" else 0.0
    return [a for a in arcs if a[0] > stylus and a[1] > 0], stylus
