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
   (paper eq. 6) in closed form for the held input, translations per world axis, the rotation on
   the rotation vector of the setpoint relative to the flange orientation at the period's start
   (exact for a rotation about one axis, and to first order otherwise). ``arm ur5e`` is
   ``ctl_lang.backends.ur5e.Ur5eDriver`` (another module).
3. **Physics.** ``n = round(substep_rate / rate)`` MuJoCo steps per period (1 kHz by default,
   integrator ``implicitfast``); the driver's ``control`` runs before each.
4. **Compliant wrist and sensor.** The tool body hangs from the flange on six joints placed at
   the compliance centre C: slides along the flange's x, y, z, then hinges about x, y, z, with
   stiffness ``1/c`` (the program's six compliances) and damping ``damping·2·sqrt(k·m)``
   (``damping`` 0.7 of critical by default, from ``robot.damping`` when the plan has it). So the
   stiffness about C in tool axes is ``diag(1/c)`` and the compliance seen at the tip is
   ``C_tip = Aᵀ·diag(c)·A`` with ``A`` the wrench transform from tip to centre (a force at the
   tip about an offset centre turns the tool). The sensor reads the joints' spring-damper
   wrench: the wrench the tool exerts on the environment (= the wrist's wrench on the tool in
   a quasi-static contact), world axes, moment about the tip; +fz when pressing a table lying
   along +z. The tool is gravity-compensated (a resting free tool reads zero). Its mass and
   inertia (at C) put its resonance at ``tool_frequency`` (250 rad/s) for the stiffest axis.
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

:func:`load_driver` picks the driver by ``robot.arm``.

Options (constructor keywords, or ``BackendOptions.extra`` with the same names):
``substep_rate`` (Hz, 1000), ``tool_frequency`` (rad/s, 250), ``tool_length`` (mm, 100: tip to
flange along the tool's -z), ``contact_timeconst`` (s, 0 = two substeps), ``contact_dmax``
(0.99). The contact model and its measured stiffness are described in ``docs/mujoco.md``.
"""

from __future__ import annotations

import importlib
import math
import xml.etree.ElementTree as ET
from typing import Optional, Protocol

import mujoco
import numpy as np
from scipy.linalg import expm

from .base import BackendError, BackendFault, BackendOptions, IDENTITY, Pose6, State6, Twist6, Wrench6
from .mujoco_scenes import CONTACT_CLASS, Scene, build_scene

__all__ = ["MujocoBackend", "FlangeDriver", "PointDriver", "load_driver", "DEFAULT_DAMPING"]

MM = 1e-3
DEFAULT_DAMPING = 0.7  # fraction of critical damping of the wrist, per joint
_TRANSLATIONS = ("x", "y", "z")
_ROTATIONS = ("ax", "ay", "az")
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

def _skew(w):
    return np.array([[0.0, -w[2], w[1]], [w[2], 0.0, -w[0]], [-w[1], w[0], 0.0]])


def rotation_exp(phi) -> np.ndarray:
    """exp([phi]x): the rotation by the rotation vector ``phi`` (Rodrigues)."""
    phi = np.asarray(phi, dtype=float)
    angle = math.sqrt(float(phi @ phi))
    K = _skew(phi)
    if angle < 1e-8:
        return np.eye(3) + K + 0.5 * K @ K
    return np.eye(3) + (math.sin(angle) / angle) * K + ((1.0 - math.cos(angle)) / angle ** 2) * (K @ K)


def rotation_exp_many(phis: np.ndarray) -> np.ndarray:
    """:func:`rotation_exp` of each row of an (n, 3) array: (n, 3, 3)."""
    angle = np.sqrt(np.einsum("ij,ij->i", phis, phis))
    small = angle < 1e-8
    safe = np.where(small, 1.0, angle)
    a = np.where(small, 1.0 - angle ** 2 / 6.0, np.sin(safe) / safe)
    b = np.where(small, 0.5 - angle ** 2 / 24.0, (1.0 - np.cos(safe)) / safe ** 2)
    x, y, z = phis[:, 0], phis[:, 1], phis[:, 2]
    zero = np.zeros_like(x)
    K = np.stack([np.stack([zero, -z, y], -1), np.stack([z, zero, -x], -1), np.stack([-y, x, zero], -1)], -2)
    return np.eye(3)[None] + a[:, None, None] * K + b[:, None, None] * (K @ K)


def rotation_log(R: np.ndarray) -> np.ndarray:
    """The rotation vector of ``R`` (inverse of :func:`rotation_exp`, angle in [0, pi])."""
    cos = max(-1.0, min(1.0, 0.5 * (R[0, 0] + R[1, 1] + R[2, 2] - 1.0)))
    angle = math.acos(cos)
    v = np.array([R[2, 1] - R[1, 2], R[0, 2] - R[2, 0], R[1, 0] - R[0, 1]])
    if angle < 1e-6:
        return 0.5 * v
    if angle > math.pi - 1e-6:  # near a half turn: the axis from the symmetric part
        i = int(np.argmax(np.diag(R)))
        axis = (R[:, i] + np.eye(3)[i]) / math.sqrt(max(1e-300, 2.0 * (1.0 + R[i, i])))
        return angle * axis
    return (angle / (2.0 * math.sin(angle))) * v


def matrix_to_quat_many(R: np.ndarray) -> np.ndarray:
    """Unit quaternions (w, x, y, z) of (n, 3, 3) rotation matrices."""
    out = np.empty((R.shape[0], 4))
    for i in range(R.shape[0]):
        mujoco.mju_mat2Quat(out[i], R[i].ravel())
    return out


def fixed_angles(R: np.ndarray) -> tuple[float, float, float]:
    """(ax, ay, az) with ``R = Rz(az)·Ry(ay)·Rx(ax)`` (Pose6's convention)."""
    ay = math.asin(max(-1.0, min(1.0, -R[2, 0])))
    return math.atan2(R[2, 1], R[2, 2]), ay, math.atan2(R[1, 0], R[0, 0])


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


class PointDriver:
    """``arm point``: the flange follows its setpoint through six decoupled h(s) loops, exactly.

    The flange body has three world-axis slides and a ball joint with a huge armature (its own
    reaction to the wrist is ~1e-5 of the tool's); before each physics step its joints are set
    to the loop's exact position and velocity at that instant and it is given the acceleration
    that reaches the next instant's velocity, so the tool on the wrist feels the flange's real
    acceleration (its inertial force reads on the sensor as on a real wrist).
    """

    name = "point"
    ARMATURE = 1.0e3  # kg on each slide
    ARMATURE_ROT = 1.0e2  # kg*m^2 on the ball joint

    def __init__(self, robot):
        self.omega = float(robot.omega)
        self.zeta = float(robot.zeta)
        if not (self.omega > 0 and self.zeta > 0 and math.isfinite(self.omega) and math.isfinite(self.zeta)):
            raise BackendError(f"the position loop needs omega > 0 and zeta > 0, got {robot.omega}, {robot.zeta}")
        self._rows = None

    def mjcf(self) -> tuple[str, str]:
        joints = "".join(f'<joint name="flange_{a}" type="slide" axis="{v}" armature="{self.ARMATURE:g}"/>'
                         for a, v in (("x", "1 0 0"), ("y", "0 1 0"), ("z", "0 0 1")))
        body = (f'<body name="flange" gravcomp="1">{joints}'
                f'<joint name="flange_rot" type="ball" armature="{self.ARMATURE_ROT:g}"/>'
                '<inertial pos="0 0 0" mass="0.001" diaginertia="1e-7 1e-7 1e-7"/></body>')
        return body, ""

    def start(self, model, data, flange_pos, flange_rot) -> None:
        self._qpos = int(model.joint("flange_x").qposadr[0])
        self._qvel = int(model.joint("flange_x").dofadr[0])
        self._dt = float(model.opt.timestep)
        self.p = np.array(flange_pos, dtype=float)
        self.v = np.zeros(3)
        self.R = np.array(flange_rot, dtype=float).reshape(3, 3)
        self.w = np.zeros(3)
        self.p_d, self.R_d = self.p.copy(), self.R.copy()
        quat = np.empty(4)
        mujoco.mju_mat2Quat(quat, self.R.ravel())
        data.qpos[self._qpos:self._qpos + 3] = self.p
        data.qpos[self._qpos + 3:self._qpos + 7] = quat
        data.qvel[self._qvel:self._qvel + 6] = 0.0
        self._rows = None
        self._i = 0

    def command(self, twist, period) -> None:
        """Integrate the flange setpoint and lay out the loop's path over the coming period."""
        n = max(1, round(period / self._dt))
        if self._rows is None or self._rows.shape[0] != n + 1:
            self._rows = held_step_response(self.omega, self.zeta, self._dt, n)
            self._Fp, self._Fv = self._rows[:, :2].copy(), self._rows[:, 2:].copy()
        twist = np.asarray(twist, dtype=float)
        self.p_d = self.p_d + period * twist[:3]
        if twist[3:].any():
            self.R_d = rotation_exp(period * twist[3:]) @ self.R_d
        # the loop for all six at once: translations on the world axes (x - u), the rotation on
        # the rotation vector phi of the flange relative to R_d's... phi0 = 0, target e
        e = rotation_log(self.R_d @ self.R.T)
        X = np.empty((2, 6))
        X[0, :3] = self.p - self.p_d
        X[0, 3:] = -e
        X[1, :3] = self.v
        X[1, 3:] = self.w
        P = self._Fp @ X  # (n+1, 6): position error and phi - e
        V = self._Fv @ X  # velocities
        pos = P[:, :3] + self.p_d
        vel = V[:, :3]
        inv = 1.0 / self._dt
        qpos = np.empty((n + 1, 7))
        qvel = np.empty((n + 1, 6))
        force = np.empty((n, 6))
        qpos[:, :3] = pos
        qvel[:, :3] = vel
        force[:, :3] = (vel[1:] - vel[:-1]) * (self.ARMATURE * inv)
        if not (e.any() or self.w.any()):  # not turning: the flange keeps its orientation
            quat = np.empty(4)
            mujoco.mju_mat2Quat(quat, self.R.ravel())
            qpos[:, 3:] = quat
            qvel[:, 3:] = 0.0
            force[:, 3:] = 0.0
            R_end, w_end = self.R, self.w
        else:
            phi = P[:, 3:] + e
            wdot = V[:, 3:]
            rots = rotation_exp_many(phi) @ self.R  # (n+1, 3, 3)
            quats = matrix_to_quat_many(rots)
            qpos[:, 3:] = quats
            qvel[:, 3:] = np.einsum("nji,nj->ni", rots, wdot)  # R^T w: the ball joint's qvel
            force[:, 3:] = np.einsum("nji,nj->ni", rots[:-1], wdot[1:] - wdot[:-1]) * (self.ARMATURE_ROT * inv)
            R_end, w_end = rots[-1], wdot[-1]
        self._qpos_rows, self._qvel_rows, self._force_rows = qpos, qvel, force
        self._i = 0
        self._n = n
        # the state at the period's end (the next period starts from it)
        self.p, self.v, self.R, self.w = pos[-1], vel[-1], R_end, w_end

    def control(self, model, data) -> None:
        i = self._i
        if i >= self._n:  # more physics steps than the period has: hold the last instant
            i = self._n
            data.qfrc_applied[self._qvel:self._qvel + 6] = 0.0
        else:
            data.qfrc_applied[self._qvel:self._qvel + 6] = self._force_rows[i]
        a = self._qpos
        data.qpos[a:a + 7] = self._qpos_rows[i]
        data.qvel[self._qvel:self._qvel + 6] = self._qvel_rows[i]
        self._i = i + 1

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
                 contact_timeconst: float = 0.0, contact_dmax: float = 0.99):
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
        opts = {k: float(extra.get(k, v)) for k, v in self._defaults.items()}
        self._configure(robot, opts)
        self.scene = build_scene(options.world, options.base_dir)
        self.driver = load_driver(robot)
        xml = self._mjcf(self.scene, self.driver, opts)
        try:
            self.model = mujoco.MjModel.from_xml_string(xml)
        except ValueError as exc:
            where = f"{self.scene.name}: " if self.scene.user_root is not None else ""
            raise BackendError(f"{where}MuJoCo cannot build the world: {exc}") from None
        self.data = mujoco.MjData(self.model)
        self._index()
        self._rng = np.random.default_rng(options.seed)
        self._noise_block: list[float] = []
        self._noise_at = 0
        self._tick = 0
        self._twist = np.zeros(6)
        self._p_d = np.zeros(3)  # tip setpoint, m
        self._R_d = np.eye(3)
        p_EF = np.array([0.0, 0.0, -self._tool_length])
        self._p_EF = p_EF
        self._flange_d = self._p_d + self._R_d @ p_EF
        self.driver.start(self.model, self.data, self._flange_d.copy(), self._R_d.copy())
        self._place_table()
        mujoco.mj_forward(self.model, self.data)
        self._angles = (0.0, 0.0, 0.0)
        self._flange_angles = (0.0, 0.0, 0.0)
        self._cmd_angles = (0.0, 0.0, 0.0)
        self._state = self._measure()

    def read(self) -> State6:
        """The state at the end of the last period."""
        if self.data is None:
            raise BackendError("the MuJoCo world is not running: call reset() first")
        return self._state

    def command(self, twist: Twist6) -> None:
        """The tool-tip twist (world axes; mm/s and rad/s) to hold over the coming period."""
        values = tuple(float(v) for v in twist)
        if len(values) != 6 or not all(math.isfinite(v) for v in values):
            raise BackendError(f"non-finite or malformed commanded twist {tuple(twist)}; the robot was not moved")
        self._twist = np.array([values[0] * MM, values[1] * MM, values[2] * MM, values[3], values[4], values[5]])

    def step(self) -> None:
        """One control period: setpoint, flange driver, physics substeps, supervision, sensor."""
        if self.data is None:
            raise BackendError("the MuJoCo world is not running: call reset() first")
        T, model, data, driver = self.period, self.model, self.data, self.driver
        v, w = self._twist[:3], self._twist[3:]
        self._p_d = self._p_d + T * v
        self._R_d = rotation_exp(T * w) @ self._R_d
        flange_d = self._p_d + self._R_d @ self._p_EF
        flange_twist = np.concatenate([(flange_d - self._flange_d) / T, w])
        self._flange_d = flange_d
        driver.command(flange_twist, T)
        self._place_table()
        control, step = driver.control, mujoco.mj_step
        for _ in range(self._n):
            control(model, data)
            step(model, data)
        self._tick += 1
        fault = driver.check(model, data)
        mujoco.mj_forward(model, data)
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
        damping = getattr(robot, "damping", None)
        self._damping = DEFAULT_DAMPING if damping is None else float(damping)
        if not (self._damping >= 0 and math.isfinite(self._damping)):
            raise BackendError(f"the wrist damping must be >= 0 (fraction of critical), got {damping}")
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
        masses = np.concatenate([[self._mass] * 3, self._inertia])
        self._d = 2.0 * self._damping * np.sqrt(self._k * masses)
        self._k_list, self._d_list = self._k.tolist(), self._d.tolist()
        self._centre_list = self._centre.tolist()
        self._timeconst = opts["contact_timeconst"] or 2.0 * self._dt
        self._dmax = opts["contact_dmax"]
        if not (0 < self._dmax < 1):
            raise BackendError(f"contact_dmax must lie in (0, 1), got {self._dmax:g}")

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
        solref = f"{self._timeconst:.9g} 1"
        solimp = f"{self._dmax:.6g} {self._dmax:.6g} 0.001 0.5 2"
        root = scene.user_root if scene.user_root is not None else ET.Element("mujoco", model=scene.name)
        option = root.find("option")
        if option is None:
            option = ET.Element("option")
            root.insert(0, option)
        option.set("timestep", f"{self._dt:.12g}")
        option.set("integrator", "implicitfast")
        option.set("cone", "pyramidal")
        option.set("impratio", "1")
        if option.get("gravity") is None:
            option.set("gravity", "0 0 9.81")  # down is +z, towards the table
        flag = option.find("flag")
        if flag is None:
            flag = ET.SubElement(option, "flag")
        flag.set("multiccd", "enable")
        compiler = root.find("compiler")
        if compiler is None:
            compiler = ET.SubElement(root, "compiler")
        compiler.set("angle", "radian")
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
        self._table_q = self._table_v = None
        if self.scene.moving:
            j = model.joint(f"{self.scene.moving}_slide")
            self._table_q, self._table_v = int(j.qposadr[0]), int(j.dofadr[0])
        self._vel = np.zeros(6)

    def _place_table(self) -> None:
        """Put a moving table where its constant velocity has taken it (once a period)."""
        if self._table_q is None:
            return
        t = self._tick * self.period
        speed = self.scene.velocity * MM
        self.data.qpos[self._table_q] = speed * t
        self.data.qvel[self._table_v] = speed

    # ---- measurement ---------------------------------------------------------------------------

    def wrist_wrench(self) -> tuple[float, ...]:
        """The wrist's spring-damper wrench on the tool, at the tip, world axes (N, N*m), no noise.

        The joints' generalized forces are the force and the moment at C in flange axes; turned
        into world axes, the moment carried from C to the tip: ``M_tip = M_C + p_EC × F``.
        """
        data = self.data
        q = data.qpos[self._wq:self._wq + 6].tolist()
        qd = data.qvel[self._wv:self._wv + 6].tolist()
        k, d = self._k_list, self._d_list
        t = [-k[i] * q[i] - d[i] * qd[i] for i in range(6)]
        F = data.xmat[self._flange].tolist()
        E = data.xmat[self._tool].tolist()
        fx = F[0] * t[0] + F[1] * t[1] + F[2] * t[2]
        fy = F[3] * t[0] + F[4] * t[1] + F[5] * t[2]
        fz = F[6] * t[0] + F[7] * t[1] + F[8] * t[2]
        mx = F[0] * t[3] + F[1] * t[4] + F[2] * t[5]
        my = F[3] * t[3] + F[4] * t[4] + F[5] * t[5]
        mz = F[6] * t[3] + F[7] * t[4] + F[8] * t[5]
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
        fx, fy, fz, mx, my, mz = self.wrist_wrench()
        if self._noise:
            nx, ny, nz = self._gauss3()
            fx, fy, fz = fx + nx, fy + ny, fz + nz
        mujoco.mj_objectVelocity(model, data, mujoco.mjtObj.mjOBJ_BODY, self._tool, self._vel, 0)
        wx, wy, wz, vx, vy, vz = self._vel.tolist()
        R = data.xmat[self._tool].tolist()
        x, y, z = data.xpos[self._tool].tolist()
        q = self._resolution
        if q > 0:
            x, y, z = (q * math.floor(c / (MM * q) + 0.5) for c in (x, y, z))
        else:
            x, y, z = x / MM, y / MM, z / MM
        self._angles = _angles(R, self._angles)
        fl = data.xpos[self._flange].tolist()
        self._flange_angles = _angles(data.xmat[self._flange].tolist(), self._flange_angles)
        self._cmd_angles = _angles(self._R_d.ravel().tolist(), self._cmd_angles)
        c = self._p_d.tolist()
        return State6(self._tick * self.period, Pose6(x, y, z, *self._angles),
                      Twist6(vx / MM, vy / MM, vz / MM, wx, wy, wz),
                      Wrench6(fx, fy, fz, mx / MM, my / MM, mz / MM),
                      Pose6(c[0] / MM, c[1] / MM, c[2] / MM, *self._cmd_angles),
                      Pose6(fl[0] / MM, fl[1] / MM, fl[2] / MM, *self._flange_angles),
                      tuple(R), tuple(self.driver.joints(data)))

    def _gauss3(self) -> tuple[float, float, float]:
        if self._noise_at + 3 > len(self._noise_block):
            # drawn in blocks: the same seed gives the same readings, at a fraction of the cost
            self._noise_block = (self._noise * self._rng.standard_normal(3 * 1024)).tolist()
            self._noise_at = 0
        i = self._noise_at
        self._noise_at = i + 3
        return self._noise_block[i], self._noise_block[i + 1], self._noise_block[i + 2]


def _angles(R, previous: tuple[float, float, float]) -> tuple[float, float, float]:
    """Pose6's fixed-axis angles of a row-major rotation, each unwrapped next to ``previous``."""
    ay = math.asin(max(-1.0, min(1.0, -R[6])))
    new = (math.atan2(R[7], R[8]), ay, math.atan2(R[3], R[0]))
    return tuple(_unwrap(a, b) for a, b in zip(new, previous))  # type: ignore[return-value]
