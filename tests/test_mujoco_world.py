# test_mujoco_world.py - the MuJoCo spatial world driven directly through the backend protocol
"""Small hand-written loops against :class:`MujocoBackend` (no compiler, no executor): the
ideal robot's h(s) loops, the compliant wrist and its centre, the contact stiffness, the three
built-in worlds, MJCF user worlds and determinism."""

import math
import subprocess
import sys

import mujoco
import numpy as np
import pytest

from ctl_lang.backends import BackendError, BackendOptions, load_backend
from ctl_lang.backends.base import BackendFault, State6, Twist6
from ctl_lang.backends.mujoco_world import MujocoBackend, PointDriver, load_driver
from ctl_lang.compiler.plan import RobotPlan, WorldPlan

# the compliances of DESIGN.md §8's program
SPATIAL = {"x": 0.32, "y": 0.32, "z": 0.32, "ax": 2e-5, "ay": 2e-5, "az": 1e-4}
NAMES = ("x", "y", "z", "ax", "ay", "az")


def make(world="wall3d", params=None, seed=0, extra=None, **robot) -> MujocoBackend:
    robot.setdefault("compliance", dict(SPATIAL))
    backend = MujocoBackend()
    plan = WorldPlan(name=world, params=params or {}, space="spatial")
    backend.reset(BackendOptions(RobotPlan(**robot), plan, seed=seed, extra=extra or {}))
    return backend


def run(backend, twist=Twist6(), ticks=1) -> list[State6]:
    out = []
    for _ in range(ticks):
        backend.command(twist)
        backend.step()
        out.append(backend.read())
    return out


def press(backend, fz=5.0, ticks=300, vx=0.0, record=None):
    """An I force law along z (paper §3: kb = wp/2, normalised by the compliance)."""
    gain = 0.32 * 0.5 * 11.0
    for _ in range(ticks):
        st = backend.read()
        backend.command(Twist6(vx, 0.0, gain * (fz - st.wrench.fz)))
        backend.step()
        if record is not None:
            record.append(backend.read())
    return backend.read()


def rot(ax, ay, az) -> np.ndarray:
    """R = Rz(az)·Ry(ay)·Rx(ax) (Pose6's angles)."""
    cx, sx, cy, sy, cz, sz = math.cos(ax), math.sin(ax), math.cos(ay), math.sin(ay), math.cos(az), math.sin(az)
    Rx = np.array([[1, 0, 0], [0, cx, -sx], [0, sx, cx]])
    Ry = np.array([[cy, 0, sy], [0, 1, 0], [-sy, 0, cy]])
    Rz = np.array([[cz, -sz, 0], [sz, cz, 0], [0, 0, 1]])
    return Rz @ Ry @ Rx


def rotvec(R) -> np.ndarray:
    angle = math.acos(max(-1.0, min(1.0, (np.trace(R) - 1) / 2)))
    v = np.array([R[2, 1] - R[1, 2], R[0, 2] - R[2, 0], R[1, 0] - R[0, 1]])
    return 0.5 * v if angle < 1e-9 else v * angle / (2 * math.sin(angle))


def step_figures(omega=11.0, zeta=0.75):
    """Overshoot and 10-90 % rise time of h(s) (closed form on a fine grid)."""
    wd = omega * math.sqrt(1 - zeta ** 2)
    t = np.linspace(0, 2, 200001)
    y = 1 - np.exp(-zeta * omega * t) * (np.cos(wd * t) + zeta * omega / wd * np.sin(wd * t))
    return y.max() - 1, crossing(t, y, 0.9) - crossing(t, y, 0.1)


def crossing(t, y, level) -> float:
    i = int(np.argmax(np.asarray(y) >= level))
    return t[i - 1] + (level - y[i - 1]) * (t[i] - t[i - 1]) / (y[i] - y[i - 1])


# ---- protocol --------------------------------------------------------------------------------

def test_entry_point_and_start_state():
    backend = load_backend("mujoco")
    backend.reset(BackendOptions(RobotPlan(compliance=dict(SPATIAL), rate=100.0), WorldPlan(name="wall3d")))
    assert backend.space == "spatial" and backend.period == pytest.approx(0.01)
    st = backend.read()
    assert isinstance(st, State6) and st.joints == () and st.t == 0
    assert max(abs(v) for v in st.pose) < 1e-9 and st.rotation == pytest.approx((1, 0, 0, 0, 1, 0, 0, 0, 1))
    assert st.flange.z == pytest.approx(-100.0)  # the flange 100 mm behind the tip
    st = run(backend, ticks=50)[-1]  # a resting free tool reads nothing (its weight compensated)
    assert max(abs(v) for v in st.wrench[:3]) < 1e-3 and max(abs(v) for v in st.wrench[3:]) < 1e-3
    with pytest.raises(BackendError, match="non-finite"):
        backend.command(Twist6(0, float("nan"), 0, 0, 0, 0))
    backend.close()
    backend.close()


def test_load_driver_by_arm():
    assert load_driver(RobotPlan(arm="point")).name == "point"
    assert load_driver(RobotPlan(arm="ur5e", compliance=dict(SPATIAL))).name == "ur5e"
    with pytest.raises(BackendError, match="unknown arm"):
        load_driver(RobotPlan(arm="scara"))


class CountingDriver(PointDriver):
    """Test-only: the hook's generic path (control before every step) and its supervision."""

    per_step = True

    def __init__(self, robot, fault_after=None):
        super().__init__(robot)
        self.controls = 0
        self.periods = 0
        self.fault_after = fault_after

    def control(self, model, data):
        self.controls += 1
        super().control(model, data)

    def check(self, model, data):
        self.periods += 1
        if self.fault_after is not None and self.periods >= self.fault_after:
            return ("joint limit", "joint 3 reached its limit")
        return None


def test_driver_hook_generic_path_and_supervision(monkeypatch):
    import ctl_lang.backends.mujoco_world as world
    reference = make(params={"gap": 3.0})
    drivers = []
    monkeypatch.setattr(world, "load_driver", lambda robot: drivers.append(CountingDriver(robot)) or drivers[-1])
    backend = make(params={"gap": 3.0})
    a, b = press(reference, 5.0, 50), press(backend, 5.0, 50)
    assert a == b  # control at every step or once per period: the same physics
    assert drivers[0].controls == 1 + 50 * backend.substeps  # start() + before every step
    monkeypatch.setattr(world, "load_driver", lambda robot: CountingDriver(robot, fault_after=3))
    backend = make()
    run(backend, ticks=2)
    with pytest.raises(BackendFault) as fault:
        run(backend)
    assert fault.value.kind == "joint limit" and "joint 3" in fault.value.message
    assert backend.read().t == pytest.approx(3 * backend.period)  # the reading of the faulted period


def test_resolution_quantises_the_measured_position_only():
    backend = make(params={"gap": 200.0}, resolution=0.1)
    st = run(backend, Twist6(vx=3.33, vy=-1.27), 20)[-1]
    for value in st.pose[:3]:
        assert value == pytest.approx(round(value / 0.1) * 0.1, abs=1e-9)
    assert abs(backend.tool_pose()[0][0] - st.pose.x) <= 0.05 + 1e-9


def test_bad_robots_and_worlds_are_backend_errors():
    with pytest.raises(BackendError, match="compliance > 0 in `z`"):
        make(compliance={**SPATIAL, "z": 0.0})
    with pytest.raises(BackendError, match="no world `moon`"):
        make("moon")
    with pytest.raises(BackendError, match="option must be a number"):
        make(extra={"substep_rate": "fast"})


# ---- the ideal robot: h(s) on the flange --------------------------------------------------------

def test_flange_translation_follows_h_of_s():
    backend = make(params={"gap": 200.0}, rate=500.0)
    T = backend.period
    states = run(backend, Twist6(vx=10.0 / T), 1) + run(backend, Twist6(), 600)
    t = np.array([s.t for s in states]) - T  # the setpoint stepped at the first period's start
    x = np.array([s.flange.x for s in states]) / 10.0
    overshoot, rise = step_figures()
    assert x.max() - 1 == pytest.approx(overshoot, rel=0.02)
    assert crossing(t, x, 0.9) - crossing(t, x, 0.1) == pytest.approx(rise, rel=0.02)
    assert states[-1].pose.x == pytest.approx(10.0, abs=1e-3)  # the tool came along
    assert abs(states[-1].flange.y) < 1e-9 and abs(states[-1].flange.z + 100.0) < 1e-6


@pytest.mark.parametrize("axis", [(0.0, 0.0, 1.0), (1 / math.sqrt(2), 1 / math.sqrt(2), 0.0)])
def test_flange_rotation_follows_h_of_s(axis):
    backend = make(params={"gap": 200.0}, rate=500.0)
    T, angle = backend.period, 0.1
    w = [a * angle / T for a in axis]
    states = run(backend, Twist6(0, 0, 0, *w), 1) + run(backend, Twist6(), 600)
    t = np.array([s.t for s in states]) - T
    vecs = [rotvec(rot(s.flange.ax, s.flange.ay, s.flange.az)) for s in states]
    phi = np.array([v @ np.array(axis) for v in vecs]) / angle
    off_axis = max(np.linalg.norm(v - (v @ np.array(axis)) * np.array(axis)) for v in vecs)
    overshoot, rise = step_figures()
    assert phi.max() - 1 == pytest.approx(overshoot, rel=0.02)
    assert crossing(t, phi, 0.9) - crossing(t, phi, 0.1) == pytest.approx(rise, rel=0.02)
    assert off_axis < 1e-6 * angle
    # the tip turned about itself: it stays at the origin (up to the tool's inertial lag)
    assert max(abs(v) for v in states[-1].pose[:3]) < 1e-3


def test_angles_turn_past_half_a_turn_continuously():
    backend = make(params={"gap": 200.0})
    states = run(backend, Twist6(wz=1.0), 250)  # 5 s at 1 rad/s about z
    az = np.array([s.pose.az for s in states])
    assert np.all(np.diff(az) > 0) and az[-1] > math.pi + 1.0
    assert states[-1].commanded.az == pytest.approx(5.0, abs=1e-9)  # the setpoint: exactly T·w per tick
    # h(s) lags a ramp by 2ζ/wp; the setpoint, stepped at each period's start, leads it by T/2
    assert states[-1].pose.az == pytest.approx(5.0 - 2 * 0.75 / 11.0 + backend.period / 2, abs=1e-3)


# ---- the compliant wrist and its sensor ----------------------------------------------------------

def push_tool(backend, wrench):
    """Test-only: a constant external wrench (N, N*mm, world axes) on the tool at its tip."""
    model, data = backend.model, backend.data
    tool = model.body("tool").id
    data.qfrc_applied[:] = 0.0
    mujoco.mj_applyFT(model, data, np.array(wrench[:3], float), np.array(wrench[3:], float) * 1e-3,
                      data.xpos[tool].copy(), tool, data.qfrc_applied)


def deflection(backend) -> np.ndarray:
    """The tip's deflection from the undeflected wrist: mm and rad, world axes."""
    data = backend.data
    R_WF = data.xmat[backend.model.body("flange").id].reshape(3, 3)
    tip, R_WE = backend.tool_pose()
    undeflected = data.xpos[backend.model.body("flange").id] / 1e-3 + R_WF @ np.array([0, 0, 100.0])
    return np.concatenate([tip - undeflected, rotvec(R_WF.T @ R_WE)])


def compliance_at_tip(c, centre) -> np.ndarray:
    """C_tip = Aᵀ·diag(c)·A with w_C = A·w_tip: F_C = F, M_C = M_tip - p_EC × F (p_EC the centre)."""
    cx = np.array([[0, -centre[2], centre[1]], [centre[2], 0, -centre[0]], [-centre[1], centre[0], 0]])
    A = np.block([[np.eye(3), np.zeros((3, 3))], [-cx, np.eye(3)]])
    return A.T @ np.diag(c) @ A


@pytest.mark.parametrize("centre", [None, (0.0, 0.0, -60.0), (40.0, 0.0, -60.0)])
def test_wrist_deflects_by_the_compliance_matrix(centre):
    backend = make(params={"gap": 200.0}, compliance_centre=centre)
    c = [SPATIAL[n] for n in NAMES]
    C_tip = compliance_at_tip(c, centre or (0.0, 0.0, 0.0))
    for wrench in ((0.0, 5.0, 0.0, 0.0, 0.0, 0.0), (2.0, -1.0, 3.0, 20.0, -10.0, 30.0)):
        for _ in range(40):
            push_tool(backend, wrench)
            st = run(backend)[-1]
        expected = C_tip @ np.array(wrench)
        got = deflection(backend)
        assert np.abs(got[:3] - expected[:3]).max() <= 0.01 * np.abs(expected[:3]).max()
        assert np.abs(got[3:] - expected[3:]).max() <= 0.01 * np.abs(expected[3:]).max() + 1e-9
        # the sensor reads the wrench the tool exerts on what pushes it: minus the push
        assert np.array(st.wrench) == pytest.approx(-np.array(wrench), abs=0.01 * max(map(abs, wrench)))


def test_centre_behind_the_tip_couples_y_force_to_x_rotation():
    """With the centre 60 mm behind the tip a pure y force at the tip turns the tool about x."""
    backend = make(params={"gap": 200.0}, compliance_centre=(0.0, 0.0, -60.0))
    for _ in range(40):
        push_tool(backend, (0.0, 5.0, 0.0, 0.0, 0.0, 0.0))
        run(backend)
    d = deflection(backend)
    # A = [[I, 0], [-[c]x, I]] with c = (0, 0, -60): M_C = (-60·Fy, 0, 0) N*mm
    assert d[3] == pytest.approx(-60.0 * 5.0 * SPATIAL["ax"], rel=0.01)  # -6 mrad about x
    assert d[1] == pytest.approx(5.0 * (SPATIAL["y"] + 60.0 ** 2 * SPATIAL["ax"]), rel=0.01)  # 1.96 mm
    assert abs(d[0]) < 1e-4 and abs(d[4]) < 1e-6 and abs(d[5]) < 1e-6


# ---- contact ---------------------------------------------------------------------------------

def test_push_contact_is_far_stiffer_than_the_wrist():
    backend = make(params={"gap": 1.0})
    k_wrist = backend.stiffness[2]
    run(backend, Twist6(vz=1.0 / backend.period), 1)  # the setpoint to the touching point
    run(backend, ticks=100)
    forces, pushes, depths = [], [], []
    for _ in range(3):  # the flange 1, 2, 3 mm beyond touching
        st = run(backend, Twist6(vz=1.0 / backend.period), 1)[-1]
        st = run(backend, ticks=150)[-1]
        forces.append(st.wrench.fz)
        pushes.append(st.flange.z + 100.0 - 1.0)
        depths.append(backend.tool_pose()[0][2] - 1.0)  # how far the stylus sank into the table
    k_series = np.polyfit(pushes, forces, 1)[0]
    k_contact = np.polyfit(depths, forces, 1)[0]
    assert k_contact > 50 * k_wrist  # 238 N/mm against 3.125 N/mm (docs/mujoco.md)
    assert k_series == pytest.approx(k_wrist * k_contact / (k_wrist + k_contact), rel=0.002)
    assert k_series == pytest.approx(k_wrist, rel=0.02)  # the wrist's compliance dominates


def test_press_on_wall3d_reaches_the_setpoint_and_reads_positive():
    backend = make(params={"gap": 10.0})
    record = []
    st = press(backend, 5.0, 300, record=record)
    assert st.wrench.fz == pytest.approx(5.0, abs=0.01)  # pressing +z reads +fz
    assert st.pose.z == pytest.approx(10.0, abs=0.05)
    approach = [s.twist.vz for s in record[:50]]
    assert max(approach) == pytest.approx(0.32 * 5.5 * 5.0, rel=0.05)  # K_vx·F_d, free space
    assert max(s.wrench.fz for s in record) < 1.25 * 5.0


def test_moving_table_carries_the_contact_away():
    backend = make(params={"gap": 2.0, "velocity": 2.0})
    record = []
    press(backend, 5.0, 400, record=record)
    assert backend.table_offset() == pytest.approx(2.0 * 400 * backend.period)
    late = record[-100:]
    assert np.mean([s.twist.vz for s in late]) == pytest.approx(2.0, rel=0.02)  # follows the table
    # an I law following a ramp lags by v/K: 5 N - 2 mm/s / (1.76 mm/s/N)
    assert np.mean([s.wrench.fz for s in late]) == pytest.approx(5.0 - 2.0 / (0.32 * 5.5), abs=0.05)


def test_friction_drags_against_sliding():
    backend = make(params={"gap": 0.0, "friction": 0.3})
    press(backend, 5.0, 100)
    st = press(backend, 5.0, 200, vx=10.0)
    assert st.twist.vx == pytest.approx(10.0, rel=0.02)
    assert st.wrench.fx == pytest.approx(0.3 * st.wrench.fz, rel=0.05)  # Coulomb, pushing along +x


# ---- contour3d -------------------------------------------------------------------------------

def follow(backend, speed, ticks, fy=10.0, fz=5.0, record=None, friction=0.0):
    """Follow the edge: the normal from the measured xy force, an I force law along it and z.

    With friction the tool also drags the edge along its travel, turning the measured force by
    atan(friction) towards the tangent; the normal is turned back by that much."""
    gain = 0.32 * 0.5 * 11.0
    n = np.array([0.0, 1.0])
    for _ in range(ticks):
        st = backend.read()
        f = np.array(st.wrench[:2])
        if np.linalg.norm(f) > 1.0:
            a = math.atan2(f[1], f[0]) + math.atan(friction)
            n = np.array([math.cos(a), math.sin(a)])
        t = np.array([n[1], -n[0]])
        v = speed * t * (np.linalg.norm(f) > 1.0) + gain * (fy - f @ n) * n
        backend.command(Twist6(v[0], v[1], gain * (fz - st.wrench.fz)))
        backend.step()
        if record is not None:
            record.append(backend.read())


def test_contour3d_follows_the_edge_and_presses_the_table():
    backend = make("contour3d", rate=100.0)
    # nothing acts at the start: the concave arc's limit waits until the stylus is over its arc
    assert backend.data.nefc == 0 and not backend.model.tendon_limited.any()
    record = []
    follow(backend, 10.0, 2500, record=record)  # 25 s: the first straight and onto the convex arc
    straight = [s for s in record if 50.0 < s.pose.x < 190.0]
    assert len(straight) > 1000
    fxy = [math.hypot(s.wrench.fx, s.wrench.fy) for s in straight]
    assert np.mean(fxy) == pytest.approx(10.0, abs=0.3) and np.std(fxy) < 0.1
    assert np.mean([s.wrench.fz for s in straight]) == pytest.approx(5.0, abs=0.3)
    assert np.mean([s.twist.vx for s in straight]) == pytest.approx(10.0, rel=0.02)
    arc = [s for s in record if s.pose.x > 205.0]
    assert arc and min(math.hypot(s.wrench.fx, s.wrench.fy) for s in arc) > 5.0
    outline = backend.describe()["outline"][0]
    assert outline[0] == [0.0, 7.5, 0.0] and len(outline) > 500
    geometry = backend.geometry()  # what the plot draws: the edge from above, the table from the side
    assert geometry["top"][0][0] == [0.0, 7.5] and geometry["side"][0][0][1] == 7.5


@pytest.mark.parametrize("friction", [0.0, 0.2])
def test_contour3d_concave_arc_is_smooth(friction):
    """The concave arc (a tendon limit, exact, frictionless) at 20 mm/s: no lost touch, no ripple
    in force or speed; with friction too (the hand loop then tilts its normal by atan(friction),
    which on this frictionless arc is a wrong guess: the force level differs, not its smoothness)."""
    from ctl_lang.backends.worlds import contour
    edge = contour(gap=5.0)
    concave = next(p for p in edge.pieces if p.kind == "arc" and p.sweep < 0)
    backend = make("contour3d", params={"friction": friction}, rate=100.0)
    record = []
    follow(backend, 20.0, 3600, record=record, friction=friction)  # 36 s: past the concave arc
    on_arc = [s for s in record if concave.s0 + 20.0 < edge.nearest((s.pose.x, s.pose.y))[0]
              < concave.s0 + concave.length - 5.0]
    assert len(on_arc) > 800
    fxy = np.array([math.hypot(s.wrench.fx, s.wrench.fy) for s in on_arc])
    speed = np.array([math.hypot(s.twist.vx, s.twist.vy) for s in on_arc])
    assert fxy.min() > 9.5  # in touch all along
    # smooth: tick to tick the force moves by < 0.01 N and the speed by < 0.05 mm/s (on boxes
    # tangent to the arc every half degree the speed jumped by up to 28 mm/s with friction)
    assert np.abs(np.diff(fxy)).max() < 0.01 and np.abs(np.diff(speed)).max() < 0.05
    if friction == 0:
        assert np.ptp(fxy) < 0.1 and speed.mean() == pytest.approx(19.2, abs=0.3)  # the I law's lag


# ---- insertion3d -----------------------------------------------------------------------------

def insert(backend, speed=10.0, ticks=700):
    """Push along the peg axis; comply in x, y (force 0) and ax, ay (moment 0), tool axes."""
    kf, km = 0.32 * 5.5, 2e-5 * 5.5
    for _ in range(ticks):
        st = backend.read()
        R = np.array(st.rotation).reshape(3, 3)
        f = R.T @ np.array(st.wrench[:3])
        m = R.T @ np.array(st.wrench[3:])
        v = R @ np.array([-kf * f[0], -kf * f[1], speed if f[2] < 20.0 else 0.0])
        w = R @ np.array([-km * m[0], -km * m[1], 0.0])
        backend.command(Twist6(*v, *w))
        backend.step()
        if backend.insertion_depth() > backend.scene.hole_depth - 0.5:
            break
    return backend.insertion_depth()


@pytest.mark.parametrize("tilt, offset", [((3.0, 0.0), (1.0, 0.0)), ((0.0, -3.0), (0.0, 1.0)),
                                          ((2.0, 2.0), (-0.7, 0.7)), ((-3.0, 3.0), (1.0, -1.0))])
def test_insertion3d_builds_tilted_and_offset_and_a_hand_loop_inserts(tilt, offset):
    params = {"tilt": tuple(math.radians(a) for a in tilt), "offset": offset}
    backend = make("insertion3d", params=params, rate=100.0)
    assert backend.data.ncon == 0  # the peg starts clear of the plate
    assert backend.insertion_depth() < -5.0  # its tip above the mouth by the gap and the tilt
    assert insert(backend) > 39.5  # full depth, 40 mm


def test_insertion3d_clearance_holds_the_peg():
    """Pressed sideways in the hole, the peg moves by the clearance only."""
    backend = make("insertion3d", params={"clearance": 0.1}, rate=100.0)
    assert insert(backend, ticks=600) > 39.5
    x0 = backend.tool_pose()[0][0]
    for _ in range(100):
        backend.command(Twist6(vx=5.0))
        backend.step()
    assert 0.0 < backend.tool_pose()[0][0] - x0 < 0.1 + 0.05


# ---- user worlds -----------------------------------------------------------------------------

BENCH = """<mujoco>
  <worldbody>
    <geom name="block" type="box" pos="0 0 0.0225" size="0.05 0.05 0.0175" euler="0 0 30"/>
  </worldbody>
</mujoco>
"""


def test_user_mjcf_world(tmp_path):
    (tmp_path / "bench.xml").write_text(BENCH)
    backend = MujocoBackend()
    backend.reset(BackendOptions(RobotPlan(compliance=dict(SPATIAL)), WorldPlan(path="bench.xml", space="spatial"),
                                 base_dir=str(tmp_path)))
    st = press(backend, 5.0, 300)
    assert st.wrench.fz == pytest.approx(5.0, abs=0.02)
    assert st.pose.z == pytest.approx(2.5, abs=0.05)  # the block's face 5 mm below the stylus centre
    # the file keeps MJCF's own angle unit (degrees unless it says otherwise)
    block = backend.data.geom_xmat[backend.model.geom("block").id]
    assert block[3] == pytest.approx(math.sin(math.radians(30)))


def test_bad_user_worlds_give_clear_errors(tmp_path):
    def reset(path):
        MujocoBackend().reset(BackendOptions(RobotPlan(compliance=dict(SPATIAL)),
                                             WorldPlan(path=path, space="spatial"), base_dir=str(tmp_path)))

    with pytest.raises(BackendError, match="no such world file"):
        reset("missing.xml")
    (tmp_path / "folder.xml").mkdir()
    with pytest.raises(BackendError, match="not a regular file"):
        reset("folder.xml")
    (tmp_path / "broken.xml").write_text("<mujoco>\n  <worldbody>\n    <geom type='box'\n</mujoco>\n")
    with pytest.raises(BackendError, match=r"broken\.xml:4:\d+: not valid XML"):
        reset("broken.xml")
    (tmp_path / "other.xml").write_text("<robot/>")
    with pytest.raises(BackendError, match="root element is <robot>"):
        reset("other.xml")
    (tmp_path / "wrong.xml").write_text("<mujoco><worldbody><geom type='box' size='1 1 1' colour='red'/>"
                                       "</worldbody></mujoco>")
    with pytest.raises(BackendError, match="wrong.xml: MuJoCo cannot build the world"):
        reset("wrong.xml")


def test_unknown_world_parameter_is_an_error():
    with pytest.raises(BackendError, match="no parameter `depth`"):
        make("wall3d", params={"depth": 3.0})


# ---- determinism -----------------------------------------------------------------------------

def test_same_seed_same_readings():
    def readings(seed):
        backend = make(params={"gap": 2.0}, seed=seed, noise=0.05)
        record = []
        press(backend, 5.0, 60, record=record)
        return [s.wrench for s in record] + [s.pose for s in record]

    assert readings(3) == readings(3)
    assert readings(3) != readings(4)


def test_scenes_module_does_not_import_mujoco():
    code = ("import sys; import ctl_lang.backends.mujoco_scenes as s; s.contour3d({}); s.insertion3d({}); "
            "print('mujoco' in sys.modules, 'numpy' in sys.modules)")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.split() == ["False", "False"]


def test_insertion3d_peg_beside_the_hole_lands_on_the_plate():
    """Offset a whole width, the peg stops on the plate: the hole is only where it is."""
    backend = make("insertion3d", params={"offset": (35.0, 0.0)}, rate=100.0)
    assert abs(insert(backend, ticks=300)) < 0.05  # it stays at the mouth's level
    assert backend.read().wrench.fz > 15.0


def test_physics_blowing_up_is_a_safe_stop_and_writes_no_log(tmp_path, monkeypatch):
    """MuJoCo resets a state whose values blow up (and by default appends a warning to
    MUJOCO_LOG.TXT in the current folder); the backend raises BackendFault instead, so the run
    stops with the cause named, and no log file appears."""
    monkeypatch.chdir(tmp_path)
    backend = make()
    run(backend, ticks=2)
    backend.data.qvel[:] = 1e12  # beyond MuJoCo's limit for a sane velocity
    with pytest.raises(BackendFault) as fault:
        backend.step()
    assert fault.value.kind == "simulation unstable"
    assert "unstable" in fault.value.message and "degree of freedom" in fault.value.message
    assert not (tmp_path / "MUJOCO_LOG.TXT").exists()
