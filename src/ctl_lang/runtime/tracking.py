# tracking.py - on-line estimates of the task frame's orientation error (tracking directions)
"""Estimators of the angle θ by which the task frame is misaligned with the contact.

Planar tasks with the rotation ``az`` as tracking direction and one translation as velocity
direction (the tangent ``t``) and the other as force direction (the normal ``n``), all in the
task frame (DESIGN.md §4, part II §4.2):

* **on velocity**: the tool should move along ``t``; the measured velocity ``v`` tells how far
  the real tangent is turned: ``θ = atan2(t × v, t · v)`` — for ``t = +x`` this is
  ``atan2(v_y, v_x)``. Undefined at rest: below a speed threshold along ``t`` the estimate is 0
  (zero tracking rate, the frame holds its orientation).
* **on force**: the contact force should lie along ``n``; ``θ = atan2(n × f, n · f)`` — for
  ``n = +y`` this is ``atan2(−f_x, f_y)``. Biased by friction (the friction force turns ``f``).
  Below a force threshold along ``n`` (no contact) the estimate is 0.

``t`` and ``n`` carry the sign of their setpoints, so a task moving along −x or pressing along
−y is tracked as well. A positive θ means the contact is turned counter-clockwise from the
frame, and the tracking law (``ω = ki·θ``) turns the frame that way.
"""

from __future__ import annotations

import math

__all__ = ["VelocityEstimator", "ForceEstimator", "make_estimator"]

_atan2 = math.atan2


class VelocityEstimator:
    """θ from the measured velocity in the task frame (``track on velocity``)."""

    __slots__ = ("tx", "ty", "min_speed")

    def __init__(self, tangent: tuple[float, float], min_speed: float) -> None:
        self.tx, self.ty = tangent
        self.min_speed = min_speed

    def estimate(self, fx: float, fy: float, vx: float, vy: float) -> float:
        tx, ty = self.tx, self.ty
        along = tx * vx + ty * vy
        if along < self.min_speed:
            return 0.0  # at rest or moving backwards: no defined direction of motion
        return _atan2(tx * vy - ty * vx, along)


class ForceEstimator:
    """θ from the measured contact force in the task frame (``track on force``)."""

    __slots__ = ("nx", "ny", "min_force")

    def __init__(self, normal: tuple[float, float], min_force: float) -> None:
        self.nx, self.ny = normal
        self.min_force = min_force

    def estimate(self, fx: float, fy: float, vx: float, vy: float) -> float:
        nx, ny = self.nx, self.ny
        along = nx * fx + ny * fy
        if along < self.min_force:
            return 0.0  # no contact: nothing to align with
        return _atan2(nx * fy - ny * fx, along)


_AXES = {"x": (1.0, 0.0), "y": (0.0, 1.0)}


def make_estimator(source: str, directions: dict, setpoints: dict[str, float]):
    """The estimator for a planar tracking direction.

    ``directions`` maps ``x``/``y`` to their mode (``velocity`` or ``force``); ``setpoints``
    gives a representative setpoint per translation (its sign orients the axis, its size sets
    the threshold: 20 % of the speed, at least 0.5 mm/s; 20 % of the force, at least 0.5 N).
    When both translations have the wanted mode, the one with the larger setpoint is used.
    """
    want = "velocity" if source == "velocity" else "force"
    candidates = [d for d in ("x", "y") if directions.get(d) == want]
    if not candidates:
        # nothing to estimate from (the compiler warns); a null estimator keeps the frame still
        return VelocityEstimator((1.0, 0.0), math.inf) if want == "velocity" else \
            ForceEstimator((0.0, 1.0), math.inf)
    axis = max(candidates, key=lambda d: abs(setpoints.get(d, 0.0)))
    value = setpoints.get(axis, 0.0)
    sign = -1.0 if value < 0 else 1.0
    ux, uy = _AXES[axis]
    if want == "velocity":
        return VelocityEstimator((sign * ux, sign * uy), max(0.2 * abs(value), 0.5))
    return ForceEstimator((sign * ux, sign * uy), max(0.2 * abs(value), 0.5))
