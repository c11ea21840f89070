# ur5e.py - the UR5e arm as a flange driver of the MuJoCo backend: Fig. 8 resolution, joint servos, supervision
"""``arm ur5e``: the six-joint arm that moves the flange of the MuJoCo world (DESIGN.md §8).

The MuJoCo backend (:mod:`ctl_lang.backends.mujoco_world`) asks a *flange driver* to move the
flange; ``arm point`` is the ideal one, :class:`Ur5eDriver` is this arm. Per control period the
backend hands it the flange twist the executor asked for; the driver does what part II's Fig. 8
does after the external loops:

1. **resolution** (:meth:`Ur5eDriver.command`): the twist is integrated into a flange setpoint
   pose ``X_WF,d`` (exactly as the ideal robot integrates it), and the joint setpoint ``q_d`` is
   moved to it by one damped-least-squares step on MuJoCo's flange Jacobian (``mj_jacBody``) at
   ``q_d``: ``Δq = Jᵀ (J Jᵀ + λ² I)⁻¹ Δx`` (rotation rows weighted by :data:`ROTATION_LENGTH`).
   Away from singularities λ = 0 (the exact solution, ``J⁻¹ Δx``); within a margin of one, λ
   grows as the nearness measure shrinks (the smallest factor of the UR's ``det J``, which also
   says which joint is to blame).
   Aiming at the integrated pose, not only the twist, keeps the joint setpoint from drifting away
   from the Cartesian path. The setpoint is a **step held over the period** (docs/laws.md, "one
   timing"): the compiler's loop model assumes exactly that.
2. **servo** (:meth:`Ur5eDriver.control`, every physics step): each joint's closed position loop
   is ``h(s) = ω²/(s² + 2ζωs + ω²)`` with the robot block's ``omega``, ``zeta``.

   - ``computed_torque`` (default, part II's "nonlinear decoupling in joint space"):
     ``τ = M(q)·(kp·e − kd·q̇) + bias``, ``kp ≈ ω²``, ``kd ≈ 2ζω`` (:func:`servo_gains`: matched
     to the physics step), on MuJoCo's own mass matrix
     (``mj_mulM``) and bias forces (``qfrc_bias``), so ``ë + kd·ė + kp·e = 0`` on every joint.
     The mass matrix is the whole tree's: the dofs of the compliant wrist below the flange enter
     with their last accelerations, so the wrist's inertial reaction is cancelled too.
   - ``independent`` (as many industrial robots): ``τ_i = M_ii(q_0)·(kp·e_i − kd·q̇_i) + g_i(q)``
     with ``q_0`` the start pose (same bandwidth there) and ``g`` the gravity of everything the
     arm carries, wrist and tool included. The inertial coupling between joints is left in, so a
     step of one joint moves the others and ``h(s)`` holds only near ``q_0``.

   Both servos feed the contact forces acting on the arm's joints forward (MuJoCo's
   ``qfrc_constraint`` of the last step): part II's assumption 1 (§4), "the influence of contact
   forces on the position loops is negligible or compensated for". Without it the arm gives way:
   on the bench (:class:`ArmBench`), a flange setpoint pushed 3.2 mm into a held tool (10 N on
   the wrist) leaves the flange 2.8 mm short and the wrist reading 1.6 N; with it, 0.001 mm and
   9.7 N. (The mass matrix and bias forces are those MuJoCo computed for the last physics step,
   1 ms old.) Gravity
   (arm, wrist and tool) is in ``bias`` / ``g``, so a resting arm holds its pose exactly and a
   resting tool reads only what the wrist itself sees.
3. **supervision** (:meth:`Ur5eDriver.check`, after each period): joint range (±360°), joint
   speed (180°/s), nearness to a singularity (the nearness measure below
   :data:`SINGULAR_FLOOR`, or the damped solution departing from the asked motion by more than
   :data:`DEPARTURE_TOLERANCE`), flange outside the reach (850 mm from the shoulder), an arm link
   touching the world (its contact force would otherwise be fed forward like the tool's). Each is a
   ``(kind, message)`` naming the joint; the backend raises :class:`BackendFault`.

Torques go to the arm through its six motor actuators (``ctrl``). Nothing here picks the
integrator: the backend's physics step (milliseconds) is two orders of magnitude below the
servo's time constants (``1/ω`` ≈ 90 ms), so any of MuJoCo's integrators holds them.

Frames follow STYLE.md: ``W`` world (MuJoCo's), ``B`` arm base (DH frame 0), ``F`` flange (DH
frame 6). SI units throughout (the backend converts at the protocol).
"""

from __future__ import annotations

import math
from types import SimpleNamespace
from typing import Any, Optional

import mujoco
import numpy as np

from . import ur5e_model as model_figures
from .base import BackendError
from .ur5e_model import JOINT_NAMES, JOINT_RANGE, JOINT_SPEED, JOINT_TITLES, REACH

__all__ = ["Ur5eDriver", "base_placement", "BASE_IN_WORLD", "DEPARTURE_TOLERANCE", "SINGULAR_FLOOR",
           "ROTATION_LENGTH", "singularity_factors"]

#: where the arm's base (DH frame 0) stands in the MuJoCo world's frame W (the tool's start
#: frame, +z down towards the table), m: on the table, on the open side of contour3d's S-edge
#: (the edge lies in x 0..280 mm, y 0..490 mm; the base faces it from x = 550 mm, half way up
#: y), so the whole path stays 0.30-0.60 m from the base axis, the elbow bent and the wrist
#: clear of the base axis. wall3d and insertion3d move only near the start, 0.6 m away.
BASE_IN_WORLD = (0.55, 0.245, 0.0075)

#: rotation rows of the Jacobian are weighted by this length (m per rad), so that translation and
#: rotation errors compare: 1 degree of flange rotation counts like 1.7 mm
ROTATION_LENGTH = 0.1
#: nearness to a singularity is the smallest of the three factors of det J
#: (:func:`singularity_factors`, 1 far away, 0 at the singularity): damping starts below
#: DAMPING_MARGIN (q3 or q5 within 5.7° of 0/180°, or the wrist 82 mm from the base axis) ...
DAMPING_MARGIN = 0.1
#: ... and the arm is stopped below SINGULAR_FLOOR (1.1°, 16 mm)
SINGULAR_FLOOR = 0.02
DAMPING_MAX = 0.02  # m, λ at a singularity (weighted Jacobian)
#: relative departure of the damped solution from the asked flange motion that stops the arm
DEPARTURE_TOLERANCE = 0.05
_MIN_MOTION = 1e-6  # m per period: below this the departure is not judged (standing still)


def _skew(w: np.ndarray) -> np.ndarray:
    return np.array([[0.0, -w[2], w[1]], [w[2], 0.0, -w[0]], [-w[1], w[0], 0.0]])


def _expm_so3(w: np.ndarray) -> np.ndarray:
    """Rotation by the vector ``w`` (axis·angle, rad), through MuJoCo's quaternion helpers."""
    angle = math.sqrt(float(w @ w))
    if angle < 1e-12:
        return np.eye(3) + _skew(w)
    quat, R = np.empty(4), np.empty(9)
    mujoco.mju_axisAngle2Quat(quat, w / angle, angle)
    mujoco.mju_quat2Mat(R, quat)
    return R.reshape(3, 3)


def _log_so3(R: np.ndarray) -> np.ndarray:
    """The rotation vector (axis·angle, |angle| <= pi) of ``R``, through MuJoCo's quaternions."""
    quat, w = np.empty(4), np.empty(3)
    mujoco.mju_mat2Quat(quat, np.ascontiguousarray(R, dtype=float).reshape(9))
    mujoco.mju_quat2Vel(w, quat, 1.0)
    return w


def _quat_from_matrix(R: np.ndarray) -> tuple[float, float, float, float]:
    q = np.zeros(4)
    mujoco.mju_mat2Quat(q, np.ascontiguousarray(R, dtype=float).reshape(9))
    return tuple(float(v) for v in q)


def base_placement(base_pos=BASE_IN_WORLD, gravity=(0.0, 0.0, 9.81), facing=(0.0, 0.0, 0.0)):
    """The base's pose ``(base_pos, base_quat)`` in W: upright (its z against ``gravity``), its
    x axis pointing horizontally at ``facing`` (the tool's start, W's origin, by default)."""
    up = -np.asarray(gravity, dtype=float)
    up = up / np.linalg.norm(up) if np.linalg.norm(up) > 0 else np.array([0.0, 0.0, 1.0])
    p = np.asarray(base_pos, dtype=float)
    toward = np.asarray(facing, dtype=float) - p
    toward = toward - up * float(toward @ up)
    if np.linalg.norm(toward) < 1e-9:  # facing straight up or down: any horizontal x will do
        toward = np.cross(up, [1.0, 0.0, 0.0]) if abs(up[0]) < 0.9 else np.cross(up, [0.0, 1.0, 0.0])
    toward = toward / np.linalg.norm(toward)
    R_WB = np.column_stack([toward, np.cross(up, toward), up])
    return tuple(float(v) for v in p), _quat_from_matrix(R_WB)


def servo_gains(omega: float, zeta: float, dt: float) -> tuple[float, float]:
    """``(kp, kd)`` of the joint loops ``ë = −kp·e − kd·ė``: ``ω²`` and ``2ζω`` in continuous time
    (``dt`` = 0); for a physics step ``dt`` the gains whose semi-implicit Euler loop (MuJoCo's
    step: ``v += dt·a``, then ``q += dt·v``) has exactly the poles ``exp(s·dt)`` of ``h(s)``, so
    the sampled joint response is h(s)'s and not one with the step's extra damping (at 1 ms the
    continuous gains give 2.74 % overshoot for h(s)'s 2.84 %)."""
    if dt <= 0:
        return omega * omega, 2.0 * zeta * omega
    # the loop's matrix has det = 1 − dt·kd and trace = 2 − dt²·kp − dt·kd
    decay = math.exp(-zeta * omega * dt)
    damped = omega * math.sqrt(max(1.0 - zeta * zeta, 0.0))
    kd = (1.0 - decay * decay) / dt
    kp = (2.0 - dt * kd - 2.0 * decay * math.cos(damped * dt)) / (dt * dt)
    return kp, kd


def singularity_factors(q) -> dict[str, float]:
    """The three factors of the UR Jacobian's determinant, ``det J = a2·a3·s3·s5·(c2·a2 + c23·a3
    + s234·d5)``, each normalised to 1 far from its singularity: ``elbow`` (q3 = 0, the arm
    stretched), ``wrist`` (q5 = 0 or 180°, wrist 1 and wrist 3 aligned), ``shoulder`` (the wrist
    over the base axis)."""
    a2, a3, d5 = model_figures.A[1], model_figures.A[2], model_figures.D[4]
    shoulder = math.cos(q[1]) * a2 + math.cos(q[1] + q[2]) * a3 + math.sin(q[1] + q[2] + q[3]) * d5
    return {"elbow": abs(math.sin(q[2])), "wrist": abs(math.sin(q[4])),
            "shoulder": abs(shoulder) / (abs(a2) + abs(a3))}


_SINGULAR_WORDS = {
    "elbow": "the elbow (q3) at {q3:.1f}°: the arm is stretched",
    "wrist": "wrist 2 (q5) at {q5:.1f}°: the wrist 1 and wrist 3 axes line up",
    "shoulder": "the base (q1): the wrist is over the base axis",
}


class Ur5eDriver:
    """The UR5e as the MuJoCo backend's flange driver (see the module docstring).

    ``robot`` is the plan's RobotPlan (``omega``, ``zeta``, ``servo``); keyword arguments override
    it for tests and benchmarks. ``base_pos``/``base_quat`` place the base in W (default
    :func:`base_placement`: :data:`BASE_IN_WORLD`, upright in the backend's +z gravity).
    """

    name = "ur5e"

    def __init__(self, robot: Any = None, *, omega: Optional[float] = None, zeta: Optional[float] = None,
                 servo: Optional[str] = None, base_pos=None, base_quat=None, flange_children: str = ""):
        self.omega = float(omega if omega is not None else getattr(robot, "omega", 11.0))
        self.zeta = float(zeta if zeta is not None else getattr(robot, "zeta", 0.75))
        self.servo = servo or getattr(robot, "servo", "computed_torque") or "computed_torque"
        if self.servo not in ("computed_torque", "independent"):
            raise BackendError(f"unknown servo `{self.servo}` (the UR5e has computed_torque and independent)")
        if not (self.omega > 0 and self.zeta > 0 and math.isfinite(self.omega) and math.isfinite(self.zeta)):
            raise BackendError(f"the joint position loops need omega > 0 and zeta > 0, got {self.omega}, {self.zeta}")
        self.kp, self.kd = servo_gains(self.omega, self.zeta, 0.0)  # set for the physics step in start()
        if base_pos is None:
            base_pos, default_quat = base_placement()
            base_quat = default_quat if base_quat is None else base_quat
        self.base_pos = tuple(base_pos)
        self.base_quat = tuple(base_quat) if base_quat is not None else (1.0, 0.0, 0.0, 0.0)
        self.flange_children = flange_children
        self.q_d = np.zeros(6)  # joint setpoint, held over the period
        self.asked_speed = np.zeros(6)  # |Δq|/T of the last period, rad/s
        self.departure = 0.0  # relative departure of the last resolution step
        self.nearness = 1.0  # smallest singularity factor at q_d (1 far, 0 singular)
        self._model = None

    # ---- the model ------------------------------------------------------------------------------

    def mjcf(self) -> tuple[str, str]:
        """(bodies for ``<worldbody>``, motors for ``<actuator>``); the flange is body ``flange``."""
        return model_figures.arm_mjcf(self.base_pos, self.base_quat, self.flange_children)

    def _bind(self, model, data) -> None:
        """Look up the arm's addresses in the compiled model; make a scratch data for kinematics."""
        joints = [model.joint(name) for name in JOINT_NAMES]
        self._qadr = np.array([int(model.jnt_qposadr[j.id]) for j in joints])
        self._dadr = np.array([int(model.jnt_dofadr[j.id]) for j in joints])
        self._act = np.array([model.actuator(f"ur5e_motor{i + 1}").id for i in range(6)])
        for name, adr in (("joints", self._qadr), ("dofs", self._dadr), ("motors", self._act)):
            if not np.array_equal(adr, np.arange(adr[0], adr[0] + 6)):
                raise BackendError(f"internal: the UR5e's {name} are not contiguous in the model")
        # the servo runs every physics step: plain slices are the cheapest views
        self._qs = slice(int(self._qadr[0]), int(self._qadr[0]) + 6)
        self._ds = slice(int(self._dadr[0]), int(self._dadr[0]) + 6)
        self._as = slice(int(self._act[0]), int(self._act[0]) + 6)
        self._flange = model.body("flange").id
        self._base = model.body("ur5e_base").id
        self._model = model
        self._jsub = np.zeros((3, model.nv))
        self._acc = np.zeros(model.nv)
        self._res = np.zeros(model.nv)
        self._speed_limit = np.array(JOINT_SPEED)
        self._eye = np.eye(6)
        self._dx = np.zeros(6)
        self._views_of = None
        self._start_time = -math.inf
        self._weights = np.array([1.0, 1.0, 1.0, ROTATION_LENGTH, ROTATION_LENGTH, ROTATION_LENGTH])
        self._gravity = np.array(model.opt.gravity, dtype=float)
        self._subtree_mass = float(model.body_subtreemass[self._base])
        arm_bodies = {model.body(name).id for name in model_figures.BODY_NAMES}
        self._arm_geom = np.array([int(model.geom_bodyid[g]) in arm_bodies for g in range(model.ngeom)], dtype=bool)

    def base_pose(self, data) -> tuple[np.ndarray, np.ndarray]:
        """``(p_WB, R_WB)``: the base frame in W."""
        return data.xpos[self._base].copy(), data.xmat[self._base].reshape(3, 3).copy()

    def shoulder_centre(self, data) -> np.ndarray:
        """The shoulder centre in W: DH frame 1's origin, ``d1`` above the base."""
        p, R = self.base_pose(data)
        return p + R[:, 2] * model_figures.D[0]

    # ---- start -----------------------------------------------------------------------------------

    def start(self, model, data, flange_pos, flange_rot) -> None:
        """Put the arm at rest with its flange at ``flange_pos`` (m) / ``flange_rot`` (3x3) in W."""
        self._bind(model, data)
        self.kp, self.kd = servo_gains(self.omega, self.zeta, float(model.opt.timestep))
        mujoco.mj_kinematics(model, data)
        p_WB, R_WB = self.base_pose(data)
        target = np.eye(4)
        target[:3, :3] = R_WB.T @ np.asarray(flange_rot, dtype=float).reshape(3, 3)
        target[:3, 3] = R_WB.T @ (np.asarray(flange_pos, dtype=float) - p_WB)
        q = solve_ik(target)
        if q is None:
            raise BackendError("the UR5e cannot put its flange at the start pose the world asks for "
                             f"({np.linalg.norm(target[:3, 3]):.3f} m from its base)")
        data.qpos[self._qadr] = q
        data.qvel[self._dadr] = 0.0
        mujoco.mj_forward(model, data)
        self.q_d = q.copy()
        self.asked_speed = np.zeros(6)
        self.departure = 0.0
        self.p_d = data.xpos[self._flange].copy()
        self.R_d = data.xmat[self._flange].reshape(3, 3).copy()
        self._kinematic_twin(data)
        self._start_time = float(data.time)
        # the independent servo's gains: the mass matrix's diagonal at the start pose, wrist
        # and tool included (they move with the arm)
        full = np.zeros((model.nv, model.nv))
        mujoco.mj_fullM(model, data, full)
        self.inertia_nominal = full[self._dadr, self._dadr].copy()
        self.nearness = min(singularity_factors(self.q_d).values())
        self._shoulder = self.shoulder_centre(data).tolist()  # the base does not move

    # ---- Fig. 8: resolution ------------------------------------------------------------------------

    def _kinematic_twin(self, data) -> None:
        """A MuJoCo model of the arm alone, mounted where the arm stands in the world: the
        resolution evaluates the flange Jacobian at the joint *setpoint*, and doing that on the
        world's model would recompute every workpiece geom (contour3d has 374) each period."""
        p_WB = data.xpos[self._base]
        q_WB = data.xquat[self._base]
        bodies, _ = model_figures.arm_mjcf(tuple(p_WB), tuple(q_WB), actuators=False)
        self._kin_model = mujoco.MjModel.from_xml_string(f"<mujoco><worldbody>{bodies}</worldbody></mujoco>")
        self._kin = mujoco.MjData(self._kin_model)
        self._kin_flange = self._kin_model.body("flange").id
        self._jacp = np.zeros((3, 6))
        self._jacr = np.zeros((3, 6))
        self._J = np.zeros((6, 6))

    def _jacobian(self, q: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """MuJoCo's flange Jacobian (6x6, [linear; angular], W axes) and flange pose at ``q``."""
        m, kin, flange = self._kin_model, self._kin, self._kin_flange
        kin.qpos[:] = q
        mujoco.mj_kinematics(m, kin)
        mujoco.mj_comPos(m, kin)
        mujoco.mj_jacBody(m, kin, self._jacp, self._jacr, flange)
        J = self._J
        J[:3], J[3:] = self._jacp, self._jacr
        return J, kin.xpos[flange].copy(), kin.xmat[flange].reshape(3, 3).copy()

    def command(self, twist, period) -> None:
        """The flange twist (6,: m/s then rad/s, W axes, at the flange origin) for the coming period."""
        v = np.asarray(twist, dtype=float)
        self.p_d = self.p_d + v[:3] * period
        w = v[3:]
        if w.any():
            self.R_d = _expm_so3(w * period) @ self.R_d
        J, p, R = self._jacobian(self.q_d)
        dxw = self._dx
        dxw[:3] = self.p_d - p
        dxw[3:] = _log_so3(self.R_d @ R.T)
        dxw *= self._weights
        Jw = J * self._weights[:, None]
        self.nearness = min(singularity_factors(self.q_d).values())
        if self.nearness >= DAMPING_MARGIN:  # far from singularities: the exact solution
            dq = np.linalg.solve(Jw, dxw)
            self.departure = 0.0
        else:  # damped least squares, the damping growing towards the singularity
            lam2 = (DAMPING_MAX * (1.0 - self.nearness / DAMPING_MARGIN)) ** 2
            dq = Jw.T @ np.linalg.solve(Jw @ Jw.T + lam2 * self._eye, dxw)
            asked = math.sqrt(float(dxw @ dxw))
            miss = Jw @ dq - dxw
            self.departure = math.sqrt(float(miss @ miss)) / asked if asked > _MIN_MOTION else 0.0
        self.q_d = self.q_d + dq
        self.asked_speed = dq / period

    # ---- servo -------------------------------------------------------------------------------------

    def control(self, model, data) -> None:
        """Joint torques for the coming physics step (into the motors' ``ctrl``)."""
        if data is not self._views_of:
            self._view(data)
        v = self._views
        if data.time <= self._start_time:  # no physics step yet: see :meth:`_first_step`
            return self._first_step(model, data)
        acc = self.kp * (self.q_d - v.q) - self.kd * v.qd
        if self.servo == "computed_torque":
            self._acc[:] = v.qacc  # the wrist's dofs keep their last accelerations
            self._acc[self._ds] = acc
            mujoco.mj_mulM(model, data, self._res, self._acc)
            tau = self._res[self._ds] + v.bias
        else:
            tau = self.inertia_nominal * acc + self.gravity_torque(model, data)
        v.ctrl[:] = tau - v.constraint - v.passive

    def _first_step(self, model, data) -> None:
        """The first step after :meth:`start`: the constraint forces and accelerations in ``data``
        come from whatever the backend computed while building (a workpiece constraint still
        active then would give hundreds of N·m), not from a step the servo saw; hold the arm on
        its model alone (M·acc + bias − passive) and feed contacts forward from the next step."""
        v = self._views
        acc = self.kp * (self.q_d - v.q) - self.kd * v.qd
        if self.servo == "computed_torque":
            self._acc[:] = 0.0
            self._acc[self._ds] = acc
            mujoco.mj_mulM(model, data, self._res, self._acc)
            tau = self._res[self._ds] + v.bias
        else:
            tau = self.inertia_nominal * acc + self.gravity_torque(model, data)
        v.ctrl[:] = tau - v.passive

    def _view(self, data) -> None:
        """Views of the arm's slices of ``data`` (its arrays never move), made once: the servo
        runs every physics step and each attribute lookup on MjData costs a wrapper."""
        v = SimpleNamespace()
        v.q, v.qd, v.qacc = data.qpos[self._qs], data.qvel[self._ds], data.qacc
        v.bias, v.constraint = data.qfrc_bias[self._ds], data.qfrc_constraint[self._ds]
        v.passive, v.ctrl = data.qfrc_passive[self._ds], data.ctrl[self._as]
        self._views, self._views_of = v, data

    def gravity_torque(self, model, data) -> np.ndarray:
        """The joint torques that hold up everything the arm carries (its links, wrist and tool)."""
        mujoco.mj_jacSubtreeCom(model, data, self._jsub, self._base)
        return -self._subtree_mass * (self._jsub[:, self._dadr].T @ self._gravity)

    # ---- supervision -------------------------------------------------------------------------------

    def check(self, model, data) -> Optional[tuple[str, str]]:
        """The first supervision fault after a period as ``(kind, message)``, or None."""
        # a link touching a workpiece first: the contact is the cause of what it does to the
        # joints (a link started against a workpiece was reported as a joint over its speed)
        touching = self._collision(model, data)
        if touching:
            return ("collision", touching)
        # six numbers each: plain floats are cheaper than numpy here (this runs every period)
        q, qd = data.qpos[self._qs].tolist(), data.qvel[self._ds].tolist()
        for i, (asked, measured) in enumerate(zip(self.q_d.tolist(), q)):
            angle = asked if abs(asked) >= abs(measured) else measured
            if abs(angle) > JOINT_RANGE:
                return ("joint limit", f"joint q{i + 1} ({JOINT_TITLES[i]}) at {math.degrees(angle):.1f}°, "
                                       f"beyond its ±{math.degrees(JOINT_RANGE):.0f}° range")
        for i, (asked, measured) in enumerate(zip(self.asked_speed.tolist(), qd)):
            speed = max(abs(asked), abs(measured))
            if speed > JOINT_SPEED[i]:
                return ("joint speed limit", f"joint q{i + 1} ({JOINT_TITLES[i]}) at {math.degrees(speed):.0f}°/s, "
                                             f"over its {math.degrees(JOINT_SPEED[i]):.0f}°/s")
        if self.nearness < SINGULAR_FLOOR or self.departure > DEPARTURE_TOLERANCE:
            return ("singularity", self._singular_message())
        for what, point in (("flange", data.xpos[self._flange].tolist()), ("flange setpoint", self.p_d.tolist())):
            distance = math.dist(point, self._shoulder)
            if distance > REACH:
                return ("reach", f"the {what} is {distance * 1e3:.0f} mm from the shoulder (q2), "
                                 f"beyond the arm's {REACH * 1e3:.0f} mm reach")
        return None

    def _collision(self, model, data) -> Optional[str]:
        """A contact of an arm link with the world, as a message naming the link's joint."""
        if data.ncon == 0:
            return None
        pairs = data.contact.geom[:data.ncon]
        hit = self._arm_geom[pairs]
        for row in np.flatnonzero(hit.any(axis=1)):
            mine, other = (pairs[row, 0], pairs[row, 1]) if hit[row, 0] else (pairs[row, 1], pairs[row, 0])
            link = model_figures.BODY_NAMES.index(model.body(int(model.geom_bodyid[mine])).name)
            other_name = model.geom(int(other)).name or f"geom {int(other)}"
            return (f"link {link + 1} of the arm, moved by joint q{link + 1} ({JOINT_TITLES[link]}), "
                    f"touches `{other_name}`")
        return None

    def _singular_message(self) -> str:
        factors = singularity_factors(self.q_d)
        which = min(factors, key=factors.get)
        degrees = {f"q{i + 1}": math.degrees(self.q_d[i]) for i in range(6)}
        how = (f"the damped motion departs from the asked one by {self.departure:.0%}"
               if self.departure > DEPARTURE_TOLERANCE else
               f"nearness {self.nearness:.3f}, under {SINGULAR_FLOOR}")
        return f"near a singularity of {_SINGULAR_WORDS[which].format(**degrees)} ({how})"

    def joints(self, data) -> tuple:
        """Joint angles q1..q6 (rad)."""
        return tuple(float(v) for v in data.qpos[self._qadr])


# ---- inverse kinematics at the start ------------------------------------------------------------

def _dh_jacobian(q) -> tuple[np.ndarray, np.ndarray]:
    """Base-frame flange Jacobian from the DH frames (for the start's IK only) and the flange pose."""
    frames = model_figures.dh_frames(q)
    p = frames[-1][:3, 3]
    J = np.zeros((6, 6))
    for i in range(6):
        z, o = frames[i][:3, 2], frames[i][:3, 3]
        J[:3, i] = np.cross(z, p - o)
        J[3:, i] = z
    return J, frames[-1]


def _elbow_up(q) -> bool:
    """The elbow (DH frame 2's origin) above the line from the shoulder to wrist 1."""
    frames = model_figures.dh_frames(q)
    shoulder, elbow, wrist = frames[1][:3, 3], frames[2][:3, 3], frames[3][:3, 3]
    t = np.dot(elbow - shoulder, wrist - shoulder) / max(np.dot(wrist - shoulder, wrist - shoulder), 1e-12)
    return bool((elbow - (shoulder + t * (wrist - shoulder)))[2] > 0)


def _newton(target: np.ndarray, q: np.ndarray, iterations: int = 60) -> Optional[np.ndarray]:
    q = q.copy()
    for _ in range(iterations):
        J, T = _dh_jacobian(q)
        err = np.concatenate([target[:3, 3] - T[:3, 3], _log_so3(target[:3, :3] @ T[:3, :3].T)])
        if np.linalg.norm(err) < 1e-11:
            return q
        step = J.T @ np.linalg.solve(J @ J.T + 1e-6 * np.eye(6), err)
        q = q + np.clip(step, -0.5, 0.5)
    return None


def solve_ik(target: np.ndarray) -> Optional[np.ndarray]:
    """Joint angles putting the flange at ``target`` (4x4, base frame): elbow up, far from singularities.

    Newton iterations from a few elbow-up, tool-down seeds around the target's bearing; of the
    solutions found, the elbow-up one with the largest smallest singularity factor, angles
    wrapped into ±180°.
    """
    bearing = math.atan2(target[1, 3], target[0, 3])
    best, best_score = None, -1.0
    for dq1 in (0.0, -0.3, 0.3):
        for q2 in (-0.6, -1.2, -1.8):
            for q3 in (0.9, 1.6, 2.3):
                # q2 + q3 + q4 = -90° and q5 = -90° point the flange down, as the arm is mounted
                seed = np.array([bearing + math.pi + dq1, q2, q3, -math.pi / 2 - q2 - q3, -math.pi / 2, 0.0])
                q = _newton(target, seed)
                if q is None:
                    continue
                q = (q + math.pi) % (2 * math.pi) - math.pi
                if not _elbow_up(q):
                    continue
                score = min(singularity_factors(q).values())
                if score > best_score:
                    best, best_score = q, score
        if best_score > 0.3:
            break
    return best


# ---- a bench of its own: the arm with a compliant wrist, without the MuJoCo world ---------------
# The coupling figure, the tests and the benchmark drive the arm here: the same driver, a wrist of
# six springs (slides and hinges along the flange axes, a tool of 0.3 kg below), optionally the
# tool held by the world (a weld), so that the wrist's deflection is the force reading.

BENCH_COMPLIANCE = (0.32e-3, 0.32e-3, 0.32e-3, 0.02, 0.02, 0.1)  # m/N and rad/(N·m): contour3d's
BENCH_TIMESTEP = 0.001  # s
_WRIST_AXES = ("1 0 0", "0 1 0", "0 0 1")


def _bench_wrist(compliance, tool_mass: float = 0.3) -> str:
    joints = []
    for i in range(6):
        kind, axis = ("slide", _WRIST_AXES[i]) if i < 3 else ("hinge", _WRIST_AXES[i - 3])
        k = 1.0 / compliance[i]
        # damping: a tenth of critical on the tool's mass / inertia, as a real wrist has some
        inertia = tool_mass if i < 3 else 2e-4
        joints.append(f'<joint name="wrist_{i}" type="{kind}" axis="{axis}" stiffness="{k:.9g}" '
                      f'damping="{0.2 * math.sqrt(k * inertia):.9g}"/>')
    return (f'<body name="tool" pos="0 0 0">{"".join(joints)}'
            f'<inertial pos="0 0 0.02" mass="{tool_mass}" diaginertia="2e-4 2e-4 2e-4"/>'
            '<geom type="sphere" size="0.01" pos="0 0 0.04" contype="0" conaffinity="0"/></body>')


class ArmBench:
    """The arm on a mount, a compliant wrist and tool at its flange, gravity along -z.

    The base stands at W's origin (W = the base frame here). ``flange_pos``/``flange_rot``: the
    flange's start pose (default: pointing down, in front of the base); ``obstacles``: MJCF
    geoms for the world (give them the workpieces' bits, ``contype="2" conaffinity="1"``); ``held``: the tool welded to the
    world where it starts (six-direction contact through the wrist's compliance). ``step_period``
    runs one control period: the driver's command, then its servo at every physics step.
    """

    def __init__(self, servo: str = "computed_torque", flange_pos=(-0.45, -0.25, 0.15), flange_rot=None,
                 omega: float = 11.0, zeta: float = 0.75, rate: float = 100.0, held: bool = False,
                 wrist: bool = True, compliance=BENCH_COMPLIANCE, obstacles: str = ""):
        R = np.diag([1.0, -1.0, -1.0]) if flange_rot is None else np.asarray(flange_rot, dtype=float)
        self.driver = Ur5eDriver(omega=omega, zeta=zeta, servo=servo, base_pos=(0.0, 0.0, 0.0),
                                 base_quat=(1.0, 0.0, 0.0, 0.0),
                                 flange_children=_bench_wrist(compliance) if wrist else "")
        bodies, motors = self.driver.mjcf()
        held = held and wrist
        anchor = '<body name="anchor" mocap="true"/>' if held else ""
        weld = ('<equality><weld body1="anchor" body2="tool" relpose="0 0 0 1 0 0 0" solref="0.005 1"/>'
                '</equality>') if held else ""
        xml = (f'<mujoco><option timestep="{BENCH_TIMESTEP}" integrator="implicitfast"/>'
               f'<worldbody>{bodies}{anchor}{obstacles}</worldbody><actuator>{motors}</actuator>{weld}</mujoco>')
        self.model = mujoco.MjModel.from_xml_string(xml)
        self.data = mujoco.MjData(self.model)
        self.compliance = np.array(compliance)
        self.period = 1.0 / rate
        self.substeps = max(1, round(self.period / BENCH_TIMESTEP))
        self.driver.start(self.model, self.data, np.asarray(flange_pos, dtype=float), R)
        if held:  # the anchor where the tool starts: the weld holds it there
            m, d = self.model, self.data
            tool = m.body("tool").id
            d.mocap_pos[0] = d.xpos[tool]
            mujoco.mju_mat2Quat(d.mocap_quat[0], d.xmat[tool])
            mujoco.mj_forward(m, d)
        self._wdof = np.array([self.model.jnt_dofadr[self.model.joint(f"wrist_{i}").id] for i in range(6)]) \
            if wrist else None
        self.time = 0.0

    def step_period(self, twist=None) -> None:
        """One control period: command the flange twist (W, zero if None), servo, physics."""
        driver, m, d = self.driver, self.model, self.data
        driver.command(np.zeros(6) if twist is None else twist, self.period)
        for _ in range(self.substeps):
            driver.control(m, d)
            mujoco.mj_step(m, d)
        self.time += self.period

    def wrench(self) -> np.ndarray:
        """The force the tool exerts on what holds it, in flange axes (N, N·m): the wrist's springs."""
        return -self.data.qpos[self.model.jnt_qposadr[[self.model.joint(f"wrist_{i}").id for i in range(6)]]] \
            / self.compliance

    def flange(self) -> tuple[np.ndarray, np.ndarray]:
        f = self.driver._flange
        return self.data.xpos[f].copy(), self.data.xmat[f].reshape(3, 3).copy()


# ---- the coupling figure (issue 10): how well do the joint servos decouple the task directions? ----

#: flange start poses of the coupling figure (m, in the arm's base frame, flange pointing down): near
#: the middle of contour3d's path, at its far corner, and close to the base
COUPLING_POSES = ((-0.45, -0.25, 0.15), (-0.62, 0.05, 0.10), (-0.30, -0.30, 0.25))
COUPLING_STEP = 10.0  # N: the force step; moments are compared with it times 0.1 m
_MOMENT_ARM = 0.1  # m


def force_step(servo: str, flange_pos, direction: int = 1, duration: float = 1.0, rate: float = 100.0,
               step: float = COUPLING_STEP) -> dict:
    """A force step in one direction of the flange frame, the tool held by the world.

    The six directions are force-controlled with the paper's PI (eq. 11, kp 1, ki 11 /s, in the
    velocity form of docs/laws.md), normalised by the wrist's compliance; setpoint ``step`` N in
    ``direction`` (0..2 = x, y, z) and zero in the others. Returns the readings' trace and the
    largest response of each of the other five relative to the step (moments over ``step`` ×
    0.1 m).
    """
    R_WF = np.diag([1.0, -1.0, -1.0])
    bench = ArmBench(servo=servo, flange_pos=flange_pos, flange_rot=R_WF, rate=rate, held=True)
    T, c = bench.period, bench.compliance
    kp, ki = 1.0, 11.0
    setpoint = np.zeros(6)
    setpoint[direction] = step
    tare = bench.wrench()  # the tool's weight on the wrist: the resting reading is zero
    previous = np.zeros(6)
    readings = []
    for _ in range(int(round(duration / T))):
        F = bench.wrench() - tare
        v_F = c * (-kp * (F - previous) / T + ki * (setpoint - F))
        previous = F
        _, R = bench.flange()
        bench.step_period(np.concatenate([R @ v_F[:3], R @ v_F[3:]]))
        readings.append(F)
    readings = np.array(readings)
    scale = np.array([step] * 3 + [step * _MOMENT_ARM] * 3)
    others = [i for i in range(6) if i != direction]
    response = np.abs(readings[:, others]).max(axis=0) / scale[others]
    return {"readings": readings, "final": readings[-1, direction], "coupling": float(response.max()),
            "by_direction": dict(zip(("fx", "fy", "fz", "mx", "my", "mz"), [None] * 6)) | {
                ("fx", "fy", "fz", "mx", "my", "mz")[i]: float(r) for i, r in zip(others, response)}}


def coupling_figure(poses=COUPLING_POSES, directions=(0, 1, 2), duration: float = 1.0) -> dict:
    """The coupling figure: for each servo, the largest response of the other five readings to a
    force step in one direction (fraction of the step), over ``poses`` and ``directions``.

    Returns ``{servo: {"coupling": worst, "pose": ..., "direction": ..., "runs": [...]}}``; the
    poses are flange positions in the arm's base frame (the base stands at the origin).
    """
    out = {}
    for servo in ("computed_torque", "independent"):
        runs = []
        for pose in poses:
            for direction in directions:
                result = force_step(servo, pose, direction, duration)
                runs.append({"pose": tuple(pose), "direction": "xyz"[direction],
                             "coupling": result["coupling"], "final": result["final"]})
        worst = max(runs, key=lambda r: r["coupling"])
        out[servo] = {"coupling": worst["coupling"], "pose": worst["pose"], "direction": worst["direction"],
                      "runs": runs}
    return out
