# predict.py - what part II's theory says a move will do: approach speed, tracking errors, limit cycles
"""Predictions attached to the plan (DESIGN.md §4, paper §3 and §5.2).

Every function takes canonical numbers (mm, N, N*mm, s, rad) and returns one. Signs: a force
setpoint is the force the tool exerts along +axis, so a positive setpoint approaches along +axis.
"""

from __future__ import annotations

import math

__all__ = ["approach_speed", "contact_loss_speed", "moving_world_force_error", "limit_cycle_bound",
           "arc_force_error", "arc_force_error_with_lag", "arc_contact_loss_speed", "ARC_RADIUS"]

# Radius of the arcs of the built-in `contour` world (DESIGN.md §6).
ARC_RADIUS = {"contour": 80.0}


def approach_speed(K_vx: float, force: float) -> float:
    """Steady approach speed in free space under force control, eq. (15): ``K_vx·F_d``."""
    return K_vx * force


def contact_loss_speed(K_vx: float, force: float) -> float:
    """Workpiece speed (away from the tool) above which contact is lost, eq. (17): ``K_vx·F_d``."""
    return K_vx * abs(force)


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
