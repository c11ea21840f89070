# ur5e_model.py - the UR5e arm from its published figures: DH kinematics and the MJCF ctl_lang writes
"""The six-joint UR5e arm as numbers and as MJCF text, built by ctl_lang (nothing downloaded).

Figures (Universal Robots' published DH table "for calculations of kinematics and dynamics" and
the UR5e data sheet):

- standard Denavit-Hartenberg parameters ``D``, ``A``, ``ALPHA`` (m, rad); joint i turns frame
  i-1 about its z axis, ``T_{i-1,i} = Rz(q_i) · Tz(d_i) · Tx(a_i) · Rx(alpha_i)``; frame 6 is the
  tool flange (its face, z out of the flange);
- link masses ``MASS`` (kg) and centres of mass ``COM`` (m, each in its own DH frame);
- joint range ±360° on every joint; joint speed 180°/s on every joint (the UR5e data sheet
  gives ±180°/s for all joints; wrists at 360°/s are a UR3 figure);
- reach 850 mm.

Inertias are simple: the upper arm and forearm are solid rods along their DH x axis, the other
links solid balls; the true tensors are not published. Each joint carries an armature, the
gearbox-reflected rotor inertia (an estimate: 0.1 kg·m² on the three big joints, 0.03 on the
wrists), which also keeps MuJoCo's mass matrix well conditioned near stretched poses.

MJCF layout: the body of link i *is* DH frame i (``ur5e_link1`` ... ``ur5e_link5``, and link 6
is the body ``flange``, DH frame 6), so the DH table reads straight off the model and the
centres of mass go in as published. Joint i's hinge sits where frame i-1's z axis is, written in
frame i. Collision shapes are capsules along each link. They carry the MuJoCo backend's tool bits
(``contype=1 conaffinity=2``): they touch the workpieces (``2/1``) but neither each other nor the
tool; the base and shoulder, which stand on the mount, have none.
"""

from __future__ import annotations

import math

import numpy as np

__all__ = ["D", "A", "ALPHA", "MASS", "COM", "JOINT_NAMES", "JOINT_TITLES", "JOINT_RANGE",
           "JOINT_SPEED", "REACH", "ARMATURE", "dh_frames", "forward_kinematics", "arm_mjcf"]

D = (0.1625, 0.0, 0.0, 0.1333, 0.0997, 0.0996)  # m
A = (0.0, -0.425, -0.3922, 0.0, 0.0, 0.0)  # m
ALPHA = (math.pi / 2, 0.0, 0.0, math.pi / 2, -math.pi / 2, 0.0)  # rad
MASS = (3.761, 8.058, 2.846, 1.37, 1.3, 0.365)  # kg
COM = ((0.0, -0.02561, 0.00193), (0.2125, 0.0, 0.11336), (0.15, 0.0, 0.0265),
       (0.0, -0.0018, 0.01634), (0.0, 0.0018, 0.01634), (0.0, 0.0, -0.001159))  # m, DH frame i
JOINT_NAMES = ("ur5e_q1", "ur5e_q2", "ur5e_q3", "ur5e_q4", "ur5e_q5", "ur5e_q6")
JOINT_TITLES = ("base", "shoulder", "elbow", "wrist 1", "wrist 2", "wrist 3")
JOINT_RANGE = 2 * math.pi  # rad, ±360° on every joint
JOINT_SPEED = (math.pi,) * 6  # rad/s, 180°/s on every joint (UR5e data sheet)
REACH = 0.85  # m, from the shoulder centre to the flange
ARMATURE = (0.1, 0.1, 0.1, 0.03, 0.03, 0.03)  # kg·m², reflected rotor inertia (estimate)
BODY_NAMES = ("ur5e_link1", "ur5e_link2", "ur5e_link3", "ur5e_link4", "ur5e_link5", "flange")

# simple shapes: (capsule radius m, rod or ball inertia) per link
_RADIUS = (0.06, 0.054, 0.045, 0.04, 0.04, 0.035)
_BALL_RADIUS = 0.06  # m, the ball standing for the inertia of links 1, 4, 5, 6
_FLANGE_CLEARANCE = 0.02  # m the last capsule stops short of the flange face (the wrist sits there)


def _link_transform(i: int, q: float) -> np.ndarray:
    """``T_{i-1,i}(q)`` of the standard DH convention, 4x4."""
    ct, st = math.cos(q), math.sin(q)
    ca, sa = math.cos(ALPHA[i]), math.sin(ALPHA[i])
    return np.array([[ct, -st * ca, st * sa, A[i] * ct],
                     [st, ct * ca, -ct * sa, A[i] * st],
                     [0.0, sa, ca, D[i]],
                     [0.0, 0.0, 0.0, 1.0]])


def dh_frames(q) -> list[np.ndarray]:
    """Frames 0..6 in the base frame (4x4 each) at joint angles ``q`` (rad)."""
    frames = [np.eye(4)]
    for i in range(6):
        frames.append(frames[-1] @ _link_transform(i, q[i]))
    return frames


def forward_kinematics(q) -> np.ndarray:
    """The flange pose (DH frame 6) in the base frame, 4x4."""
    return dh_frames(q)[-1]


def _fmt(values) -> str:
    return " ".join(f"{float(v):.9g}" for v in values)


def _quat_rx(alpha: float) -> tuple[float, float, float, float]:
    return (math.cos(alpha / 2), math.sin(alpha / 2), 0.0, 0.0)


def _link_inertia(i: int) -> np.ndarray:
    """A simple inertia tensor about the link's centre of mass, in DH frame i (kg·m²)."""
    m = MASS[i]
    if A[i] != 0.0:  # upper arm and forearm: solid rods along x
        r, length = _RADIUS[i], abs(A[i])
        along, across = m * r * r / 2, m * (3 * r * r + length * length) / 12
        return np.diag([along, across, across])
    return np.eye(3) * (0.4 * m * _BALL_RADIUS ** 2)


def _previous_origin(i: int) -> np.ndarray:
    """Frame i-1's origin written in frame i (at q_i = 0): where joint i's hinge sits."""
    ca, sa = math.cos(ALPHA[i]), math.sin(ALPHA[i])
    return np.array([-A[i], -sa * D[i], -ca * D[i]])


def _previous_z(i: int) -> np.ndarray:
    """Frame i-1's z axis (joint i) written in frame i."""
    return np.array([0.0, math.sin(ALPHA[i]), math.cos(ALPHA[i])])


def _capsule(i: int) -> str:
    """The collision capsule of link i, from joint i's axis to frame i's origin."""
    start, end = _previous_origin(i), np.zeros(3)
    if i == 5:  # stop short of the flange face, where the compliant wrist is attached
        end = np.array([0.0, 0.0, -_FLANGE_CLEARANCE])
    if i == 0:  # base and shoulder turn on the mount: no collisions
        flags = 'contype="0" conaffinity="0"'
    else:
        flags = 'contype="1" conaffinity="2"'
    return (f'<geom name="ur5e_link{i + 1}_geom" type="capsule" size="{_RADIUS[i]}" '
            f'fromto="{_fmt(start)} {_fmt(end)}" {flags} rgba="0.55 0.62 0.68 1"/>')


def arm_mjcf(base_pos=(0.0, 0.0, 0.0), base_quat=(1.0, 0.0, 0.0, 0.0), flange_children: str = "",
             actuators: bool = True) -> tuple[str, str]:
    """MJCF text for the arm: (bodies for ``<worldbody>``, motors for ``<actuator>``).

    ``base_pos``/``base_quat`` (m, w x y z) place DH frame 0 in the world (z must point up, against
    gravity, for the arm as UR mounts it). ``flange_children`` is inserted in the ``flange`` body
    (the backend attaches the compliant wrist and the tool there). One torque motor per joint,
    ``ur5e_motor1`` ... ``ur5e_motor6``, unlimited (the servo computes the torques).
    """
    close: list[str] = []
    lines = [f'<body name="ur5e_base" pos="{_fmt(base_pos)}" quat="{_fmt(base_quat)}">',
             '<geom name="ur5e_base_geom" type="cylinder" size="0.075 0.045" pos="0 0 0.045" '
             'contype="0" conaffinity="0" rgba="0.3 0.3 0.32 1"/>']
    for i in range(6):
        com = np.array(COM[i])
        inertia = _link_inertia(i)
        full = (inertia[0, 0], inertia[1, 1], inertia[2, 2], inertia[0, 1], inertia[0, 2], inertia[1, 2])
        lines += [f'<body name="{BODY_NAMES[i]}" pos="{_fmt((A[i], 0.0, D[i]))}" quat="{_fmt(_quat_rx(ALPHA[i]))}">',
                  f'<joint name="{JOINT_NAMES[i]}" type="hinge" pos="{_fmt(_previous_origin(i))}" '
                  f'axis="{_fmt(_previous_z(i))}" limited="false" armature="{ARMATURE[i]}" damping="0"/>',
                  f'<inertial pos="{_fmt(com)}" mass="{MASS[i]}" fullinertia="{_fmt(full)}"/>',
                  _capsule(i)]
        close.append("</body>")
    lines.append(flange_children)
    lines += close
    lines.append("</body>")
    bodies = "\n".join(line for line in lines if line)
    motors = ""
    if actuators:
        motors = "\n".join(f'<motor name="ur5e_motor{i + 1}" joint="{JOINT_NAMES[i]}" gear="1" ctrllimited="false"/>'
                           for i in range(6))
    return bodies, motors
