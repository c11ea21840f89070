# spatial.py - the tick loop in six directions (DESIGN.md §5 and §8, part II Fig. 8)
"""One move of a spatial task, tick by tick: the planar loop of ``executor.py`` in 6-D.

Per tick:

1. ``read()`` a :class:`~ctl_lang.backends.base.State6`: tool tip pose (with its rotation
   matrix ``R``), twist and wrench in world axes; supervision (non-finite values, the force,
   torque and velocity limits on the norms of the 3-vectors) → safe stop;
2. place the task frame: origin at the tool tip or a world point ``o``; axes ``R_tf`` tracked
   (they start as the tool's, or where the previous move in the same frame left them, and turn
   with the frame's angular velocity), fixed to the tool (``R_tf = R``) or fixed to the world
   (``Rz·Ry·Rx`` of the three angles); the wrench is taken about ``o`` (``m_o = m + r × f`` with
   ``r = p − o``), the twist at ``o`` (``v_o = v − ω × r``), both in frame axes;
3. per direction: a velocity direction gives its setpoint; a force direction its law on
   ``F_d − F``, computed with unit compliance (a rate of force, N/s or N·mm/s) and then
   **decoupled**: the velocities of the force directions are ``C_FF·g`` — ``C_FF`` the block
   of the 6x6 task-frame compliance between them (compiler/spatial.py), recomputed when the
   frame turns against the tool — so each loop sees its own direction only (part II's ``K⁻¹``);
   with no centre offset and the frame aligned with the tool ``C_FF`` is diagonal and this is
   the planar law exactly; a tracking rotation estimates its angle from the two translations
   perpendicular to its axis (``tracking.py``, with those two as the plane's x and y);
4. feedforward (frame axes, or world with ``in world``) and constraints (``constrain tool``:
   the tool keeps its orientation while a tracked frame turns; ``constrain frame``: the frame
   keeps its orientation);
5. the twist at ``o`` in frame axes becomes the tool tip twist in world axes (``ω`` unchanged,
   ``v_p = v_o + ω × r``; while the frame turns, the translation is expressed with the frame's
   orientation at the middle of the period, as in the plane) and is sent; a tracked frame turns
   by the angular velocity of its rotations in velocity or tracking mode (not by the small
   outputs of force-controlled rotations): ``R_tf ← R_tf·exp([ω]× T)``, rotation matrices
   throughout (no Euler-angle integration);
6. ``until`` (the measurements of ``conditions.py`` in six directions: ``position`` is the tool
   pose in world axes from the start — angles as the fixed-axis x-y-z angles of ``R`` —;
   ``displacement`` accumulates the motion along the frame's axes since the move began);
7. one trace row (``SPATIAL.trace_columns``), ``step()``.
"""

from __future__ import annotations

import math
import time

from ..backends.base import BackendFault, Twist6
from ..compiler.spatial import task_compliance
from ..rotations import exp, from_xyz, mul, orthonormalise, tmul, to_xyz
from ..errors import CtlRuntimeError, Diagnostic
from ..space import PERPENDICULAR, SPATIAL
from . import conditions as C
from .executor import (MoveResult, _feedforward, _force_out, _Runner, _describe, _representative, _setpoint,
                       malformed_reading,
                       _uses, _velocity_out)
from .laws import make_force_law, make_track_law
from .supervise import BackendHang, Fault, amount
from .tracking import make_estimator
from .trace import BLOCK

__all__ = ["SpatialRunner"]

_DIRS = SPATIAL.directions
_ZERO6 = Twist6()
_nan = math.nan
_NO_JOINTS = (_nan,) * 6
_STATE6_FIELDS = ("t", "pose.x", "pose.y", "pose.z", "pose.ax", "pose.ay", "pose.az",
                  "twist.vx", "twist.vy", "twist.vz", "twist.wx", "twist.wy", "twist.wz",
                  "wrench.fx", "wrench.fy", "wrench.fz", "wrench.mx", "wrench.my", "wrench.mz")
_RECOMPUTE = 1e-3  # the frame turned this much against the tool: recompute the compliance
_PI, _TWO_PI = math.pi, 2.0 * math.pi


def _frame_angles(R, previous) -> tuple:
    """The fixed-axis angles of the frame ``R``, each unwrapped next to the last tick's: a turn
    past 180° reads 181°, not -179°, as the tool's pose does."""
    a0, a1, a2 = to_xyz(R)  # within ±pi
    q0, q1, q2 = previous
    if a0 - q0 > _PI or q0 - a0 > _PI:
        a0 = _unwrap(a0, q0)
    if a1 - q1 > _PI or q1 - a1 > _PI:
        a1 = _unwrap(a1, q1)
    if a2 - q2 > _PI or q2 - a2 > _PI:
        a2 = _unwrap(a2, q2)
    return a0, a1, a2


def _unwrap(angle: float, previous: float) -> float:
    """``angle`` plus the whole turns that bring it within pi of ``previous``."""
    return angle + _TWO_PI * round((previous - angle) / _TWO_PI)


class SpatialRunner(_Runner):
    """The executor's runner for a spatial backend: the sequence logic of :class:`_Runner`,
    a 6-D tick loop per move."""

    SPACE = SPATIAL
    ZERO = _ZERO6

    def __init__(self, *args, decouple: bool = True, **kwargs):
        super().__init__(*args, **kwargs)
        self.decouple = decouple
        robot = self.plan.robot
        from ..compiler.lower import DEFAULT_ROTATIONAL_COMPLIANCE, DEFAULT_TRANSLATIONAL_COMPLIANCE
        default = {True: DEFAULT_ROTATIONAL_COMPLIANCE, False: DEFAULT_TRANSLATIONAL_COMPLIANCE}
        self._compliance = {d: float(robot.compliance.get(d, default[SPATIAL.is_rotation(d)])) for d in _DIRS}
        self._centre = getattr(robot, "compliance_centre", None)

    # `last`: (t, x, y, z, ax, ay, az, fx, fy, fz, mx, my, mz)
    def _result(self, index, move, t0, fired, outcome, message) -> MoveResult:
        last = self.last or self._last_row() or ((t0,) + (_nan,) * 12)
        wrench = tuple(SPATIAL.wrench_column(d) for d in _DIRS)
        final = dict(zip(_DIRS + wrench, last[1:13]))
        line = move.until[fired] if fired is not None else None
        return MoveResult(index, move.task, move.line, line.line if line else None, fired,
                          line.text if line else None, outcome, message, t0, last[0], final)

    def _last_row(self):
        rows = self.trace.rows
        if rows:
            r = rows[-1]
            return (r[0],) + tuple(r[3:9]) + tuple(r[15:21])
        return None

    # ---- the compliance the frame sees ---------------------------------------------------------
    def _decoupler(self, force_idx: list[int]):
        """``rows(R_rel, offset) -> C_FF``: the rows of the task-frame compliance between the
        force directions, recomputed (numpy, a few µs) only when the frame has turned against
        the tool by more than ``_RECOMPUTE`` or its origin has moved 1 mm against the tip."""
        import numpy as np
        tip = np.array(task_compliance(self._compliance, self._centre))  # tool axes, at the tip
        idx = np.array(force_idx)
        state = {"key": None, "rows": None}

        def rows(R_rel: tuple, offset):
            """C_FF as rows, or as its diagonal (a tuple) when it has no off-diagonal terms."""
            key = state["key"]
            if key is not None:
                Rk, ok = key
                # a small turn δ changes the off-diagonal elements 1, 2, 5 by −δz, δy, −δx
                if (abs(R_rel[1] - Rk[1]) + abs(R_rel[2] - Rk[2]) + abs(R_rel[5] - Rk[5]) < _RECOMPUTE
                        and (offset is None or abs(offset[0] - ok[0]) + abs(offset[1] - ok[1])
                             + abs(offset[2] - ok[2]) < 1.0)):
                    return state["rows"]
            C = tip
            if offset is not None:  # about the frame origin: S(o − tip)ᵀ·C·S(o − tip)
                Sh = np.eye(6)
                x, y, z = offset
                Sh[3:, :3] = ((0.0, -z, y), (z, 0.0, -x), (-y, x, 0.0))
                C = Sh.T @ C @ Sh
            Rb = np.zeros((6, 6))
            Rb[:3, :3] = Rb[3:, 3:] = np.reshape(R_rel, (3, 3))
            C = Rb.T @ C @ Rb
            block = C[np.ix_(idx, idx)]
            off = block - np.diag(np.diag(block))
            scale = float(np.max(np.abs(np.diag(block))))
            state["rows"] = (tuple(np.diag(block).tolist()) if not np.any(np.abs(off) > 1e-12 * scale)
                             else block.tolist())
            state["key"] = (R_rel, offset if offset is not None else (0.0, 0.0, 0.0))
            return state["rows"]
        return rows

    # ---- one move ------------------------------------------------------------------------------
    def _run_move(self, index: int, move) -> MoveResult:
        backend, S, T, carry = self.backend, self.S, self.period, self.carry
        read, command, step = backend.read, backend.command, backend.step
        wd, lim, trace, ctrl_c = self.watchdog, self.limits, self.trace, self.ctrl_c
        perf = time.perf_counter
        sqrt = math.sqrt
        dirs = move.directions
        for d in _DIRS:
            if d not in dirs:
                raise CtlRuntimeError(Diagnostic(f"direction `{d}` is not specified in this move",
                                                 move.line, move.col, self.plan.source))
        self.last = None
        space = SPATIAL
        check = C.UntilSet(move.until, S, space).check
        need_disp = _uses(move, "displacement")
        s_force, s_vel, s_pos, s_disp = (space.slot("x", q) for q in ("force", "velocity", "position", "displacement"))
        s_theta = space.slot_theta
        SP = [_nan] * 6
        self._laws = {}
        modes = [dirs[d].mode for d in _DIRS]
        force_idx = [i for i, m in enumerate(modes) if m == "force"]
        laws, outs = {}, []
        for i, d in enumerate(_DIRS):
            outs.append(self._direction6(move, d, i, SP, s_force, s_vel, s_theta, laws))
        if getattr(move, "target", None) is not None:  # `move to`: the profile drives every direction
            outs, ends = self._target(move, SP)
            check = C.UntilSet(move.until, S, space, ends).check
        decouple = self._decoupler(force_idx) if (force_idx and self.decouple) else None
        diag = [dirs[_DIRS[i]].compliance for i in force_idx]  # as designed: the diagonal the frame sees
        caps = [(i, dirs[_DIRS[i]].speed_limit) for i in force_idx
                if getattr(dirs[_DIRS[i]], "speed_limit", None) is not None]
        ff_task, ff_world = _feedforward(move, _DIRS)
        frame = move.frame
        origin_tool = frame.origin != "world"
        o0 = tuple(frame.origin_point or (0.0, 0.0, 0.0))[:3] if not origin_tool else (0.0, 0.0, 0.0)
        if len(o0) < 3:
            o0 = tuple(o0) + (0.0,) * (3 - len(o0))
        tracked = frame.orientation == "tracked"
        follow_tool = frame.orientation == "tool"
        constrain_tool = "tool" in move.constraints
        constrain_frame = "frame" in move.constraints
        turning = tracked and not constrain_frame
        if constrain_frame:
            follow_tool = False
        # the rotations that turn a tracked frame: those in velocity or tracking mode
        turns = [modes[i] in ("velocity", "track") for i in (3, 4, 5)]
        Rtf = None
        tf_prev = None  # the frame's angles at the last tick, to unwrap them as the tool's are
        if tracked and carry.frame == frame.name and carry.frame_az is not None:
            Rtf, tf_prev = carry.frame_az  # spatial: the carried rotation matrix and its angles
        if frame.orientation == "world":
            angles = frame.angle if isinstance(frame.angle, tuple) else (0.0, 0.0, float(frame.angle or 0.0))
            Rtf = from_xyz(*angles)
            tf_prev = tuple(angles)
        fmax2, tmax, vmax2 = lim.force2, lim.torque, lim.velocity2
        tmax2 = tmax * tmax
        delay, pending = self.delay, carry.pending
        mi, line = index, move.line
        t_limit = math.inf if self.max_time is None else self.max_time
        progress, next_progress = self.progress, perf() + 0.1
        rows = trace.rows
        append = rows.append
        t0 = None
        dist = 0.0
        disp = [0.0] * 6
        lo = lp = None
        u = [0.0] * 6
        ticks = 0
        while True:
            wd.beat = perf()
            try:
                st = read()
            except BackendFault as fault:
                raise Fault(fault.kind, fault.message) from None
            except Exception as exc:
                raise Fault("backend error", f"the backend failed in read(): {_describe(exc)}") from None
            try:  # a reading of another shape or of things that are not numbers: a safe stop
                t = st[0]
                pose, tw, wr = st[1], st[2], st[3]
                px, py, pz, pax, pay, paz = pose
                vx, vy, vz, wx, wy, wz = tw
                fx, fy, fz, mx, my, mz = wr
                chk = t + px + py + pz + pax + pay + paz + vx + vy + vz + wx + wy + wz + fx + fy + fz + mx + my + mz
                c = st[4]
                c[0] + c[1] + c[2] + c[3] + c[4] + c[5] + 0.0  # noqa: B018 - numbers, or a TypeError here
            except Exception:
                raise malformed_reading(st) from None
            if chk - chk != 0.0:  # nan or inf somewhere in the reading
                values = (t, *pose, *tw, *wr)
                bad = [n for n, v in zip(_STATE6_FIELDS, values) if not math.isfinite(v)]
                self.last = (t, *pose, *wr)
                raise Fault("non-finite reading", f"non-finite reading from the backend: {', '.join(bad)} "
                            f"at t = {t if math.isfinite(t) else self._t_guess():.3f} s")
            R = st[6] if len(st) > 6 else None
            if R is None or len(R) != 9:
                R = from_xyz(pax, pay, paz)
            if t0 is None:  # first tick of the move
                t0 = t
                if self.t_first is None:
                    self.t_first = t
                self._current = (index, move, t0)
                if Rtf is None:
                    Rtf = R
                if tf_prev is None:  # a new frame: aligned with the tool, whose angles are unwrapped
                    tf_prev = (pax, pay, paz)
                lp = (px, py, pz)
                lo = lp if origin_tool else o0
            # 2. the task frame and the measurements in it
            if follow_tool:
                Rtf = R
            r0, r1, r2, r3, r4, r5, r6, r7, r8 = Rtf
            if origin_tool:
                ox, oy, oz = px, py, pz
                rx = ry = rz = 0.0
                mox, moy, moz = mx, my, mz
                vox, voy, voz = vx, vy, vz
            else:
                ox, oy, oz = o0
                rx, ry, rz = px - ox, py - oy, pz - oz
                mox = mx + ry * fz - rz * fy  # moment about the frame origin: m + r × f
                moy = my + rz * fx - rx * fz
                moz = mz + rx * fy - ry * fx
                vox = vx - (wy * rz - wz * ry)  # the tool's velocity at the origin: v − ω × r
                voy = vy - (wz * rx - wx * rz)
                voz = vz - (wx * ry - wy * rx)
            # into frame axes: Rtfᵀ·vector
            tfx = r0 * fx + r3 * fy + r6 * fz
            tfy = r1 * fx + r4 * fy + r7 * fz
            tfz = r2 * fx + r5 * fy + r8 * fz
            tmx = r0 * mox + r3 * moy + r6 * moz
            tmy = r1 * mox + r4 * moy + r7 * moz
            tmz = r2 * mox + r5 * moy + r8 * moz
            mvx = r0 * vox + r3 * voy + r6 * voz
            mvy = r1 * vox + r4 * voy + r7 * voz
            mvz = r2 * vox + r5 * voy + r8 * voz
            mwx = r0 * wx + r3 * wy + r6 * wz
            mwy = r1 * wx + r4 * wy + r7 * wz
            mwz = r2 * wx + r5 * wy + r8 * wz
            if need_disp:
                dx, dy, dz = px - lp[0], py - lp[1], pz - lp[2]
                disp[0] += r0 * dx + r3 * dy + r6 * dz
                disp[1] += r1 * dx + r4 * dy + r7 * dz
                disp[2] += r2 * dx + r5 * dy + r8 * dz
                if ticks:
                    disp[3] += mwx * T
                    disp[4] += mwy * T
                    disp[5] += mwz * T
                lp = (px, py, pz)
            ddx, ddy, ddz = ox - lo[0], oy - lo[1], oz - lo[2]
            dist += sqrt(ddx * ddx + ddy * ddy + ddz * ddz)
            lo = (ox, oy, oz)
            tm = t - t0
            S[0] = tm
            S[1] = dist
            S[s_force:s_force + 6] = (tfx, tfy, tfz, tmx, tmy, tmz)
            S[s_vel:s_vel + 6] = (mvx, mvy, mvz, mwx, mwy, mwz)
            S[s_pos:s_pos + 6] = pose
            if need_disp:
                S[s_disp:s_disp + 6] = disp
            # supervision of the reading: a limit or the time limit stops the run here, and the
            # reading that stopped it is the trace's last row (commanding zero, as the stop does)
            if (fx * fx + fy * fy + fz * fz > fmax2 or mx * mx + my * my + mz * mz > tmax2
                    or vx * vx + vy * vy + vz * vz > vmax2 or t > t_limit):
                self.last = (t, *pose, *wr)
                joints = st[7] if len(st) > 7 and st[7] else _NO_JOINTS
                append((t, mi, line, px, py, pz, pax, pay, paz, ox, oy, oz, *_frame_angles(Rtf, tf_prev),
                        tfx, tfy, tfz, tmx, tmy, tmz, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0,
                        mvx, mvy, mvz, mwx, mwy, mwz, *SP, S[s_theta], dist, *st[4], *joints))
                if t <= t_limit:
                    raise _explain6(lim, wr, tw)
                raise Fault("time limit", f"the run went beyond its time limit of {t_limit:g} s")
            # 3. the directions (force laws give a rate of force; decoupled below)
            for i in range(6):
                u[i] = outs[i](tm)
            if force_idx:
                g = [u[i] for i in force_idx]
                if decouple is not None:
                    R_rel = tmul(R, Rtf)
                    offset = None
                    if not origin_tool:  # the frame origin relative to the tip, in tool axes
                        offset = (-(R[0] * rx + R[3] * ry + R[6] * rz), -(R[1] * rx + R[4] * ry + R[7] * rz),
                                  -(R[2] * rx + R[5] * ry + R[8] * rz))
                    Cff = decouple(R_rel, offset)
                    if type(Cff) is tuple:  # the block is diagonal here: no coupling to undo
                        for k, i in enumerate(force_idx):
                            u[i] = Cff[k] * g[k]
                    else:
                        for k, i in enumerate(force_idx):
                            row = Cff[k]
                            u[i] = sum(c * gj for c, gj in zip(row, g))
                else:
                    for k, i in enumerate(force_idx):
                        u[i] = diag[k] * g[k]
                for i, cap in caps:  # `limit SPEED`: saturate the decoupled speed (laws in velocity
                    v = u[i]         # form: nothing winds up, see executor._capped_force)
                    u[i] = cap if v > cap else (-cap if v < -cap else v)
            # 4. feedforward, constraints
            if ff_task is not None:
                for i in range(6):
                    u[i] += ff_task[i](tm, None)
            ux, uy, uz, uwx, uwy, uwz = u
            # the frame's angular velocity (frame axes) and the tool's
            fwx = uwx if turns[0] else 0.0
            fwy = uwy if turns[1] else 0.0
            fwz = uwz if turns[2] else 0.0
            if turning and (fwx or fwy or fwz):
                Rm = mul(Rtf, exp(0.5 * T * fwx, 0.5 * T * fwy, 0.5 * T * fwz))
            else:
                Rm = Rtf
            m0, m1, m2, m3, m4, m5, m6, m7, m8 = Rm
            # to world axes: Rm·vector
            Wx = m0 * ux + m1 * uy + m2 * uz
            Wy = m3 * ux + m4 * uy + m5 * uz
            Wz = m6 * ux + m7 * uy + m8 * uz
            if constrain_tool:
                Ox = Oy = Oz = 0.0
            else:
                Ox = r0 * uwx + r1 * uwy + r2 * uwz
                Oy = r3 * uwx + r4 * uwy + r5 * uwz
                Oz = r6 * uwx + r7 * uwy + r8 * uwz
            if ff_world is not None:
                Ox += ff_world[3](tm, None)
                Oy += ff_world[4](tm, None)
                Oz += ff_world[5](tm, None)
            if not origin_tool:  # the tool tip's velocity for a twist taken at the origin: v + ω × r
                Wx += Oy * rz - Oz * ry
                Wy += Oz * rx - Ox * rz
                Wz += Ox * ry - Oy * rx
            if ff_world is not None:
                Wx += ff_world[0](tm, None)
                Wy += ff_world[1](tm, None)
                Wz += ff_world[2](tm, None)
            # the commanded twist in frame axes, for the trace
            cvx = m0 * Wx + m3 * Wy + m6 * Wz
            cvy = m1 * Wx + m4 * Wy + m7 * Wz
            cvz = m2 * Wx + m5 * Wy + m8 * Wz
            cwx = r0 * Ox + r3 * Oy + r6 * Oz
            cwy = r1 * Ox + r4 * Oy + r7 * Oz
            cwz = r2 * Ox + r5 * Oy + r8 * Oz
            # 5. command, integrate the frame
            twist = Twist6(Wx, Wy, Wz, Ox, Oy, Oz)
            if delay:
                pending.append(twist)
                twist = pending.pop(0) if len(pending) > delay else _ZERO6
            try:
                command(twist)
            except BackendFault as fault:
                raise Fault(fault.kind, fault.message) from None
            except Exception as exc:
                raise Fault("backend error", f"the backend failed in command(): {_describe(exc)}") from None
            tf_angles = tf_prev = _frame_angles(Rtf, tf_prev)
            if turning and (fwx or fwy or fwz):
                Rtf = mul(Rtf, exp(T * fwx, T * fwy, T * fwz))
                if not ticks & 255:
                    Rtf = orthonormalise(Rtf)
            # 6. until, 7. trace
            fired = check()
            cmd = st[4]
            joints = st[7] if len(st) > 7 and st[7] else _NO_JOINTS
            append((t, mi, line, px, py, pz, pax, pay, paz, ox, oy, oz, *tf_angles,
                    tfx, tfy, tfz, tmx, tmy, tmz, cvx, cvy, cvz, cwx, cwy, cwz,
                    mvx, mvy, mvz, mwx, mwy, mwz, *SP, S[s_theta], dist, *cmd, *joints))
            if fired >= 0:
                break
            try:
                step()
            except BackendFault as fault:
                raise Fault(fault.kind, fault.message) from None
            except Exception as exc:
                raise Fault("backend error", f"the backend failed in step(): {_describe(exc)}") from None
            if wd.fired:
                raise BackendHang(f"the backend did not answer within {wd.timeout:g} s")
            if ctrl_c.requested:
                raise KeyboardInterrupt
            ticks += 1
            if not ticks & 63:
                if len(rows) >= BLOCK:
                    self._pack_trace()  # a trace that cannot be written is a safe stop (executor.py)
                    rows = trace.rows
                    append = rows.append
                if progress is not None and perf() > next_progress:
                    next_progress = perf() + 0.1
                    progress(t, mi)
        # the move ended at this tick
        wd.beat = 0.0
        self.last = (t, px, py, pz, pax, pay, paz, tfx, tfy, tfz, tmx, tmy, tmz)
        u_line = move.until[fired]
        outcome = u_line.outcome
        message = u_line.message if outcome == "fail" else None
        trace.mark(f"{outcome}@{u_line.line}")
        carry.frame = frame.name
        carry.frame_az = (Rtf, tf_prev) if tracked else None
        carry.laws = dict(self._laws)
        self._current = None
        result = self._result(index, move, t0, fired, outcome, message)
        try:
            step()
        except BackendFault as fault:
            raise Fault(fault.kind, fault.message) from None
        except Exception as exc:
            raise Fault("backend error", f"the backend failed in step(): {_describe(exc)}") from None
        return result

    def _direction6(self, move, d: str, i: int, SP: list, s_force: int, s_vel: int, s_theta: int, laws: dict):
        """The closure ``out(tm)`` of direction ``d``: a velocity, a rate of force (force
        directions, before the decoupling), or a tracking rate."""
        plan = move.directions[d]
        S, T = self.S, self.period
        setpoint = _setpoint(plan)
        if plan.mode == "velocity":
            return _velocity_out(setpoint, SP, i)
        if plan.mode == "force":
            law = make_force_law(plan.law, 1.0, T)  # unit compliance: the decoupling applies C
            slot = s_force + i
            law.carry_from(self.carry.laws.get(d), 0.0, S[slot])
            self._laws[d] = law
            return _force_out(law.update, setpoint, slot, S, SP, i)
        if plan.mode == "track":
            a, b = PERPENDICULAR[d]
            modes = {"x": move.directions[a].mode, "y": move.directions[b].mode}
            values = {"x": _representative(move.directions[a]), "y": _representative(move.directions[b])}
            estimate = make_estimator(plan.source or "velocity", modes, values).estimate
            update = make_track_law(plan.law, T).update
            ia, ib = SPATIAL.index(a), SPATIAL.index(b)
            fa, fb, va, vb = s_force + ia, s_force + ib, s_vel + ia, s_vel + ib

            def track(tm):
                theta = estimate(S[fa], S[fb], S[va], S[vb])
                S[s_theta] = theta
                return update(theta, 0.0)
            return track
        raise CtlRuntimeError(Diagnostic(f"unknown mode {plan.mode!r} for `{d}`", move.line,
                                         move.col, self.plan.source))


def _explain6(lim, wrench, twist) -> Fault:
    """The fault of a spatial reading beyond a limit."""
    fx, fy, fz, mx, my, mz = wrench
    f = math.hypot(fx, fy, fz)  # no overflow to inf for a reading near 1e308
    if f > lim.force:
        return Fault("force limit", f"force limit exceeded: |F| = {amount(f)} N > {lim.force:g} N")
    m = math.hypot(mx, my, mz)
    if m > lim.torque:
        return Fault("torque limit", f"torque limit exceeded: |M| = {amount(m)} N*mm > {lim.torque:g} N*mm")
    v = math.sqrt(twist[0] ** 2 + twist[1] ** 2 + twist[2] ** 2)
    return Fault("velocity limit", f"velocity limit exceeded: |v| = {amount(v)} mm/s > {lim.velocity:g} mm/s")
