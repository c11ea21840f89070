# mujoco_world.py - the spatial backend: a robot flange, a compliant wrist and a tool in MuJoCo
"""The MuJoCo spatial world (DESIGN.md §6, §8): the 6-D counterpart of ``pymunk_world``.

Frames (Drake-style names): W the world (= the tool's start frame: the tool tip starts at the
origin with its axes along W), F the robot flange, E the tool (its origin the tip), C the
compliance centre (fixed in E at ``robot.compliance_centre``). Inside MuJoCo everything is SI
(m, kg, N, rad); at the protocol mm, N, N*mm, rad (:mod:`ctl_lang.backends.base`).

One control period ``T = 1/rate`` (``command(twist)`` then ``step()``):

1. **Setpoint.** The commanded tool-tip twist (world axes) is integrated once per period into the
   tip setpoint, ``p_d += T·v``, ``R_d = exp(T·[w]) R_d`` (rotation matrices, never Euler
   angles), held over the period as a step (the timing of ``docs/laws.md``). The flange setpoint
   is the tip setpoint carried rigidly to the flange, ``X_WFd = X_WEd · X_EF`` (undeflected
   wrist), and the flange twist handed to the driver is its exact finite difference over the
   period, so that the driver integrating it lands on ``X_WFd`` without drift.
2. **Flange driver.** A :class:`FlangeDriver` moves the flange. ``arm point`` (:class:`PointDriver`)
   is the paper's ideal robot: six decoupled identical loops ``h(s) = wp²/(s² + 2ζ wp s + wp²)``
   (paper eq. 6), translations per world axis, the rotation on the rotation vector of the
   setpoint relative to the flange (exact for a turn about one axis, first-order otherwise). At
   each period's start the flange is put at the closed-form held-step response; over the period
   MuJoCo integrates the same loop as joint springs (see :class:`PointDriver`). ``arm ur5e`` is
   ``ctl_lang.backends.ur5e.Ur5eDriver`` (another module).
3. **Physics.** ``n = round(substep_rate / rate)`` MuJoCo steps per period (1 kHz by default,
   integrator ``implicitfast``, elliptic cones, solref two steps; ``docs/mujoco.md`` gives the
   contact settings and the measured contact stiffness); the driver's ``control`` runs before
   each step, or once for the period when the driver says ``per_step = False``.
4. **Compliant wrist and sensor.** The tool body hangs from the flange on six joints placed at
   the compliance centre C: slides along the flange's x, y, z, then hinges about x, y, z, with
   stiffness ``k = 1/c`` (the program's six compliances) and damping ``k·tau`` with the robot's
   ``damping`` time constant tau (5.6 ms by default: 0.7 of critical at 250 rad/s). So the
   stiffness about C in tool axes is ``diag(1/c)`` and the compliance seen at the tip is
   ``C_tip = Aᵀ·diag(c)·A`` with ``A`` the wrench transform from tip to centre (a force at the
   tip about an offset centre turns the tool). The sensor reads the joints' spring-damper
   wrench (the slides' generalized forces are the force in flange axes, the hinges' the moment
   about C along each hinge's turned axis, solved exactly): the wrench the tool exerts on the
   environment (= the wrist's wrench on the tool in a quasi-static contact), world axes, moment
   about the tip; +fz when pressing a table lying along +z. The tool is gravity-compensated (a
   resting free tool reads zero). Its mass and inertia (at C) put its resonance at
   ``tool_frequency`` (250 rad/s) for the stiffest axis.
5. **Measurement.** ``read()`` gives the tip pose (positions quantised by ``resolution``), the tip
   twist, the wrench with Gaussian ``noise`` (std, N) on fx, fy, fz, the tip setpoint, the
   flange pose, the rotation matrix and the driver's joint angles. Angles are unwrapped from one
   reading to the next, so ``az`` turns past ±180° continuously.

A moving table (``wall3d`` ``velocity``) is a body on a slide joint with a huge armature, set to
its exact position and velocity once a period, so contacts see the true relative velocity.

**The flange driver hook** (how an arm plugs in; :class:`FlangeDriver`)::

    name: str                           "point" | "ur5e"
    mjcf() -> (bodies, actuators)       MJCF for <worldbody> and <actuator>; must contain a body
                                        named "flange": the wrist and tool are attached by the
                                        backend as its child (flange axes = tool axes at rest,
                                        the tool tip ``tool_length`` along the flange's +z)
    start(model, data, flange_pos, flange_rot)
                                        after compile: put the flange at this pose (m, 3x3), at
                                        rest (an arm solves its IK here)
    command(twist, period)              flange twist for the coming period: np array (6,), m/s
                                        and rad/s, world axes, at the flange origin
    control(model, data)                before every mj_step: set ctrl / qfrc_applied / qpos...
    check(model, data) -> (kind, message) | None
                                        supervision after each period; a pair makes the backend
                                        raise BackendFault(kind, message)
    joints(data) -> tuple               joint angles (rad); () for point
    per_step: bool (optional, True)     False: control() sets a whole period up at once and the
                                        backend runs the period's steps in one mj_step call

:func:`load_driver` picks the driver by ``robot.arm``. ``describe()`` and ``geometry()`` give the
workpiece's outline for plots; ``insertion_depth()``, ``table_offset()``, ``tool_pose()`` and
``wrist_wrench()`` serve tests and benchmarks.

Options (constructor keywords, or ``BackendOptions.extra`` with the same names):
``substep_rate`` (Hz, 1000), ``tool_frequency`` (rad/s, 250), ``tool_length`` (mm, 100: tip to
flange along the tool's -z), ``contact_timeconst`` (s, 0 = two substeps), ``contact_dmax``
(0 = 0.95 frictionless, 0.9 with friction). The contact model and its measured stiffness are
described in ``docs/mujoco.md``.
"""

from __future__ import annotations

import importlib
import math
import xml.etree.ElementTree as ET
from typing import Optional, Protocol

import mujoco
import numpy as np
from scipy.linalg import expm

from ..space import SPATIAL
from ..rotations import exp, log, mul, mult
from .base import BackendError, BackendFault, BackendOptions, IDENTITY, Pose6, State6, Twist6, Wrench6
from .mujoco_scenes import CONTACT_CLASS, Scene, build_scene

def _quiet_warning(text) -> None:
    """MuJoCo's warnings go nowhere (by default it appends them to MUJOCO_LOG.TXT in the current
    folder); the backend reads the warning counters instead (:func:`_unstable`)."""


mujoco.set_mju_user_warning(_quiet_warning)

# the warnings that mean the physics blew up (MuJoCo then resets the state silently)
_BLOWUPS = (mujoco.mjtWarning.mjWARN_BADQACC, mujoco.mjtWarning.mjWARN_BADQVEL, mujoco.mjtWarning.mjWARN_BADQPOS,
            mujoco.mjtWarning.mjWARN_BADCTRL)


def _warning_counts(data) -> int:
    return sum(int(data.warning[w].number) for w in _BLOWUPS)


def _unstable(data, seen: int, stats) -> Optional[str]:
    """A message when the physics went unstable since ``seen`` blow-up warnings (NaN, inf or
    huge values in the state or the controls), else None: the run must stop rather than go on
    from the state MuJoCo resets to. ``stats``: the MjWarningStat views of :data:`_BLOWUPS`."""
    a, b, c, d = stats
    if a.number + b.number + c.number + d.number <= seen:
        return None
    for w, stat in zip(_BLOWUPS, stats):
        if int(stat.number):
            what = {mujoco.mjtWarning.mjWARN_BADQACC: "accelerations", mujoco.mjtWarning.mjWARN_BADQVEL: "velocities",
                    mujoco.mjtWarning.mjWARN_BADQPOS: "positions", mujoco.mjtWarning.mjWARN_BADCTRL: "controls"}[w]
            return (f"the physics went unstable: non-finite or huge {what} at degree of freedom {int(stat.lastinfo)} "
                    f"(t = {float(data.time):.3f} s); the robot was stopped")
    return None


__all__ = ["MujocoBackend", "FlangeDriver", "PointDriver", "load_driver", "DEFAULT_DAMPING"]

MM = 1e-3
CONE = "elliptic"
# contact impedance (solimp dmax), measured in docs/mujoco.md: with any wrist a frictionless
# contact is 76x stiffer than the wrist, a frictional one 38x. Stiffer contacts chatter: MuJoCo's
# convex soft contacts push sliding surfaces apart in proportion to friction x slip velocity, and
# the light tool then loses and regains touch every few steps.
FRICTIONLESS_DMAX = 0.95
FRICTION_DMAX = 0.9
# a plan without `damping` gets tau = 2·0.7/tool_frequency: 0.7 of critical for the stiffest axis
DEFAULT_DAMPING = 0.7
_TRANSLATIONS = SPATIAL.translations
_ROTATIONS = SPATIAL.rotations
_DEFAULT_COMPLIANCE = {"x": 0.32, "y": 0.32, "z": 0.32, "ax": 1e-4, "ay": 1e-4, "az": 1e-4}


class FlangeDriver(Protocol):
    """How the flange is moved (see the module docstring for each method's contract)."""

    name: str

    def mjcf(self) -> tuple[str, str]: ...

    def start(self, model, data, flange_pos, flange_rot) -> None: ...

    def command(self, twist, period) -> None: ...

    def control(self, model, data) -> None: ...

    def check(self, model, data) -> Optional[tuple[str, str]]: ...

    def joints(self, data) -> tuple: ...


# ---- rotations ------------------------------------------------------------------------------

def _unwrap(angle: float, previous: float) -> float:
    return angle + 2.0 * math.pi * round((previous - angle) / (2.0 * math.pi))


# ---- the ideal robot ------------------------------------------------------------------------

def held_step_response(omega: float, zeta: float, dt: float, n: int) -> np.ndarray:
    """Rows ``[F11, F12, F21, F22]`` of ``exp(A·i·dt)``, i = 0..n, for ``x = (p - u, p')``.

    ``A = [[0, 1], [-wp², -2ζ wp]]`` is the loop h(s) (paper eq. 6) for a held input ``u``: from
    ``(p0, v0)`` the loop is at ``p = u + F11 (p0 - u) + F12 v0``, ``v = F21 (p0 - u) + F22 v0``.
    """
    A = np.array([[0.0, 1.0], [-omega * omega, -2.0 * zeta * omega]])
    step = expm(A * dt)
    rows = np.empty((n + 1, 4))
    F = np.eye(2)
    for i in range(n + 1):
        rows[i] = F.ravel()
        F = step @ F
    return rows


def _quat9(R: tuple, cache: list) -> list[float]:
    """The unit quaternion (w, x, y, z) of a row-major rotation; ``cache`` ([matrix, quaternion])
    remembers the last one, since most periods do not turn the flange."""
    if R != cache[0]:
        out = np.empty(4)
        mujoco.mju_mat2Quat(out, np.asarray(R, dtype=float))
        cache[0], cache[1] = tuple(R), out.tolist()
    return cache[1]


class PointDriver:
    """``arm point``: the flange follows its setpoint through six decoupled h(s) loops.

    At each period's start the flange is put exactly where the closed-form loop is (position,
    orientation, velocities: the held-step response of h(s), :func:`held_step_response`); over
    the period MuJoCo integrates the same loop, as joint springs: three world-axis slides and a
    ball joint with a huge armature ``M``, stiffness ``wp²·M``, damping ``2ζ wp·M`` and their
    spring reference at the setpoint (the ball's spring acts on the rotation vector of the flange
    relative to the setpoint, so the rotation loop is exact for small angles and for any turn
    about one axis). In between the two agree to the integrator's error (measured in
    ``docs/mujoco.md``); the wrist's reaction moves the flange by ``F/(wp²·M)``, 8 nm per N.
    The flange accelerates physically, so the tool's inertia loads the wrist as on a real robot.
    ``per_step = False``: :meth:`control` sets a period up once; the backend then runs the
    period's physics steps in one call.
    """

    name = "point"
    per_step = False
    ARMATURE = 1.0e6  # kg on each slide
    ARMATURE_ROT = 1.0e6  # kg*m^2 on the ball joint

    def __init__(self, robot):
        self.omega = float(robot.omega)
        self.zeta = float(robot.zeta)
        if not (self.omega > 0 and self.zeta > 0 and math.isfinite(self.omega) and math.isfinite(self.zeta)):
            raise BackendError(f"the position loop needs omega > 0 and zeta > 0, got {robot.omega}, {robot.zeta}")
        self._coef: dict[float, tuple[float, float, float, float]] = {}

    def mjcf(self) -> tuple[str, str]:
        w, z = self.omega, self.zeta

        def spring(mass: float) -> str:
            return f'armature="{mass:g}" stiffness="{w * w * mass:.12g}" damping="{2 * z * w * mass:.12g}"'

        joints = "".join(f'<joint name="flange_{a}" type="slide" axis="{v}" {spring(self.ARMATURE)}/>'
                         for a, v in (("x", "1 0 0"), ("y", "0 1 0"), ("z", "0 0 1")))
        body = (f'<body name="flange" gravcomp="1">{joints}'
                f'<joint name="flange_rot" type="ball" {spring(self.ARMATURE_ROT)}/>'
                '<inertial pos="0 0 0" mass="0.001" diaginertia="1e-7 1e-7 1e-7"/></body>')
        return body, ""

    def start(self, model, data, flange_pos, flange_rot) -> None:
        self._qpos = int(model.joint("flange_x").qposadr[0])
        self._qvel = int(model.joint("flange_x").dofadr[0])
        self.p = [float(v) for v in flange_pos]
        self.v = [0.0, 0.0, 0.0]
        self.R = tuple(float(v) for v in np.asarray(flange_rot, dtype=float).ravel())
        self.w = [0.0, 0.0, 0.0]
        self.p_d, self.R_d = list(self.p), self.R
        self._anchor = (self.p, self.v, self.R, self.w)
        self._quat_R: list = [None, None]
        self._quat_Rd: list = [None, None]
        self.control(model, data)

    def _coefficients(self, period: float) -> tuple[float, float, float, float]:
        if period not in self._coef:
            self._coef[period] = tuple(held_step_response(self.omega, self.zeta, period, 1)[1].tolist())
        return self._coef[period]

    def command(self, twist, period) -> None:
        """Integrate the flange setpoint; the loop's closed-form state at the period's end."""
        vx, vy, vz, wx, wy, wz = twist.tolist() if hasattr(twist, "tolist") else map(float, twist)
        self.p_d = [self.p_d[0] + period * vx, self.p_d[1] + period * vy, self.p_d[2] + period * vz]
        if wx or wy or wz:
            self.R_d = mul(exp(period * wx, period * wy, period * wz), self.R_d)
        self._anchor = (self.p, self.v, self.R, self.w)  # where the flange is now, exactly
        f11, f12, f21, f22 = self._coefficients(period)
        p, v = self.p, self.v
        e0 = [p[i] - self.p_d[i] for i in range(3)]
        self.p = [self.p_d[i] + f11 * e0[i] + f12 * v[i] for i in range(3)]
        self.v = [f21 * e0[i] + f22 * v[i] for i in range(3)]
        # the rotation: the loop on the rotation vector phi of the flange relative to its start
        # orientation, from phi = 0 towards e, the setpoint's
        e = log(mult(self.R_d, self.R)) if self.R_d != self.R else (0.0, 0.0, 0.0)
        w = self.w
        if any(e) or any(w):
            phi = [e[i] - f11 * e[i] + f12 * w[i] for i in range(3)]
            self.w = [-f21 * e[i] + f22 * w[i] for i in range(3)]
            self.R = mul(exp(*phi), self.R)

    def control(self, model, data) -> None:
        """Once a period (at its first physics step): the flange at the loop's exact state, the
        springs' reference at the setpoint."""
        if self._anchor is None:
            return
        p, v, R, w = self._anchor
        self._anchor = None
        a, d = self._qpos, self._qvel
        data.qpos[a:a + 3] = p
        data.qpos[a + 3:a + 7] = _quat9(R, self._quat_R)
        data.qvel[d:d + 3] = v
        # the ball joint's velocity is in the flange's own axes: R^T w
        data.qvel[d + 3:d + 6] = [R[0] * w[0] + R[3] * w[1] + R[6] * w[2], R[1] * w[0] + R[4] * w[1] + R[7] * w[2],
                                  R[2] * w[0] + R[5] * w[1] + R[8] * w[2]]
        model.qpos_spring[a:a + 3] = self.p_d
        model.qpos_spring[a + 3:a + 7] = _quat9(self.R_d, self._quat_Rd)

    def check(self, model, data) -> Optional[tuple[str, str]]:
        return None

    def joints(self, data) -> tuple:
        return ()


def load_driver(robot) -> FlangeDriver:
    """The flange driver for ``robot.arm``: ``point`` here, ``ur5e`` from ``ctl_lang.backends.ur5e``."""
    arm = getattr(robot, "arm", "point") or "point"
    if arm == "point":
        return PointDriver(robot)
    if arm == "ur5e":
        try:
            module = importlib.import_module("ctl_lang.backends.ur5e")
        except ModuleNotFoundError as exc:
            if exc.name and exc.name.startswith("ctl_lang.backends.ur5e"):
                raise BackendError("`arm ur5e` is not available yet: the module ctl_lang.backends.ur5e "
                                   "(the six-joint arm) is not installed") from None
            raise
        return module.Ur5eDriver(robot)
    raise BackendError(f"unknown arm `{arm}` (the MuJoCo backend knows `point` and `ur5e`)")


# ---- the backend ----------------------------------------------------------------------------

class MujocoBackend:
    """The spatial world backend (``--backend mujoco``); see the module docstring."""

    space = "spatial"

    def __init__(self, substep_rate: float = 1000.0, tool_frequency: float = 250.0, tool_length: float = 100.0,
                 contact_timeconst: float = 0.0, contact_dmax: float = 0.0):
        self.period = 1.0 / 50.0
        self._defaults = {"substep_rate": substep_rate, "tool_frequency": tool_frequency,
                          "tool_length": tool_length, "contact_timeconst": contact_timeconst,
                          "contact_dmax": contact_dmax}
        self.model = None
        self.data = None
        self.scene: Optional[Scene] = None
        self.driver: Optional[FlangeDriver] = None

    # ---- protocol ------------------------------------------------------------------------------

    def reset(self, options: BackendOptions) -> None:
        """Build the world, the robot and the tool in their start state."""
        from ..compiler.plan import RobotPlan
        robot = options.robot if options.robot is not None else RobotPlan()
        extra = options.extra or {}
        try:
            opts = {k: float(extra.get(k, v)) for k, v in self._defaults.items()}
        except (TypeError, ValueError) as exc:
            raise BackendError(f"a MuJoCo backend option must be a number: {exc}") from None
        self._configure(robot, opts)
        self.scene = build_scene(options.world, options.base_dir)
        self.driver = load_driver(robot)
        self._per_step = bool(getattr(self.driver, "per_step", True))
        xml = self._mjcf(self.scene, self.driver, opts)
        try:
            self.model = mujoco.MjModel.from_xml_string(xml)
        except ValueError as exc:
            where = f"{self.scene.name}: " if self.scene.user_root is not None else ""
            said = "; ".join(line.strip() for line in str(exc).splitlines() if line.strip())  # one line
            raise BackendError(f"{where}MuJoCo cannot build the world: {said}") from None
        self.data = mujoco.MjData(self.model)
        self._index()
        self._rng = np.random.default_rng(options.seed)
        self._noise_block: list[float] = []
        self._noise_at = 0
        self._tick = 0
        self._warnings_seen = _warning_counts(self.data)
        self._warning_stats = tuple(self.data.warning[w] for w in _BLOWUPS)
        self._twist = (0.0,) * 6
        self._p_d = [0.0, 0.0, 0.0]  # tip setpoint p_WEd, m
        self._R_d = IDENTITY  # R_WEd, row-major
        self._flange_d = self._flange_setpoint()
        self.driver.start(self.model, self.data, np.array(self._flange_d), np.array(self._R_d).reshape(3, 3))
        self._place_table()
        if self._hollows:  # each concave arc acts only over its own arc, from the start on
            mujoco.mj_kinematics(self.model, self.data)
            self._switch_hollows()
        mujoco.mj_forward(self.model, self.data)
        self._angles = (0.0, 0.0, 0.0)
        self._flange_angles = (0.0, 0.0, 0.0)
        self._cmd_angles = (0.0, 0.0, 0.0)
        self._cmd_angles_of = None
        self._state = self._measure()

    def read(self) -> State6:
        """The state at the end of the last period."""
        if self.data is None:
            raise BackendError("the MuJoCo world is not running: call reset() first")
        return self._state

    def command(self, twist: Twist6) -> None:
        """The tool-tip twist (world axes; mm/s and rad/s) to hold over the coming period."""
        try:
            vx, vy, vz, wx, wy, wz = twist
            vx, vy, vz, wx, wy, wz = float(vx), float(vy), float(vz), float(wx), float(wy), float(wz)
        except (TypeError, ValueError):
            raise BackendError(f"malformed commanded twist {twist!r}: six numbers expected") from None
        if not math.isfinite(vx + vy + vz + wx + wy + wz):  # a nan or an inf anywhere
            raise BackendError(f"non-finite commanded twist {tuple(twist)}; the robot was not moved")
        self._twist = (vx * MM, vy * MM, vz * MM, wx, wy, wz)

    def step(self) -> None:
        """One control period: setpoint, flange driver, physics substeps, supervision, sensor."""
        if self.data is None:
            raise BackendError("the MuJoCo world is not running: call reset() first")
        T, model, data, driver = self.period, self.model, self.data, self.driver
        vx, vy, vz, wx, wy, wz = self._twist
        p = self._p_d
        self._p_d = [p[0] + T * vx, p[1] + T * vy, p[2] + T * vz]
        if wx or wy or wz:
            self._R_d = mul(exp(T * wx, T * wy, T * wz), self._R_d)
        # the flange twist that carries the flange setpoint exactly to X_WEd·X_EF
        last, self._flange_d = self._flange_d, self._flange_setpoint()
        new = self._flange_d
        driver.command(np.array(((new[0] - last[0]) / T, (new[1] - last[1]) / T, (new[2] - last[2]) / T,
                                 wx, wy, wz)), T)
        if self._table_q is not None:
            self._place_table()
        if self._hollows:
            self._switch_hollows()
        if self._per_step:
            control, step = driver.control, mujoco.mj_step
            for _ in range(self._n):
                control(model, data)
                step(model, data)
        else:  # the driver sets the period up once (see FlangeDriver): all steps in one call
            driver.control(model, data)
            mujoco.mj_step(model, data, self._n)
        self._tick += 1
        unstable = _unstable(data, self._warnings_seen, self._warning_stats)
        if unstable:
            self._warnings_seen = _warning_counts(data)
            raise BackendFault("simulation unstable", unstable)
        # mj_step leaves the kinematics of the state before its last integration: bring the
        # poses, joint axes and velocities the readings use up to date (not the dynamics)
        mujoco.mj_kinematics(model, data)
        mujoco.mj_comPos(model, data)
        mujoco.mj_comVel(model, data)
        fault = driver.check(model, data)
        self._state = self._measure()
        if fault is not None:
            raise BackendFault(*fault)

    def close(self) -> None:
        """Release the model; safe to call more than once."""
        self.model = self.data = None

    # ---- extras for tests, plots and benchmarks ------------------------------------------------

    def describe(self) -> dict:
        """What a plot needs: the world's name, the workpiece outline as polylines of (x, y, z) in
        mm in the tool's start frame (contour3d: the traced edge; wall3d: a line on the table;
        insertion3d: the hole's mouth and bottom squares), and the tool's shape (mm)."""
        scene = self.scene
        if scene is None:
            raise BackendError("the MuJoCo world is not built: call reset() first")
        return {"world": scene.name, "outline": [list(map(list, line)) for line in scene.outline],
                "tool": {"kind": scene.tool.kind, "size": list(scene.tool.size)},
                "tool_length": self._tool_length / MM}

    def geometry(self) -> dict:
        """The workpiece for ``ctl run --plot`` (runtime/plot3d.py): ``{"top": polylines of (x, y),
        "side": polylines of (x, z)}`` in mm of the tool's start frame (empty for a user world)."""
        scene = self.scene
        if scene is None:
            return {}
        return {"top": [list(map(list, line)) for line in scene.top],
                "side": [list(map(list, line)) for line in scene.side]}

    def tool_pose(self) -> tuple[np.ndarray, np.ndarray]:
        """The exact tool tip position (mm) and rotation matrix, world axes."""
        return self.data.xpos[self._tool].copy() / MM, self.data.xmat[self._tool].reshape(3, 3).copy()

    def insertion_depth(self) -> float:
        """How far the peg tip is below the hole's mouth, along the hole's axis (insertion3d), in mm."""
        if self.scene is None or self.scene.hole is None:
            raise BackendError("this world has no insertion hole")
        R = np.array(self.scene.hole[0]).reshape(3, 3)
        p = np.array(self.scene.hole[1])
        tip, _ = self.tool_pose()
        return float((R.T @ (tip - p))[2])

    def table_offset(self) -> float:
        """How far the (moving) table has moved along +z since the start, in mm."""
        return self.scene.velocity * self._tick * self.period if self.scene and self.scene.moving else 0.0

    @property
    def stiffness(self) -> tuple[float, ...]:
        """The wrist's joint stiffnesses in protocol units: N/mm for x, y, z; N*mm/rad for ax, ay, az."""
        return tuple(1.0 / c for c in self._compliance)

    @property
    def substeps(self) -> int:
        return self._n

    # ---- building ------------------------------------------------------------------------------

    def _configure(self, robot, opts: dict) -> None:
        rate = float(robot.rate)
        if not (rate > 0 and math.isfinite(rate)):
            raise BackendError(f"the control rate must be > 0 Hz, got {robot.rate}")
        self.period = 1.0 / rate
        sub = opts["substep_rate"]
        if not (sub > 0 and math.isfinite(sub)):
            raise BackendError(f"substep_rate must be > 0 Hz, got {sub}")
        self._n = max(1, round(sub / rate))
        self._dt = self.period / self._n
        comp = dict(getattr(robot, "compliance", None) or {})
        values = []
        for name in _TRANSLATIONS + _ROTATIONS:
            c = float(comp.get(name, _DEFAULT_COMPLIANCE[name]))
            if not (c > 0 and math.isfinite(c)):
                raise BackendError(f"the MuJoCo world needs a compliance > 0 in `{name}`, got {c:g}: "
                                   "a rigid wrist cannot be simulated")
            values.append(c)
        self._compliance = tuple(values)
        centre = getattr(robot, "compliance_centre", None) or (0.0, 0.0, 0.0)
        if len(centre) != 3 or not all(math.isfinite(float(v)) for v in centre):
            raise BackendError(f"the compliance centre must be three finite lengths, got {centre!r}")
        self._centre = np.array([float(v) for v in centre]) * MM
        # the wrist's damping is the robot's time constant tau (robot.damping, s), the same in every
        # direction, so the sensor reads k·(delta + tau·d(delta)/dt) as the compiler models it
        tau = getattr(robot, "damping", None)
        self._tau = 2.0 * DEFAULT_DAMPING / opts["tool_frequency"] if tau is None else float(tau)
        if not (self._tau >= 0 and math.isfinite(self._tau)):
            raise BackendError(f"the damping of the compliance must be >= 0 s, got {tau}")
        self._noise = float(getattr(robot, "noise", 0.0) or 0.0)
        self._resolution = float(getattr(robot, "resolution", 0.0) or 0.0)
        if self._noise < 0 or self._resolution < 0:
            raise BackendError("resolution and noise must be >= 0")
        self._tool_length = opts["tool_length"] * MM
        if not self._tool_length > 0:
            raise BackendError(f"tool_length must be > 0 mm, got {opts['tool_length']:g}")
        # SI stiffness: N/m from mm/N, N*m/rad from rad/(N*mm)
        self._k = np.array([1e3 / c for c in values[:3]] + [1e-3 / c for c in values[3:]])
        wt = opts["tool_frequency"]
        if not wt > 0:
            raise BackendError(f"tool_frequency must be > 0 rad/s, got {wt:g}")
        # the tool's mass and inertia (about C) put the stiffest axis at wt; each inertia is at
        # least half the largest, so the three always make a physical body
        self._mass = float(self._k[:3].max()) / wt ** 2
        k_rot = self._k[3:]
        self._inertia = np.maximum(k_rot, 0.5 * k_rot.max()) / wt ** 2
        self._d = self._k * self._tau
        self._k_list, self._d_list = self._k.tolist(), self._d.tolist()
        self._centre_list = self._centre.tolist()
        self._timeconst = opts["contact_timeconst"] or 2.0 * self._dt
        self._dmax = opts["contact_dmax"]
        if not (0 <= self._dmax < 1):
            raise BackendError(f"contact_dmax must lie in (0, 1) (0: chosen by the friction), got {self._dmax:g}")

    def _tool_xml(self, scene: Scene) -> str:
        c = self._centre
        joints = []
        for i, (name, axis) in enumerate(zip(_TRANSLATIONS + _ROTATIONS, ("1 0 0", "0 1 0", "0 0 1") * 2)):
            kind = "slide" if i < 3 else "hinge"
            joints.append(f'<joint name="wrist_{name}" type="{kind}" axis="{axis}" pos="{c[0]:.9g} {c[1]:.9g} {c[2]:.9g}" '
                          f'stiffness="{self._k[i]:.9g}" damping="{self._d[i]:.9g}" springref="0"/>')
        I = self._inertia
        inertial = (f'<inertial pos="{c[0]:.9g} {c[1]:.9g} {c[2]:.9g}" mass="{self._mass:.9g}" '
                    f'diaginertia="{I[0]:.9g} {I[1]:.9g} {I[2]:.9g}"/>')
        return (f'<body name="tool" pos="0 0 {self._tool_length:.9g}" gravcomp="1">{"".join(joints)}{inertial}'
                f'{scene.tool.mjcf(scene.friction)}<site name="tip" pos="0 0 0"/></body>')

    def _mjcf(self, scene: Scene, driver: FlangeDriver, opts: dict) -> str:
        """The whole model: our options and contact defaults, the workpieces, the robot, the tool."""
        bodies, actuators = driver.mjcf()
        condim = 3 if scene.friction > 0 else 1
        if not self._dmax:  # see docs/mujoco.md: frictional contacts chatter when stiffer than this
            self._dmax = FRICTIONLESS_DMAX if scene.friction == 0 and scene.user_root is None else FRICTION_DMAX
        solref = f"{self._timeconst:.9g} 1"
        solimp = f"{self._dmax:.6g} {self._dmax:.6g} 0.001 0.5 2"
        root = scene.user_root if scene.user_root is not None else ET.Element("mujoco", model=scene.name)
        option = root.find("option")
        if option is None:
            option = ET.Element("option")
            root.insert(0, option)
        option.set("timestep", f"{self._dt:.12g}")
        option.set("integrator", "implicitfast")
        option.set("cone", CONE)
        option.set("impratio", "1")
        if option.get("gravity") is None:
            option.set("gravity", "0 0 9.81")  # down is +z, towards the table
        flag = option.find("flag")
        if flag is None:
            flag = ET.SubElement(option, "flag")
        flag.set("multiccd", "enable")
        if scene.user_root is None:  # a user's file keeps its own angle unit (MJCF's default: degrees)
            ET.SubElement(root, "compiler", angle="radian")
        default = root.find("default")
        if default is None:
            default = ET.SubElement(root, "default")
        wp = ET.SubElement(default, "default", {"class": CONTACT_CLASS})
        ET.SubElement(wp, "geom", {"contype": "2", "conaffinity": "1", "condim": str(condim),
                                   "friction": f"{scene.friction:g} 0.005 0.0001", "solref": solref,
                                   "solimp": solimp, "margin": "0", "rgba": "0.6 0.6 0.65 1"})
        tool = ET.SubElement(default, "default", {"class": "tool"})
        ET.SubElement(tool, "geom", {"contype": "1", "conaffinity": "2", "condim": str(condim), "solref": solref,
                                     "solimp": solimp, "solmix": "1e6", "density": "0", "rgba": "0.8 0.3 0.2 1"})
        if scene.assets:
            asset = root.find("asset")
            if asset is None:
                asset = ET.SubElement(root, "asset")
            for el in ET.fromstring(f"<asset>{scene.assets}</asset>"):
                asset.append(el)
        if scene.tendons:
            tendon = root.find("tendon")
            if tendon is None:
                tendon = ET.SubElement(root, "tendon")
            for el in ET.fromstring(f"<t>{scene.tendons}</t>"):
                el.set("solreflimit", solref)  # a concave arc holds like a contact
                el.set("solimplimit", solimp)
                tendon.append(el)
        worldbody = root.find("worldbody")
        if worldbody is None:
            worldbody = ET.SubElement(root, "worldbody")
        if scene.bodies:
            for el in ET.fromstring(f"<w>{scene.bodies}</w>"):
                worldbody.append(el)
        try:
            robot = ET.fromstring(f"<w>{bodies}</w>")
        except ET.ParseError as exc:
            raise BackendError(f"the `{driver.name}` driver's MJCF does not parse: {exc}") from None
        flange = robot.find(".//body[@name='flange']")
        if flange is None:
            raise BackendError(f"the `{driver.name}` driver's MJCF has no body named `flange`")
        flange.append(ET.fromstring(self._tool_xml(scene)))
        for el in robot:
            worldbody.append(el)
        if actuators.strip():
            act = root.find("actuator")
            if act is None:
                act = ET.SubElement(root, "actuator")
            for el in ET.fromstring(f"<a>{actuators}</a>"):
                act.append(el)
        return ET.tostring(root, encoding="unicode")

    def _index(self) -> None:
        model = self.model
        self._tool = model.body("tool").id
        self._flange = model.body("flange").id
        first = model.joint("wrist_x")
        self._wq = int(first.qposadr[0])
        self._wv = int(first.dofadr[0])
        for i, name in enumerate(_TRANSLATIONS + _ROTATIONS):  # the six are contiguous, in order
            j = model.joint(f"wrist_{name}")
            if int(j.qposadr[0]) != self._wq + i:
                raise BackendError("internal: the wrist joints are not contiguous")
        self._hinges = [model.joint(f"wrist_{name}").id for name in _ROTATIONS]
        # each concave arc's tendon: [tendon id, centre site id, centre x, y (m), radius (m),
        # start angle, sweep, acting]
        self._hollows = [[model.tendon(name).id, model.site(f"{name}_centre").id, cx * MM, cy * MM,
                          radius * MM, a0, sweep, None] for name, cx, cy, radius, a0, sweep in self.scene.hollows]
        self._table_q = self._table_v = None
        if self.scene.moving:
            j = model.joint(f"{self.scene.moving}_slide")
            self._table_q, self._table_v = int(j.qposadr[0]), int(j.dofadr[0])
        self._vel = np.zeros(6)

    def _flange_setpoint(self) -> list[float]:
        """p_WFd = p_WEd + R_WEd·p_EF, with p_EF = (0, 0, -tool_length): the undeflected wrist."""
        L, R, p = self._tool_length, self._R_d, self._p_d
        return [p[0] - L * R[2], p[1] - L * R[5], p[2] - L * R[8]]

    def _switch_hollows(self) -> None:
        """Let each concave arc's tendon act only while the tool tip is over its arc (once a period).

        Over the arc: at a polar angle about the arc's centre inside its sweep, widened by 1 mm
        of arc at each end (where the arc meets its neighbours the two surfaces are tangent, so
        acting a period early or late differs from the exact edge by micrometres), and inside
        the arc's circle (beyond it lies the plate). The centre site follows the tip's height,
        so a stylus lifted off the table still meets the arc where it is.
        """
        x, y, z = self.data.xpos[self._tool].tolist()
        for hollow in self._hollows:
            tid, sid, cx, cy, radius, a0, sweep, acting = hollow
            # the centre site at the tip's height: the tendon's length is then the distance in
            # the plane (to a period's motion in z)
            self.model.site_pos[sid, 2] = z
            dx, dy = x - cx, y - cy
            margin = 1e-3 / radius
            sign = 1.0 if sweep > 0 else -1.0
            over = ((math.atan2(dy, dx) - a0) * sign + margin) % (2 * math.pi) <= abs(sweep) + 2 * margin
            over = over and dx * dx + dy * dy <= radius * radius
            if over != acting:
                self.model.tendon_limited[tid] = over
                hollow[7] = over

    def _place_table(self) -> None:
        """Put a moving table where its constant velocity has taken it (once a period)."""
        if self._table_q is None:
            return
        t = self._tick * self.period
        speed = self.scene.velocity * MM
        self.data.qpos[self._table_q] = speed * t
        self.data.qvel[self._table_v] = speed

    # ---- measurement ---------------------------------------------------------------------------

    def wrist_wrench(self, F: Optional[list] = None, E: Optional[list] = None) -> tuple[float, ...]:
        """The wrist's spring-damper wrench on the tool, at the tip, world axes (N, N*m), no noise.

        The slides' generalized forces are the force in flange axes, the hinges' the moment about
        C along each hinge's axis; the moment is carried from C to the tip,
        ``M_tip = M_C + p_EC × F``. ``F``, ``E``: the flange's and the tool's row-major rotations
        when the caller has them.
        """
        data = self.data
        q = data.qpos[self._wq:self._wq + 6].tolist()
        qd = data.qvel[self._wv:self._wv + 6].tolist()
        k, d = self._k_list, self._d_list
        t = [-k[i] * q[i] - d[i] * qd[i] for i in range(6)]
        if F is None:
            F = data.xmat[self._flange].tolist()
            E = data.xmat[self._tool].tolist()
        # the slides come first: their axes are the flange's, so F_W = R_WF·tau_slides
        fx = F[0] * t[0] + F[1] * t[1] + F[2] * t[2]
        fy = F[3] * t[0] + F[4] * t[1] + F[5] * t[2]
        fz = F[6] * t[0] + F[7] * t[1] + F[8] * t[2]
        # each hinge's generalized force is the moment about C along its own (turned) axis a_i:
        # tau_i = a_i·M_C, so M_C = (a_x a_y a_z)^-T tau (Cramer's rule on the 3x3)
        a = data.xaxis[self._hinges].tolist()
        mx, my, mz = _solve_rows(a, t[3:])
        cx, cy, cz = self._centre_list
        if cx or cy or cz:
            ax = E[0] * cx + E[1] * cy + E[2] * cz  # p_EC in world axes
            ay = E[3] * cx + E[4] * cy + E[5] * cz
            az = E[6] * cx + E[7] * cy + E[8] * cz
            mx += ay * fz - az * fy
            my += az * fx - ax * fz
            mz += ax * fy - ay * fx
        return fx, fy, fz, mx, my, mz

    def _measure(self) -> State6:
        model, data = self.model, self.data
        R = data.xmat[self._tool].tolist()
        F = data.xmat[self._flange].tolist()
        fx, fy, fz, mx, my, mz = self.wrist_wrench(F, R)
        if self._noise:
            nx, ny, nz = self._gauss3()
            fx, fy, fz = fx + nx, fy + ny, fz + nz
        mujoco.mj_objectVelocity(model, data, mujoco.mjtObj.mjOBJ_BODY, self._tool, self._vel, 0)
        wx, wy, wz, vx, vy, vz = self._vel.tolist()
        x, y, z = data.xpos[self._tool].tolist()
        q = self._resolution
        if q > 0:
            x, y, z = (q * math.floor(c / (MM * q) + 0.5) for c in (x, y, z))
        else:
            x, y, z = x / MM, y / MM, z / MM
        self._angles = _angles(R, self._angles)
        fl = data.xpos[self._flange].tolist()
        self._flange_angles = _angles(F, self._flange_angles)
        if self._R_d is not self._cmd_angles_of:  # the setpoint turned since the last reading
            self._cmd_angles = _angles(self._R_d, self._cmd_angles)
            self._cmd_angles_of = self._R_d
        c = self._p_d
        k = 1.0 / MM
        return State6(self._tick * self.period, Pose6(x, y, z, *self._angles),
                      Twist6(vx * k, vy * k, vz * k, wx, wy, wz),
                      Wrench6(fx, fy, fz, mx * k, my * k, mz * k),
                      Pose6(c[0] * k, c[1] * k, c[2] * k, *self._cmd_angles),
                      Pose6(fl[0] * k, fl[1] * k, fl[2] * k, *self._flange_angles),
                      tuple(R), tuple(self.driver.joints(data)))

    def _gauss3(self) -> tuple[float, float, float]:
        if self._noise_at + 3 > len(self._noise_block):
            # drawn in blocks: the same seed gives the same readings, at a fraction of the cost
            self._noise_block = (self._noise * self._rng.standard_normal(3 * 1024)).tolist()
            self._noise_at = 0
        i = self._noise_at
        self._noise_at = i + 3
        return self._noise_block[i], self._noise_block[i + 1], self._noise_block[i + 2]


def _solve_rows(rows: list[list[float]], b) -> tuple[float, float, float]:
    """x with rows[i]·x = b[i] (three equations), by Cramer's rule."""
    (a, b_, c), (d, e, f), (g, h, i) = rows
    det = a * (e * i - f * h) - b_ * (d * i - f * g) + c * (d * h - e * g)
    r0, r1, r2 = b
    x = (r0 * (e * i - f * h) - b_ * (r1 * i - f * r2) + c * (r1 * h - e * r2)) / det
    y = (a * (r1 * i - f * r2) - r0 * (d * i - f * g) + c * (d * r2 - r1 * g)) / det
    z = (a * (e * r2 - r1 * h) - b_ * (d * r2 - r1 * g) + r0 * (d * h - e * g)) / det
    return x, y, z


def _angles(R, previous: tuple[float, float, float]) -> tuple[float, float, float]:
    """Pose6's fixed-axis angles of a row-major rotation, each unwrapped next to ``previous``."""
    ax = math.atan2(R[7], R[8])
    ay = math.asin(max(-1.0, min(1.0, -R[6])))
    az = math.atan2(R[3], R[0])
    px, py, pz = previous
    if abs(ax - px) > math.pi:  # rare: only then the 2 pi unwrapping
        ax = _unwrap(ax, px)
    if abs(ay - py) > math.pi:
        ay = _unwrap(ay, py)
    if abs(az - pz) > math.pi:
        az = _unwrap(az, pz)
    return ax, ay, az
