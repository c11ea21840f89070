# executor.py - the tick loop: runs a TaskPlan's moves against a backend (DESIGN.md §5, paper Fig. 8)
"""Execute a :class:`~ctl_lang.compiler.plan.TaskPlan` tick by tick.

One tick of a move (the flowchart of part II, Fig. 8):

1. ``read()`` the backend: time, tool pose and twist, wrench (world frame); supervision of the
   reading (non-finite values, force / torque / velocity limits) → safe stop;
2. place the task frame (origin at the tool or at a world point; orientation tracked, fixed to
   the tool or fixed to the world) and express the wrench (about the frame origin) and the tool
   twist (at the frame origin) in its axes;
3. per direction: velocity → its setpoint; force → its law on ``F_d − F`` (laws.py); track →
   estimator (tracking.py) + law, giving the frame's angular velocity;
4. assemble the tool twist and the frame twist, apply the motion constraints (``constrain tool
   | frame orientation fixed to world``) and add the feedforward velocity (task frame, or world
   with ``in world``);
5. send the tool twist (world frame, taken at the tool) to the backend — at once, or after
   ``delay`` ticks when asked to model a computation delay — and integrate the frame;
6. evaluate the move's ``until`` lines (``for`` timers; the first line in source order that
   fires wins);
7. append one trace row; ``step()`` the backend.

Moves follow each other with no reset: the robot state, the task frame of a move that uses the
same frame as the previous one, and the error history of a direction that stays
force-controlled carry over (``RunResult.carry`` hands them to a later ``execute`` call).

Outcomes: ``next`` starts the next move; ``done`` ends the task the move belongs to (its
remaining moves, and those of tasks it runs, are skipped) and the program goes on after that
``run``; ``fail`` ends the whole program (exit code 1). A fault ends it in a safe stop (exit 3,
see :mod:`ctl_lang.runtime.supervise`). A program with ``retry``, ``if`` or ``let`` has a
``plan.flow``, walked by :mod:`ctl_lang.runtime.flow` (a ``fail`` then ends the innermost try).

Frame orientation ``tracked`` starts aligned with the tool's orientation, unless the previous
move ran in the same tracked frame: then it keeps where that move left it (so an approach and
the contour move that follows share one frame).
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field
from typing import Callable, NamedTuple, Optional

from ..backends.base import BackendOptions, Twist
from ..errors import CtlRuntimeError, Diagnostic
from ..expr import UndefinedValue, compile_expr
from ..space import PLANAR
from . import conditions as C
from .laws import PILaw, make_force_law, make_track_law
from .supervise import BackendHang, CtrlC, Fault, Limits, Watchdog, default_watchdog, nonfinite_fields
from .tracking import make_estimator
from .trace import BLOCK, Trace, TraceWriter

__all__ = ["execute", "RunResult", "MoveResult", "Carry", "EXIT_CODES"]

EXIT_CODES = {"done": 0, "fail": 1, "stopped": 3}
_DIRS = PLANAR.directions
_ZERO = Twist(0.0, 0.0, 0.0)
_nan = math.nan


class MoveResult(NamedTuple):
    """What one move did."""

    index: int  # position in the run sequence
    task: str  # task the move belongs to
    line: int  # source line of the move
    fired_line: Optional[int]  # line of the `until` that fired (None: none fired — stopped)
    fired_index: Optional[int]  # index of that line within the move's `until`
    fired_text: Optional[str]  # its condition as source text, e.g. "y force > 9 N for 0.2 s"
    outcome: str  # next | done | fail | stopped
    message: Optional[str]  # the fail message, or the cause of a stop
    t_start: float  # backend time of the move's first tick, s
    t_end: float  # backend time of its last tick, s
    final: dict  # last reading: fx, fy, mz (task frame), x, y, az (tool pose, world)

    def to_json(self) -> dict:
        return {"task": self.task, "line": self.line, "fired_line": self.fired_line,
                "fired": self.fired_text, "outcome": self.outcome, "message": self.message,
                "t_start": self.t_start, "t_end": self.t_end, "final": dict(self.final)}


@dataclass
class Carry:
    """State that carries from one move to the next (and from one ``execute`` to the next).

    ``frame`` / ``frame_az``: the last move's frame name and its orientation when tracked;
    ``laws``: per direction, the force law of the last move if it controlled that direction in
    force (its error history continues); ``pending``: twists computed but not yet sent (delay).
    """

    frame: Optional[str] = None
    frame_az: Optional[float] = None
    laws: dict = field(default_factory=dict)
    pending: list = field(default_factory=list)


@dataclass
class RunResult:
    """The result of :func:`execute`.

    ``outcome`` is ``done``, ``fail`` or ``stopped`` (safe stop); ``message`` says why for fail
    and stopped; ``cause`` is the short kind of a stop (``force limit``, ``torque limit``,
    ``velocity limit``, ``non-finite reading``, ``backend error``, ``backend hang``,
    ``interrupted``, ``time limit``, ``undefined value`` — an expression of a setpoint or an
    ``until`` line without a finite value, e.g. a division by zero); ``moves`` lists every move that ran; ``trace`` holds the
    columns (and ``trace.path`` the CSV written); ``carry`` continues a session.
    """

    outcome: str
    message: str
    moves: list[MoveResult]
    trace: Trace
    cause: Optional[str] = None
    carry: Carry = field(default_factory=Carry)
    wall_time: float = 0.0  # s of wall clock spent in the tick loop
    sim_time: float = 0.0  # s of backend time covered
    # the top-level `let`s the run reached: name -> (value, canonical unit or None); the REPL
    # keeps them for the entries after (runtime/flow.py)
    lets: dict = field(default_factory=dict)
    # a program with control flow: the moves as they ran (a retried move once per try), the
    # trace's `move` column and MoveResult.index count these; None: `plan.sequence` is that list
    executed: Optional[list] = None

    @property
    def exit_code(self) -> int:
        return EXIT_CODES[self.outcome]

    @property
    def trace_path(self) -> Optional[str]:
        return self.trace.path

    def to_json(self) -> dict:
        """The documented ``ctl run --json`` form (DESIGN.md §7)."""
        return {"outcome": self.outcome, "message": self.message,
                "moves": [m.to_json() for m in self.moves], "trace": self.trace.path}


class _Ended(Exception):
    """Internal: the program ends (fail) — carries the message."""


def execute(plan, backend, *, seed: int = 0, base_dir: Optional[str] = None,
            trace_path: Optional[str] = None, reset: bool = True, carry: Optional[Carry] = None,
            watchdog: Optional[float] = None, progress: Optional[Callable[[float, int], None]] = None,
            max_time: Optional[float] = None, options: Optional[BackendOptions] = None,
            delay: Optional[int] = None, decouple: bool = True) -> RunResult:
    """Run ``plan.sequence`` against ``backend``; returns a :class:`RunResult` (never raises for
    a fault or Ctrl-C: those give outcome ``stopped``).

    ``seed`` and ``base_dir`` go into the :class:`BackendOptions` of ``backend.reset`` (or give
    ``options`` whole). ``reset=False`` starts from the backend as it is (the REPL): time goes on
    from its clock; pass the previous result's ``carry`` to continue its frame and laws.
    ``trace_path``: the CSV to stream the trace to (None: keep it in memory only).
    ``watchdog``: seconds of wall clock a tick may take (default ``max(10 T, 0.5 s)``; 0: off).
    ``progress(t, move_index)`` is called about every 0.1 s of wall clock. ``max_time``: stop
    (outcome ``stopped``, cause ``time limit``) when a run goes beyond this much backend time.
    ``delay``: ticks between a reading and the command computed from it; by default
    ``plan.robot.delay``, the delay the compiler's stability check assumed (0: the command is
    sent in the tick of its reading — the paper's robot has negligible dead time, §5).
    A spatial backend runs the 6-D tick loop of :mod:`ctl_lang.runtime.spatial`; ``decouple``
    (spatial only, default on) applies the compliance matrix's force block to the force laws'
    outputs (part II's ``K⁻¹``); off, each law uses its own diagonal compliance only.
    """
    if reset:
        backend.reset(options or BackendOptions(robot=plan.robot, world=plan.world, seed=seed,
                                                base_dir=base_dir))
    space = getattr(backend, "space", "planar")
    plan_space = getattr(plan.world, "space", "planar") or "planar"
    if space not in ("planar", "spatial") or space != plan_space:
        raise CtlRuntimeError(Diagnostic(f"the program is {plan_space} but the backend is {space!r}",
                                         file=plan.source,
                                         hint="a spatial world (wall3d, contour3d, insertion3d, an MJCF file) "
                                              "runs on a spatial backend such as `mujoco`"))
    if delay is None:
        delay = getattr(plan.robot, "delay", 0)
    if space == "spatial":
        from .spatial import SpatialRunner
        runner = SpatialRunner(plan, backend, trace_path, carry or Carry(), watchdog, progress, max_time,
                               delay, decouple=decouple)
    else:
        runner = _Runner(plan, backend, trace_path, carry or Carry(), watchdog, progress, max_time, delay)
    return runner.run()


class _Runner:
    """One execution: the backend, the trace, the slots, and the move sequence."""

    SPACE = PLANAR  # a subclass for another space brings its own tick loop (runtime/spatial.py)
    ZERO = _ZERO  # the twist of a stop

    def __init__(self, plan, backend, trace_path, carry, watchdog, progress, max_time, delay):
        self.plan = plan
        self.backend = backend
        self.period = float(getattr(backend, "period", 0.0) or plan.robot.period)
        self.trace = TraceWriter(trace_path, self.SPACE.trace_columns)
        self.carry = carry
        self.limits = Limits(_supervision_limits(plan.robot))
        self.delay = int(delay or 0)
        realtime = bool(getattr(backend, "realtime", False))  # a robot; the simulators are not
        self.watchdog = Watchdog(default_watchdog(self.period, realtime) if watchdog is None else watchdog)
        self.ctrl_c = CtrlC()
        self.progress = progress
        self.max_time = max_time
        self.S = [0.0] * self.SPACE.n_slots
        self.moves: list[MoveResult] = []
        self.last = None  # last reading: (t, x, y, az, fx, fy, mz) for `final`
        self.t_first = None
        self.lets: dict = {}  # the top-level `let`s reached (runtime/flow.py)
        self.executed: Optional[list] = None  # with a flow: the MovePlans in the order they ran

    # ---- the sequence ------------------------------------------------------------------------
    def run(self) -> RunResult:
        seq = self.plan.sequence
        outcome, message, cause = "done", "", None
        wall0 = time.perf_counter()
        try:
            with self.watchdog, self.ctrl_c:  # Ctrl-C: a flag the tick loop polls (supervise.py)
                i = 0
                flow = getattr(self.plan, "flow", None)
                if flow is not None:  # retry / if / let: the flow's steps (runtime/flow.py)
                    from .flow import run_flow
                    outcome, message = run_flow(self, flow)
                    i = len(seq)
                while i < len(seq):
                    result = self._run_move(i, seq[i])
                    self.moves.append(result)
                    if result.outcome == "fail":
                        outcome = "fail"
                        message = result.message or f"move at line {result.line} failed"
                        break
                    i = _invocation_end(self.plan, seq, i) if result.outcome == "done" else i + 1
                self.watchdog.beat = 0.0
                self._command_zero()
            if outcome == "done":
                message = f"{len(self.moves)} move{'s' if len(self.moves) != 1 else ''} done"
        except Fault as fault:
            outcome, message, cause = "stopped", fault.message, fault.kind
        except UndefinedValue as undefined:  # e.g. `x force / y force` with no y force yet
            where = f"line {undefined.line}: " if undefined.line else ""
            outcome, message, cause = "stopped", where + undefined.message, "undefined value"
        except BackendHang as hang:
            outcome, message, cause = "stopped", str(hang), "backend hang"
        except KeyboardInterrupt:  # Ctrl-C, SIGTERM or SIGHUP (supervise.CtrlC)
            outcome, message, cause = "stopped", self.ctrl_c.describe(), "interrupted"
        except SystemExit as exc:  # a backend's sys.exit(): it gave up, the robot still stops
            outcome, message, cause = "stopped", f"the backend called exit({exc.code!r})", "backend error"
        if outcome == "stopped":
            message = "safe stop: " + message
            self._safe_stop(message)
        with CtrlC():  # a signal now is noted, not raised: the trace is written to its end first
            trace, trace_error = self._finish_trace()
        if trace_error and outcome == "done":  # the robot is at rest already; say the trace is lost
            outcome, message, cause = "stopped", "safe stop: " + trace_error, "trace error"
        last = self.last or self._last_row()
        sim = (last[0] - self.t_first) if last and self.t_first is not None else 0.0
        return RunResult(outcome, message, self.moves, trace, cause, self.carry,
                         wall_time=time.perf_counter() - wall0, sim_time=sim, lets=dict(self.lets),
                         executed=self.executed)

    def read_now(self):
        """One reading outside the tick loop (for an ``if`` or a ``let``) under the same
        supervision: timed by the watchdog, and a backend that raises is a safe stop."""
        wd = self.watchdog
        wd.beat = time.perf_counter()
        try:
            return self.backend.read()
        except Exception as exc:
            raise Fault("backend error", f"the backend failed in read(): {_describe(exc)}") from None
        finally:
            wd.beat = 0.0
            if wd.fired:
                raise BackendHang(f"the backend did not answer within {wd.timeout:g} s")

    def _pack_trace(self) -> None:
        """Write a block of the trace; a file that fails (disk full, gone) is a safe stop."""
        try:
            self.trace.pack()
        except OSError as exc:
            self._drop_trace_file()
            raise Fault("trace error", f"cannot write the trace {self.trace.path}: "
                                       f"{exc.strerror or exc}") from None

    def _finish_trace(self):
        """``(Trace, None)``, or ``(Trace kept in memory, why the file failed)``."""
        try:
            return self.trace.finish(), None
        except OSError as exc:
            self._drop_trace_file()
            return self.trace.finish(), f"cannot write the trace {self.trace.path}: {exc.strerror or exc}"

    def _drop_trace_file(self) -> None:
        """Stop writing the trace file after an error (the rows stay in memory)."""
        broken, self.trace._file = self.trace._file, None
        try:
            broken.close()
        except (OSError, AttributeError):
            pass

    def _command_zero(self) -> None:
        """End of the program: the robot stops where it is (the pending commands are dropped)."""
        self.carry.pending = []
        try:
            self.backend.command(self.ZERO)
        except Exception as exc:
            raise Fault("backend error", f"the backend failed in command(): {_describe(exc)}") from None

    def _safe_stop(self, message: str) -> None:
        """Command zero velocity even if the backend is broken; record the stopped move."""
        self.carry.pending = []
        wd = self.watchdog
        try:  # a Ctrl-C now must not cut the stop short: CtrlC only notes it
            with CtrlC(), Watchdog(wd.timeout) as guard:  # nor a hung backend hang it
                guard.beat = time.perf_counter()
                self.backend.command(self.ZERO)
                guard.beat = 0.0
        except (Exception, BackendHang, KeyboardInterrupt):
            pass
        if self._current is not None:
            index, move, t0 = self._current
            self.moves.append(self._result(index, move, t0, None, "stopped", message))
            self.trace.mark("stopped")
            self._current = None

    _current = None

    def _result(self, index, move, t0, fired, outcome, message) -> MoveResult:
        last = self.last or self._last_row() or (t0, _nan, _nan, _nan, _nan, _nan, _nan)
        final = {"fx": last[4], "fy": last[5], "mz": last[6], "x": last[1], "y": last[2],
                 "az": last[3]}
        line = move.until[fired] if fired is not None else None
        return MoveResult(index, move.task, move.line, line.line if line else None, fired,
                          line.text if line else None, outcome, message, t0, last[0], final)

    # ---- one move ----------------------------------------------------------------------------
    def _run_move(self, index: int, move) -> MoveResult:
        backend, S, T, carry = self.backend, self.S, self.period, self.carry
        read, command, step = backend.read, backend.command, backend.step
        wd, lim, trace, ctrl_c = self.watchdog, self.limits, self.trace, self.ctrl_c
        perf = time.perf_counter
        cos, sin, hypot = math.cos, math.sin, math.hypot
        dirs = move.directions
        for d in _DIRS:
            if d not in dirs:
                raise CtlRuntimeError(Diagnostic(f"direction `{d}` is not specified in this move",
                                                 move.line, move.col, self.plan.source))
        self.last = None
        check = C.UntilSet(move.until, S).check
        need_disp = _uses(move, "displacement")
        SP = [_nan, _nan, _nan]
        self._laws = {}
        out_x, out_y, out_az = (self._direction(move, d, i, SP) for i, d in enumerate(_DIRS))
        if getattr(move, "target", None) is not None:  # `move to`: the profile drives every direction
            (out_x, out_y, out_az), ends = self._target(move, SP)
            check = C.UntilSet(move.until, S, PLANAR, ends).check
        ff_task, ff_world = _feedforward(move)
        frame = move.frame
        origin_tool = frame.origin != "world"
        ox0, oy0 = (frame.origin_point or (0.0, 0.0)) if not origin_tool else (0.0, 0.0)
        tracked = frame.orientation == "tracked"
        follow_tool = frame.orientation == "tool"
        constrain_tool = "tool" in move.constraints
        constrain_frame = "frame" in move.constraints
        fmax2, tmax, vmax2 = lim.force2, lim.torque, lim.velocity2
        delay, pending = self.delay, carry.pending
        mi, line = index, move.line
        t_limit = math.inf if self.max_time is None else self.max_time
        progress, next_progress = self.progress, perf() + 0.1
        # the frame of the first tick is decided at the first reading (it needs the tool pose)
        tfaz = None
        if tracked and carry.frame == frame.name and carry.frame_az is not None:
            tfaz = carry.frame_az
        if frame.orientation == "world":
            tfaz = float(frame.angle or 0.0)
        turning = tracked and not constrain_frame  # the frame's orientation integrates its twist
        if constrain_frame:
            follow_tool = False
        rows = trace.rows
        append = rows.append
        t0 = None
        dist = dx = dy = 0.0
        lox = loy = lpx = lpy = paz0 = 0.0
        ticks = 0
        while True:
            wd.beat = perf()
            try:
                st = read()
            except Exception as exc:
                raise Fault("backend error", f"the backend failed in read(): {_describe(exc)}") from None
            try:  # a reading of another shape or of things that are not numbers: a safe stop
                t, (px, py, paz), (wvx, wvy, wwz), (wfx, wfy, wmz), cmd = st[:5]
                chk = t + px + py + paz + wvx + wvy + wwz + wfx + wfy + wmz
                cmd[0] + cmd[1] + cmd[2] + 0.0  # noqa: B018 - numbers, or a TypeError here
            except Exception:
                raise malformed_reading(st) from None
            if chk - chk != 0.0:  # nan or inf somewhere in the reading
                bad = nonfinite_fields((t, px, py, paz, wvx, wvy, wwz, wfx, wfy, wmz))
                self.last = (t, px, py, paz, wfx, wfy, wmz)
                raise Fault("non-finite reading", f"non-finite reading from the backend: "
                            f"{', '.join(bad)} at t = {t if math.isfinite(t) else self._t_guess():.3f} s")
            if t0 is None:  # first tick of the move
                t0 = t
                if self.t_first is None:
                    self.t_first = t
                self._current = (index, move, t0)
                if tfaz is None:
                    tfaz = paz
                lpx, lpy, paz0 = px, py, paz
                lox, loy = (px, py) if origin_tool else (ox0, oy0)
            # 2. the task frame and the measurements in it
            if follow_tool:
                tfaz = paz
            c = cos(tfaz)
            s = sin(tfaz)
            if origin_tool:
                ox, oy, rx, ry = px, py, 0.0, 0.0
            else:
                ox, oy = ox0, oy0
                rx, ry = px - ox, py - oy
            fx = c * wfx + s * wfy
            fy = c * wfy - s * wfx
            mz = wmz + rx * wfy - ry * wfx  # moment about the frame origin
            vox = wvx + wwz * ry  # the tool's velocity carried to the frame origin
            voy = wvy - wwz * rx
            mvx = c * vox + s * voy
            mvy = c * voy - s * vox
            if need_disp:
                ddx, ddy = px - lpx, py - lpy
                dx += c * ddx + s * ddy
                dy += c * ddy - s * ddx
                lpx, lpy = px, py
            dist += hypot(ox - lox, oy - loy)
            lox, loy = ox, oy
            tm = t - t0
            S[0:14] = (tm, dist, fx, fy, mz, mvx, mvy, wwz, px, py, paz, dx, dy, paz - paz0)
            # supervision of the reading: a limit or the time limit stops the run here, and the
            # reading that stopped it is the trace's last row (commanding zero, as the stop does)
            if wfx * wfx + wfy * wfy > fmax2 or abs(wmz) > tmax or wvx * wvx + wvy * wvy > vmax2 or t > t_limit:
                self.last = (t, px, py, paz, wfx, wfy, wmz)
                append((t, mi, line, px, py, paz, ox, oy, tfaz, fx, fy, mz, 0.0, 0.0, 0.0,
                        mvx, mvy, wwz, SP[0], SP[1], SP[2], S[14], dist, cmd[0], cmd[1], cmd[2]))
                if t <= t_limit:
                    raise lim.explain(wfx, wfy, wmz, wvx, wvy)
                raise Fault("time limit", f"the run went beyond its time limit of {t_limit:g} s")
            # 3. the directions
            ux = out_x(tm)
            uy = out_y(tm)
            uw = out_az(tm)
            # 4. assemble, constrain, feed forward
            if ff_task is not None:
                ux += ff_task[0](tm, None)
                uy += ff_task[1](tm, None)
                uw += ff_task[2](tm, None)
            tool_w = 0.0 if constrain_tool else uw
            frame_w = uw
            if ff_world is not None:
                fw = ff_world[2](tm, None)
                tool_w += fw
                frame_w += fw
            if turning and frame_w != 0.0:
                # the frame turns during the coming period while the twist sent is held: express
                # the twist with the frame's orientation at the middle of the period
                mid = tfaz + 0.5 * T * frame_w
                cc, ss = cos(mid), sin(mid)
            else:
                cc, ss = c, s
            wx = cc * ux - ss * uy
            wy = ss * ux + cc * uy
            if not origin_tool:  # the tool point of a twist taken at the frame origin
                wx -= tool_w * ry
                wy += tool_w * rx
            if ff_world is not None:
                wx += ff_world[0](tm, None)
                wy += ff_world[1](tm, None)
                ux, uy = cc * wx + ss * wy, cc * wy - ss * wx
            # 5. command, integrate the frame
            twist = Twist(wx, wy, tool_w)
            if delay:
                pending.append(twist)
                twist = pending.pop(0) if len(pending) > delay else _ZERO
            try:
                command(twist)
            except Exception as exc:
                raise Fault("backend error", f"the backend failed in command(): {_describe(exc)}") from None
            row_az = tfaz
            if turning:
                tfaz += frame_w * T
            # 7. trace, then 6. until: the row is kept even when a condition has no value
            append((t, mi, line, px, py, paz, ox, oy, row_az, fx, fy, mz, ux, uy, tool_w,
                    mvx, mvy, wwz, SP[0], SP[1], SP[2], S[14], dist, cmd[0], cmd[1], cmd[2]))
            fired = check()
            if fired >= 0:
                break
            try:
                step()
            except Exception as exc:
                raise Fault("backend error", f"the backend failed in step(): {_describe(exc)}") from None
            if wd.fired:  # the non-preemptive watchdog (no signal possible here)
                raise BackendHang(f"the backend did not answer within {wd.timeout:g} s")
            if ctrl_c.requested:  # Ctrl-C, raised here: between backend calls (supervise.CtrlC)
                raise KeyboardInterrupt
            ticks += 1
            if not ticks & 63:
                if len(rows) >= BLOCK:
                    self._pack_trace()
                    rows = trace.rows
                    append = rows.append
                if progress is not None and perf() > next_progress:
                    next_progress = perf() + 0.1
                    progress(t, mi)
        # the move ended at this tick
        wd.beat = 0.0
        self.last = (t, px, py, paz, fx, fy, mz)
        u = move.until[fired]
        outcome = u.outcome
        message = u.message if outcome == "fail" else None
        trace.mark(f"{outcome}@{u.line}")
        carry.frame = frame.name
        carry.frame_az = tfaz if tracked else None
        carry.laws = {d: law for d, law in self._laws.items()}
        self._current = None
        result = self._result(index, move, t0, fired, outcome, message)
        try:
            step()  # the last command runs for its period, as every other
        except Exception as exc:
            raise Fault("backend error", f"the backend failed in step(): {_describe(exc)}") from None
        return result

    def _t_guess(self) -> float:
        last = self.last or self._last_row()
        return last[0] if last else 0.0

    def _last_row(self):
        """(t, x, y, az, fx, fy, mz) of the last trace row, or None (a stop between readings)."""
        rows = self.trace.rows
        if rows:
            r = rows[-1]
            return (r[0], r[3], r[4], r[5], r[9], r[10], r[11])
        return None

    _laws: dict = {}

    def _target(self, move, SP: list):
        """The direction closures and the two ends of a `move to` (runtime/moveto.py)."""
        from .moveto import target_laws
        target = move.target
        values = tuple(float(compile_expr(v)(0.0, None)) for v in target.values)
        robot = self.plan.robot
        lag = 2.0 * robot.zeta / robot.omega  # the position loop's lag behind a ramp
        outs, on_pose, stalled = target_laws(_Target(target.frame, values, target.speed), self.S, self.SPACE,
                                             SP, lag, robot.resolution)
        return outs, {"on_pose": on_pose, "stalled": stalled}

    def _direction(self, move, d: str, i: int, SP: list):
        """The closure ``out(tm) -> velocity`` of direction ``d`` (writing its setpoint to SP[i])."""
        plan = move.directions[d]
        S, T = self.S, self.period
        setpoint = _setpoint(plan)
        if plan.mode == "velocity":
            return _velocity_out(setpoint, SP, i)
        if plan.mode == "force":
            law = make_force_law(plan.law, plan.compliance, T)
            slot = C.SLOT_FORCE[d]
            previous = self.carry.laws.get(d)
            law.carry_from(previous, 0.0, S[slot])
            self._laws[d] = law
            update = law.update
            if getattr(plan, "speed_limit", None) is not None:
                return _capped_force(update, setpoint, slot, S, SP, i, plan.speed_limit)
            if isinstance(setpoint, float):
                SP[i] = fd = setpoint
                if type(law) is PILaw:  # the common case, written out: no method call per tick
                    a, b = law.a, law.b

                    def pi(tm):
                        # laws.PILaw.update: the P term on the measured force (setpoint weight 0)
                        F = S[slot]
                        e = fd - F
                        Fp = law.F_prev
                        v = b * e if Fp is None else b * e - a * (F - Fp)
                        law.e_prev = e
                        law.F_prev = F
                        return v
                    return pi
            return _force_out(update, setpoint, slot, S, SP, i)
        if plan.mode == "track":
            if d != "az":
                raise CtlRuntimeError(Diagnostic(
                    f"tracking is implemented for the rotation `az` only, not `{d}`",
                    move.line, move.col, self.plan.source))
            modes = {k: p.mode for k, p in move.directions.items()}
            values = {k: _representative(p) for k, p in move.directions.items()}
            estimator = make_estimator(plan.source or "velocity", modes, values)
            estimate = estimator.estimate
            tlaw = make_track_law(plan.law, T)
            update = tlaw.update

            def track(tm):
                theta = estimate(S[2], S[3], S[5], S[6])
                S[14] = theta
                return update(theta, 0.0)
            return track
        raise CtlRuntimeError(Diagnostic(f"unknown mode {plan.mode!r} for `{d}`", move.line,
                                         move.col, self.plan.source))


def _velocity_out(setpoint, SP: list, i: int):
    """``out(tm)`` of a velocity direction: its setpoint (constant or varying), noted in SP[i]."""
    if isinstance(setpoint, float):
        SP[i] = setpoint
        return lambda tm, v=setpoint: v
    f = setpoint

    def velocity(tm):
        SP[i] = value = f(tm, None)
        return value
    return velocity


def _force_out(update, setpoint, slot: int, S: list, SP: list, i: int):
    """``out(tm)`` of a force direction: its law ``update(e, F)`` on ``F_d − F`` read from S[slot]."""
    if isinstance(setpoint, float):
        SP[i] = fd = setpoint
        return lambda tm: update(fd - S[slot], S[slot])
    f = setpoint

    def force(tm):
        SP[i] = fd = f(tm, None)
        F = S[slot]
        return update(fd - F, F)
    return force


def _capped_force(update, setpoint, slot: int, S: list, SP: list, i: int, cap: float):
    """A force direction with ``limit SPEED``: its law's output saturated at ±``cap``.

    The laws run in velocity form (laws.py): the only integrator is the position setpoint,
    and it integrates the saturated output, so nothing winds up while the cap holds and the
    law leaves saturation as soon as its own output falls below the cap (anti-windup by
    construction; the law's history, the last force, is the measured one either way).
    """
    lo, hi = -cap, cap
    if isinstance(setpoint, float):
        SP[i] = fd = setpoint

        def capped(tm):
            F = S[slot]
            v = update(fd - F, F)
            return hi if v > hi else (lo if v < lo else v)
        return capped
    f = setpoint

    def capped_varying(tm):
        SP[i] = fd = f(tm, None)
        F = S[slot]
        v = update(fd - F, F)
        return hi if v > hi else (lo if v < lo else v)
    return capped_varying


class _Target(NamedTuple):
    """A `move to` target with its components as numbers (canonical mm, rad)."""

    frame: str
    values: tuple
    speed: float


def _supervision_limits(robot) -> dict:
    """The program's limits with the defaults for the kinds it leaves out (plan.DEFAULT_LIMITS)."""
    method = getattr(robot, "supervision_limits", None)
    return method() if callable(method) else dict(robot.limits or {})


def _uses(move, quantity: str) -> bool:
    """Whether any `until` line of the move measures ``quantity`` (costly ones are skipped)."""
    from ..syntax import ast
    return any(isinstance(n, ast.Measure) and n.quantity == quantity
               for u in move.until if u.cond is not None for n in ast.walk(u.cond))


def _setpoint(plan):
    """A float for a constant setpoint, or a compiled closure ``f(t, m)`` for a varying one."""
    if plan.setpoint_expr is not None:
        return compile_expr(plan.setpoint_expr)
    return float(plan.setpoint or 0.0)


def _representative(plan) -> float:
    """A setpoint value that stands for the move (its sign and size orient tracking)."""
    if plan.setpoint_expr is not None:
        f = compile_expr(plan.setpoint_expr)
        return float(f(1e9, None))  # where a ramp ends
    return float(plan.setpoint or 0.0)


def _feedforward(move, directions: tuple[str, ...] = _DIRS):
    """Per-direction feedforward closures (task frame, world frame) in the order of
    ``directions`` (the planar ones by default); None when there is none."""
    if not move.feedforward:
        return None, None
    zero = lambda tm, m: 0.0  # noqa: E731
    task, world = [zero] * len(directions), [zero] * len(directions)
    has_task = has_world = False
    for ff in move.feedforward:
        f = compile_expr(ff.value)
        target = world if ff.in_world else task
        k = directions.index(ff.direction)
        previous = target[k]
        target[k] = f if previous is zero else (lambda tm, m, a=previous, b=f: a(tm, m) + b(tm, m))
        has_world |= ff.in_world
        has_task |= not ff.in_world
    return (task if has_task else None), (world if has_world else None)


def _invocation_end(plan, seq, i: int) -> int:
    """Index of the first move after the task invocation that move ``i`` belongs to.

    ``plan.tasks[name]`` is the task's whole expansion (with the tasks it runs); the invocation
    is the window of the sequence that holds move ``i`` and matches that expansion move for
    move (task, line). Without an expansion, consecutive moves of the same task with rising
    lines are taken as one invocation.
    """
    move = seq[i]
    expansion = (getattr(plan, "tasks", None) or {}).get(move.task)
    if expansion:
        signature = [(m.task, m.line) for m in expansion]
        n = len(signature)
        for start in range(i, max(-1, i - n), -1):  # the innermost window that holds move i
            if [(m.task, m.line) for m in seq[start:start + n]] == signature:
                return start + n
    j = i + 1
    while j < len(seq) and seq[j].task == move.task and seq[j].line > seq[j - 1].line:
        j += 1
    return j


def malformed_reading(state) -> Fault:
    """The safe stop for a ``read()`` that gave something else than a State of numbers."""
    text = repr(state)
    text = text if len(text) <= 120 else text[:117] + "..."
    return Fault("backend error", f"the backend's read() gave no valid reading: {text} "
                                  f"(docs/backends.md: a State of numbers)")


def _describe(exc: BaseException) -> str:
    text = str(exc)
    return f"{type(exc).__name__}: {text}" if text else type(exc).__name__
