# plan.py - the TaskPlan: what the compiler hands the runtime, as plain data
"""TaskPlan and its parts (DESIGN.md §3, §7).

Plain dataclasses in canonical units (mm, N, N*mm, s, rad). Expressions that depend on time
(``ramp``) or on measurements (``until`` conditions) stay as resolved syntax nodes: names are
already replaced by canonical values, and :func:`ctl_lang.expr.compile_expr` turns them into
closures for the tick loop. :meth:`TaskPlan.to_json` gives the documented JSON form.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any, Optional

from ..space import PLANAR, SPATIAL
from ..syntax import ast
from ..syntax.printer import cond_text, expr_text

__all__ = ["LawPlan", "DirectionPlan", "FramePlan", "FeedforwardPlan", "UntilPlan", "MovePlan",
           "RobotPlan", "WorldPlan", "Warning_", "TaskPlan", "PLANAR_DIRECTIONS", "is_rotation",
           "MoveStep", "RunStep", "RetryStep", "IfStep", "LetStep", "flow_moves", "has_control_flow",
           "TargetPlan", "BUILTIN_ENDS"]

PLANAR_DIRECTIONS = PLANAR.directions
SPATIAL_DIRECTIONS = SPATIAL.directions


def is_rotation(direction: str) -> bool:
    """``ax ay az`` are rotations; ``x y z`` translations."""
    return direction.startswith("a")


@dataclass
class Warning_:
    """A compiler warning with its place in the source."""

    line: int
    col: int
    message: str
    hint: Optional[str] = None

    def to_json(self) -> dict:
        out = {"line": self.line, "col": self.col, "message": self.message}
        if self.hint:
            out["hint"] = self.hint
        return out


@dataclass
class LawPlan:
    """A force or tracking law with its gains (normalised by the compliance, paper eq. 8, 11).

    ``kp`` is dimensionless; ``ki`` in 1/s. For ``state_feedback``, ``gains`` holds the state
    gains and ``poles`` the closed-loop poles chosen by pole placement. ``designed`` tells
    whether the gains came from the design rules (True) or were written in the program.
    """

    type: str  # I | PI | state_feedback
    kp: float = 0.0
    ki: float = 0.0
    speed: float = 1.0  # the `speed = N %` scale applied to designed gains
    designed: bool = True
    gains: tuple[float, ...] = ()
    poles: tuple[complex, ...] = ()

    def describe(self, origin: bool = False) -> str:
        """``PI kp 1, ki 11 /s`` for tables and messages; with ``origin``, whether the gains were
        designed (and scaled by ``speed``): ``PI kp 0.71, ki 7.81 /s (designed, speed 71 %)``."""
        if self.type == "I":
            text = f"I ki {self.ki:.4g} /s"
        elif self.type == "PI":
            text = f"PI kp {self.kp:.4g}, ki {self.ki:.4g} /s"
        else:
            g1, g2, g3 = self.gains
            text = f"state_feedback g1 {g1:.4g} /s, g2 {g2:.4g}, g3 {g3:.4g} s"
        if origin and self.designed:
            text += " (designed" + (f", speed {self.speed * 100:.0f} %)" if self.speed != 1.0 else ")")
        return text

    def to_json(self) -> dict:
        out: dict[str, Any] = {"type": self.type, "kp": self.kp, "ki": self.ki,
                               "speed": self.speed, "designed": self.designed}
        if self.type == "state_feedback":
            out["gains"] = list(self.gains)
            out["poles"] = [[p.real, p.imag] for p in self.poles]
        return out


@dataclass
class DirectionPlan:
    """One direction of the task frame in one move."""

    name: str
    mode: str  # velocity | force | track
    setpoint: Optional[float]  # canonical; for a time-varying setpoint, its value at t = 0
    setpoint_expr: Optional[ast.Node] = None  # set when the setpoint varies in time (ramp)
    source: Optional[str] = None  # track: velocity | force
    law: Optional[LawPlan] = None
    compliance: float = 0.0  # mm/N or rad/(N*mm)
    K_vx: Optional[float] = None  # static velocity error coefficient, paper eq. (4)
    approach_speed: Optional[float] = None  # K_vx * F_d, paper eq. (15); capped by speed_limit
    speed_limit: Optional[float] = None  # `limit SPEED` of a force direction: mm/s or rad/s
    predictions: dict[str, Any] = field(default_factory=dict)
    line: int = 0  # where the direction is written (0: not known)
    col: int = 0

    @property
    def rotational(self) -> bool:
        return is_rotation(self.name)

    @property
    def setpoint_unit(self) -> str:
        """The canonical unit of the setpoint: mm/s, rad/s, N or N*mm ("" when tracked)."""
        if self.mode == "velocity":
            return "rad/s" if self.rotational else "mm/s"
        if self.mode == "force":
            return "N*mm" if self.rotational else "N"
        return ""

    def to_json(self) -> dict:
        out = {"mode": self.mode, "setpoint": self.setpoint,
               "law": self.law.to_json() if self.law else None,
               "K_vx": self.K_vx, "approach_speed": self.approach_speed,
               "compliance": self.compliance}
        if self.setpoint_expr is not None:
            out["setpoint_expr"] = expr_text(self.setpoint_expr)
        if self.source:
            out["source"] = self.source
        if self.speed_limit is not None:
            out["speed_limit"] = self.speed_limit
        if self.predictions:
            out["predictions"] = self.predictions
        return out


@dataclass
class FramePlan:
    """Where the task frame sits and how it turns (DESIGN.md §2, Frames)."""

    name: str
    origin: str = "tool"  # tool | world
    origin_point: Optional[tuple[float, ...]] = None  # mm, world coordinates: (x, y) or (x, y, z)
    orientation: str = "tracked"  # tracked | tool | world
    angle: Optional[float | tuple[float, float, float]] = None  # rad, `fixed to world ANGLE`; spatial: (ax, ay, az)

    def to_json(self) -> dict:
        return {"name": self.name, "origin": self.origin,
                "origin_point": list(self.origin_point) if self.origin_point else None,
                "orientation": self.orientation,
                "angle": list(self.angle) if isinstance(self.angle, tuple) else self.angle}


@dataclass
class FeedforwardPlan:
    """Known workpiece motion added to one direction's output (paper §3.5)."""

    direction: str
    value: ast.Node  # resolved expression, canonical velocity
    in_world: bool = False

    def to_json(self) -> dict:
        return {"direction": self.direction, "value": expr_text(self.value), "in_world": self.in_world}


#: The ends of a `move to` that are not `until` lines: the text a run's summary gives for them.
BUILTIN_ENDS = {"on_pose": "on the pose", "stalled": "not on the pose in time"}


@dataclass
class TargetPlan:
    """The pose of a ``move to``: ``frame`` world | tool, one resolved value per component
    (canonical mm and rad; a `let` stays a name until the run reaches the move), ``speed`` the
    path speed in mm/s (runtime/moveto.py)."""

    frame: str
    values: tuple
    speed: float

    def to_json(self) -> dict:
        return {"frame": self.frame, "values": [expr_text(v) for v in self.values], "speed": self.speed}


@dataclass
class UntilPlan:
    """One termination line: resolved condition, optional hold time, outcome."""

    line: int
    col: int
    cond: ast.Node  # resolved condition (Compare / BoolOp / Not)
    duration: Optional[float]  # s, the `for` part
    outcome: str  # next | done | fail
    message: Optional[str] = None
    # an end the runtime decides itself (`cond` is None): `on_pose` / `stalled` of a `move to`
    builtin: Optional[str] = None

    @property
    def text(self) -> str:
        if self.builtin is not None:
            return BUILTIN_ENDS[self.builtin]
        suffix = f" for {self.duration:g} s" if self.duration else ""
        text = cond_text(self.cond, tail=bool(suffix))
        if suffix and isinstance(self.cond, (ast.BoolOp, ast.Not)):  # the `for` holds the whole line
            text = f"({text})"
        return text + suffix

    def to_json(self) -> dict:
        return {"line": self.line, "col": self.col, "condition": self.text,
                "duration": self.duration, "outcome": self.outcome, "message": self.message}


@dataclass
class MovePlan:
    """One compliant move, ready to run."""

    task: str
    line: int
    col: int
    frame: FramePlan
    directions: dict[str, DirectionPlan]
    until: list[UntilPlan] = field(default_factory=list)
    constraints: tuple[str, ...] = ()  # subjects whose orientation is fixed to world: tool | frame
    feedforward: list[FeedforwardPlan] = field(default_factory=list)
    warnings: list[Warning_] = field(default_factory=list)
    predictions: dict[str, Any] = field(default_factory=dict)
    # spatial moves: the 6x6 compliance in the task frame at the move's start (rows and columns
    # x y z ax ay az; mm/N, rad/(N*mm), 1/N), whose force block decouples the laws (§8)
    compliance_matrix: Optional[list[list[float]]] = None
    target: Optional[TargetPlan] = None  # a `move to`: its pose (every direction in velocity mode)

    def to_json(self) -> dict:
        out = {"line": self.line, "col": self.col, "frame": self.frame.to_json(),
               "directions": {k: d.to_json() for k, d in self.directions.items()},
               "until": [u.to_json() for u in self.until],
               "constraints": list(self.constraints),
               "feedforward": [f.to_json() for f in self.feedforward],
               "warnings": [w.to_json() for w in self.warnings]}
        if self.predictions:
            out["predictions"] = self.predictions
        if self.compliance_matrix is not None:
            out["compliance_matrix"] = [list(row) for row in self.compliance_matrix]
        if self.target is not None:
            out["target"] = self.target.to_json()
        return out


#: Supervision limits every robot has when its `robot` block gives none of that kind (canonical
#: units: N, N*mm, mm/s). A velocity move into a wall with no limit used to press 28,000 N and
#: end `done`; with these a run stops safely instead. Override with `limit force|torque|velocity`.
DEFAULT_LIMITS: dict[str, float] = {"force": 200.0, "torque": 20000.0, "velocity": 500.0}


@dataclass
class RobotPlan:
    """The robot model: identified position loop, passive compliance, rate, sensor, limits.

    Defaults are the paper's set-up (§5): omega 11 rad/s, zeta 0.75, 50 Hz, 0.32 mm/N.
    """

    omega: float = 11.0  # rad/s
    zeta: float = 0.75
    compliance: dict[str, float] = field(default_factory=lambda: {"x": 0.32, "y": 0.32, "az": 1e-4})
    rate: float = 50.0  # Hz
    resolution: float = 0.0  # mm, position measurement quantum (0 = none)
    noise: float = 0.0  # N, force sensor noise standard deviation
    limits: dict[str, Optional[float]] = field(
        default_factory=lambda: {"force": None, "torque": None, "velocity": None})
    delay: int = 0  # ticks between measurement and applied command: the stability check and execute()
    # ticks the robot itself takes from a command to its joint controllers (a real robot's
    # latency, from its backend's robot model): the compiler models it on top of `delay`;
    # execute() adds only `delay`, since the robot already has this one
    dead_time: int = 0
    # the compliance's damping as a time constant tau (s): the sensor reads k0*(delta + tau*d(delta)/dt)
    # in every direction; both worlds (pymunk, MuJoCo) build it, the compiler's loop model has it.
    # The default is the pymunk world's former fixed 0.7 of critical with its 250 rad/s tool.
    damping: float = 0.0056
    # spatial robots (DESIGN.md §8): where the compliant wrist's centre sits relative to the tool
    # tip, in tool axes (mm; None = at the tip), and which robot drives the flange
    compliance_centre: Optional[tuple[float, float, float]] = None
    arm: str = "point"  # point (six ideal decoupled h(s) loops) | ur5e (six-joint arm)
    servo: str = "computed_torque"  # arm joint servos: computed_torque | independent

    @property
    def period(self) -> float:
        return 1.0 / self.rate

    @property
    def loop_delay(self) -> int:
        """Every tick from a reading to its command acting: ctl's delay and the robot's own."""
        return self.delay + self.dead_time

    def supervision_limits(self) -> dict[str, float]:
        """The limits supervision enforces: the program's, and :data:`DEFAULT_LIMITS` for the
        kinds it leaves out (``limits`` itself keeps only what the program wrote)."""
        out = {k: v for k, v in self.limits.items() if v is not None}
        for kind, value in DEFAULT_LIMITS.items():
            out.setdefault(kind, value)
        return out

    def to_json(self) -> dict:
        out = {"omega": self.omega, "zeta": self.zeta, "compliance": dict(self.compliance),
               "rate": self.rate, "resolution": self.resolution, "noise": self.noise,
               "limits": dict(self.limits), "delay": self.delay, "dead_time": self.dead_time,
               "damping": self.damping}
        if len(self.compliance) == 6:  # a spatial robot
            out.update(compliance_centre=list(self.compliance_centre) if self.compliance_centre else None,
                       arm=self.arm, servo=self.servo)
        return out


@dataclass
class WorldPlan:
    """Which world to run in and its parameters (canonical units)."""

    name: Optional[str] = None  # built-in world name
    path: Optional[str] = None  # user world file (TOML), resolved against the program's folder
    params: dict[str, float] = field(default_factory=dict)
    space: str = "planar"

    def to_json(self) -> dict:
        return {"name": self.name, "path": self.path, "params": dict(self.params), "space": self.space}


# ---- control flow (DESIGN.md §9): the program as plain data the executor walks -----------------
# A flow is a list of steps. Names are resolved; a `let` stays a Name in the expressions that use
# it and is bound when the run reaches it (runtime/flow.py), so nothing is parsed at run time.

@dataclass
class MoveStep:
    """Run one move (``move`` is also in ``TaskPlan.sequence``, at the index the trace names)."""

    move: MovePlan

    def to_json(self, index: dict) -> dict:
        return {"step": "move", "line": self.move.line, "move": index.get(id(self.move))}


@dataclass
class RunStep:
    """``run TASK``: the task's steps with its arguments bound; a `done` inside ends it here."""

    task: str
    line: int
    body: list

    def to_json(self, index: dict) -> dict:
        return {"step": "run", "task": self.task, "line": self.line, "body": [s.to_json(index) for s in self.body]}


@dataclass
class RetryStep:
    """``retry N times { body } [on fail { on_fail }]``."""

    times: int
    body: list
    on_fail: list
    line: int

    def to_json(self, index: dict) -> dict:
        return {"step": "retry", "line": self.line, "times": self.times,
                "body": [s.to_json(index) for s in self.body],
                "on_fail": [s.to_json(index) for s in self.on_fail]}


@dataclass
class IfStep:
    """``if cond { then } [else { otherwise }]``: ``cond`` a resolved condition (no ``for``)."""

    cond: ast.Node
    then: list
    otherwise: list
    line: int

    def to_json(self, index: dict) -> dict:
        return {"step": "if", "line": self.line, "condition": cond_text(self.cond),
                "then": [s.to_json(index) for s in self.then],
                "else": [s.to_json(index) for s in self.otherwise]}


@dataclass
class LetStep:
    """``let NAME = EXPR``: ``expr`` resolved (it may read measurements and earlier lets);
    ``unit`` the canonical unit of its value ("" for a plain number)."""

    name: str
    expr: ast.Node
    unit: str
    line: int

    def to_json(self, index: dict) -> dict:
        return {"step": "let", "line": self.line, "name": self.name, "value": expr_text(self.expr),
                "unit": self.unit}


def flow_moves(steps) -> list:
    """Every MovePlan of a flow, in the order written (each branch and `on fail` included)."""
    out: list = []
    for s in steps:
        if isinstance(s, MoveStep):
            out.append(s.move)
        elif isinstance(s, RunStep):
            out += flow_moves(s.body)
        elif isinstance(s, RetryStep):
            out += flow_moves(s.body) + flow_moves(s.on_fail)
        elif isinstance(s, IfStep):
            out += flow_moves(s.then) + flow_moves(s.otherwise)
    return out


def has_control_flow(steps) -> bool:
    """Whether a flow holds a `retry`, an `if` or a `let` anywhere."""
    for s in steps:
        if isinstance(s, (RetryStep, IfStep, LetStep)):
            return True
        if isinstance(s, RunStep) and has_control_flow(s.body):
            return True
    return False


@dataclass
class TaskPlan:
    """A compiled program: robot, world, each task's moves, and the moves in run order."""

    robot: RobotPlan
    world: WorldPlan
    tasks: dict[str, list[MovePlan]]
    sequence: list[MovePlan]  # what `ctl run` executes, in order (runs expanded)
    warnings: list[Warning_] = field(default_factory=list)
    source: str = "<input>"
    # the program's steps when it uses `retry`, `if` or `let` (None: `sequence` is the whole
    # program, run move after move as it always was); ``sequence`` then lists every move once
    flow: Optional[list] = None

    def to_json(self) -> dict:
        out = {"source": self.source,
               "tasks": {name: {"moves": [m.to_json() for m in moves]} for name, moves in self.tasks.items()},
               "sequence": [{"task": m.task, "line": m.line} for m in self.sequence],
               "robot": self.robot.to_json(), "world": self.world.to_json(),
               "warnings": [w.to_json() for w in self.warnings]}
        if self.flow is not None:  # `move` of a step: its index in `sequence`
            index = {id(m): i for i, m in enumerate(self.sequence)}
            out["flow"] = [s.to_json(index) for s in self.flow]
        return out
