# moveto.py - `move to …`: a free-space position move, in velocity mode with a smooth speed profile
"""The laws of a ``move to world (…) | tool (…) at SPEED`` (DESIGN.md §9), for both tick loops.

Every direction is in velocity mode. At the move's first tick the target pose is fixed (a
``tool`` target is relative to the tool's pose then, in its axes) and the path from the start
pose to it becomes a straight line in position and a single-axis turn in orientation. One
*path length* covers both: the translation in mm, a rotation counted as ``ROT_RADIUS`` mm per
rad, so that both end together. Along it the speed follows a trapezoid whose ramps last
``RAMP`` (a triangle when the path is too short to reach SPEED): the commanded velocity starts
and ends at zero and never steps.

The command is the profile's velocity (feedforward) plus a gentle correction ``GAIN·(ref − p)``
of the measured pose against the reference, taken ``lag`` earlier (the position loop's velocity
lag ``2ζ/ω``: the tool follows a ramp that much behind its setpoint, which is no error). So the
tool ends on the pose even when it started deflected, without winding a lag into an overshoot.

The move ends (``next``) once the profile is over and the pose is within the tolerance (the
robot's position resolution, at least ``TOLERANCE``); it fails if that has not happened
``TIMEOUT`` after the profile ended. A guarded move's own ``until`` lines are checked first.
"""

from __future__ import annotations

import math

from .. import rotations

__all__ = ["target_laws", "ROT_RADIUS", "RAMP", "GAIN", "TOLERANCE", "TIMEOUT"]

ROT_RADIUS = 50.0  # mm of path per rad of rotation
RAMP = 0.25  # s, the speed ramps at the start and the end
GAIN = 2.0  # 1/s, the pose correction
TOLERANCE = 0.02  # mm (and TOLERANCE / ROT_RADIUS rad): on the pose
TIMEOUT = 5.0  # s after the profile's end


class Profile:
    """A trapezoid of speed over a path of length ``L`` (mm): ``s(t)`` and ``ṡ(t)``."""

    def __init__(self, L: float, vmax: float, ramp: float = RAMP):
        self.L = L
        a = vmax / ramp
        if L <= 0.0:
            self.t_acc = self.t_flat = 0.0
            self.v = 0.0
        elif L < vmax * ramp:  # too short to reach vmax: a triangle
            self.v = math.sqrt(a * L)
            self.t_acc, self.t_flat = self.v / a, 0.0
        else:
            self.v, self.t_acc = vmax, ramp
            self.t_flat = L / vmax - ramp
        self.a = a
        self.total = 2.0 * self.t_acc + self.t_flat

    def at(self, t: float) -> tuple[float, float]:
        """(s, ṡ) at time ``t`` since the start."""
        a, ta, tf, v = self.a, self.t_acc, self.t_flat, self.v
        if t <= 0.0:
            return 0.0, 0.0
        if t < ta:
            return 0.5 * a * t * t, a * t
        if t < ta + tf:
            return 0.5 * a * ta * ta + v * (t - ta), v
        if t < self.total:
            r = self.total - t
            return self.L - 0.5 * a * r * r, a * r
        return self.L, 0.0


def _wrap(angle: float) -> float:
    return (angle + math.pi) % (2.0 * math.pi) - math.pi


def _turn_as_written(angles) -> tuple[float, float, float]:
    """The rotation vector (tool axes) of the fixed-axis ``angles`` of a `move to tool`, taken
    the way they were written: of the turns ``(θ + 2πk)·n`` that give the same orientation, the
    one nearest the written angles as a vector, so `(0, 0, 270 deg)` turns 270° (log: -90°)."""
    r = rotations.log(rotations.from_xyz(*angles))
    theta = math.sqrt(sum(c * c for c in r))
    written = math.sqrt(sum(a * a for a in angles))
    if theta > 1e-9:
        n = [c / theta for c in r]
    elif written > 0.0:  # a whole number of turns: about the written axis
        n = [a / written for a in angles]
    else:
        return (0.0, 0.0, 0.0)
    along = sum(ni * a for ni, a in zip(n, angles))
    turn = theta + 2.0 * math.pi * round((along - theta) / (2.0 * math.pi))
    return tuple(turn * ni for ni in n)


# ---- the laws --------------------------------------------------------------------------------------

def target_laws(target, S: list, space, SP: list, lag: float, resolution: float = 0.0):
    """``(outs, on_pose, stalled)`` for a move with ``target`` (compiler.plan.TargetPlan with its
    components as numbers): one closure ``out(tm)`` per direction of ``space`` (index order,
    called in that order each tick), and two closures ``() -> bool`` for the implicit ends."""
    dirs = space.directions
    spatial = len(dirs) == 6
    translations = [d for d in dirs if not d.startswith("a")]
    slots = [space.slot(d, "position") for d in dirs]
    tol = max(TOLERANCE, float(resolution or 0.0))
    rot_tol = tol / ROT_RADIUS
    state: dict = {}
    cmd = [0.0] * len(dirs)

    def start():
        pose = [S[i] for i in slots]
        n = len(translations)
        p0 = pose[:n]
        values = list(target.values)
        given = values[:n]
        angles = values[n:] or None
        if spatial:
            R0 = rotations.from_xyz(*pose[3:])
            if target.frame == "tool":
                d = given
                pt = [p0[i] + sum(R0[3 * i + k] * d[k] for k in range(3)) for i in range(3)]
                Rt = rotations.mul(R0, rotations.from_xyz(*angles)) if angles else R0
            else:
                pt = given
                Rt = rotations.from_xyz(*angles) if angles else R0
            rot = rotations.log(rotations.mult(Rt, R0))  # world axes
            if target.frame == "tool" and angles:  # the turn as written, 270° too (as in the plane)
                r = _turn_as_written(angles)
                rot = tuple(sum(R0[3 * i + k] * r[k] for k in range(3)) for i in range(3))
            angle = math.sqrt(sum(c * c for c in rot))
        else:
            az0 = pose[2]
            R0 = az0
            if target.frame == "tool":
                c, s = math.cos(az0), math.sin(az0)
                pt = [p0[0] + c * given[0] - s * given[1], p0[1] + s * given[0] + c * given[1]]
                rot = (angles[0] if angles else 0.0,)
            else:
                pt = given
                rot = (_wrap(angles[0] - az0) if angles else 0.0,)
            angle = abs(rot[0])
        dp = [pt[i] - p0[i] for i in range(n)]
        L = max(math.sqrt(sum(c * c for c in dp)), angle * ROT_RADIUS)
        state.update(p0=p0, dp=dp, pt=pt, R0=R0, rot=rot, L=L, profile=Profile(L, target.speed), n=n)

    def errors(tm):
        """(translation errors, rotation errors) of the measured pose against the reference."""
        prof = state["profile"]
        L = state["L"]
        s, _ = prof.at(tm - lag)
        f = s / L if L > 0 else 1.0
        n = state["n"]
        p = [S[slots[i]] for i in range(n)]
        e_t = [state["p0"][i] + f * state["dp"][i] - p[i] for i in range(n)]
        if spatial:
            R = rotations.from_xyz(*(S[slots[i]] for i in range(3, 6)))
            Rref = rotations.mul(rotations.exp(*(f * c for c in state["rot"])), state["R0"])
            e_r = list(rotations.log(rotations.mult(Rref, R)))
        else:
            e_r = [_wrap(state["R0"] + f * state["rot"][0] - S[slots[2]])]
        return e_t, e_r

    def compute(tm):
        if not state:
            start()
        prof, L = state["profile"], state["L"]
        _, sdot = prof.at(tm)
        k = sdot / L if L > 0 else 0.0
        e_t, e_r = errors(tm)
        state["e"] = (e_t, e_r, tm)
        n = state["n"]
        for i in range(n):
            cmd[i] = k * state["dp"][i] + GAIN * e_t[i]
        for j, r in enumerate(state["rot"]):
            cmd[n + j] = k * r + GAIN * e_r[j]
        for i, v in enumerate(cmd):
            SP[i] = v

    def first(tm):
        compute(tm)
        return cmd[0]

    outs = [first] + [(lambda tm, i=i: cmd[i]) for i in range(1, len(dirs))]

    def on_pose() -> bool:
        if not state or "e" not in state:
            return False
        e_t, e_r, tm = state["e"]
        if tm < state["profile"].total + lag:
            return False
        # the pose now, against the target itself
        n = state["n"]
        off = math.sqrt(sum((state["pt"][i] - S[slots[i]]) ** 2 for i in range(n)))
        return off <= tol and math.sqrt(sum(c * c for c in e_r)) <= rot_tol

    def stalled() -> bool:
        return bool(state) and "e" in state and state["e"][2] > state["profile"].total + lag + TIMEOUT

    return outs, on_pose, stalled
