"""The UR5e arm (issue 10): its model, joint servos, Fig. 8 resolution, supervision, and the arm
in the MuJoCo world under the executor. Short simulated times: each case runs well under a
second of physics."""

from __future__ import annotations

import math

import mujoco
import numpy as np
import pytest

from ctl_lang.backends import ur5e, ur5e_model
from ctl_lang.backends.ur5e import ArmBench

PROGRAMS = __import__("pathlib").Path(__file__).resolve().parents[1] / "programs"

OMEGA, ZETA = 11.0, 0.75


def h_step(t: np.ndarray, omega: float = OMEGA, zeta: float = ZETA) -> np.ndarray:
    """The unit step response of h(s) = w²/(s² + 2ζws + w²), ζ < 1."""
    wd = omega * math.sqrt(1 - zeta * zeta)
    return 1 - np.exp(-zeta * omega * t) * (np.cos(wd * t) + zeta / math.sqrt(1 - zeta * zeta) * np.sin(wd * t))


def rise_10_90(t: np.ndarray, y: np.ndarray) -> float:
    return float(t[np.argmax(y >= 0.9)] - t[np.argmax(y >= 0.1)])


def joint_step(servo: str, joint: int, size: float = 0.1, seconds: float = 1.5):
    """Step one joint's setpoint on the bench; the joints' motion relative to the step, per step."""
    bench = ArmBench(servo=servo)
    m, d, driver = bench.model, bench.data, bench.driver
    q0 = np.array(driver.joints(d))
    driver.q_d[joint] += size
    rows = []
    for _ in range(int(seconds / m.opt.timestep)):
        driver.control(m, d)
        mujoco.mj_step(m, d)
        rows.append(np.array(driver.joints(d)) - q0)
    t = np.arange(1, len(rows) + 1) * m.opt.timestep
    return t, np.array(rows) / size


# ---- the model ------------------------------------------------------------------------------------

def test_mujoco_flange_pose_is_the_dh_forward_kinematics():
    bodies, motors = ur5e_model.arm_mjcf()
    model = mujoco.MjModel.from_xml_string(
        f"<mujoco><worldbody>{bodies}</worldbody><actuator>{motors}</actuator></mujoco>")
    data = mujoco.MjData(model)
    flange = model.body("flange").id
    rng = np.random.default_rng(7)
    for _ in range(25):
        q = rng.uniform(-2 * math.pi, 2 * math.pi, 6)
        data.qpos[:] = q
        mujoco.mj_kinematics(model, data)
        T = ur5e_model.forward_kinematics(q)
        assert np.abs(data.xpos[flange] - T[:3, 3]).max() < 1e-6
        assert np.abs(data.xmat[flange].reshape(3, 3) - T[:3, :3]).max() < 1e-6
    assert model.nu == 6 and model.nv == 6
    # the published masses, link by link
    masses = [model.body_mass[model.body(name).id] for name in ur5e_model.BODY_NAMES]
    assert masses == pytest.approx(ur5e_model.MASS)


def test_stretched_arm_reaches_the_published_figure():
    # arm out straight (q2 = q3 = 0): the flange lies a2 + a3 + wrist beyond the shoulder, about
    # the published 850 mm reach
    T = ur5e_model.forward_kinematics([0, 0, 0, 0, 0, 0])
    shoulder = np.array([0.0, 0.0, ur5e_model.D[0]])
    assert 0.80 < np.linalg.norm(T[:3, 3] - shoulder) < 0.95


def test_start_ik_puts_the_flange_where_asked_elbow_up():
    bench = ArmBench(flange_pos=(-0.5, 0.1, 0.2))
    p, R = bench.flange()
    assert np.abs(p - (-0.5, 0.1, 0.2)).max() < 1e-6
    assert np.abs(R - np.diag([1.0, -1.0, -1.0])).max() < 1e-6
    assert ur5e._elbow_up(bench.driver.q_d)
    assert min(ur5e.singularity_factors(bench.driver.q_d).values()) > 0.3


def test_servo_gains_put_the_sampled_loop_on_h_of_s_poles():
    dt = 0.001
    kp, kd = ur5e.servo_gains(OMEGA, ZETA, dt)
    # the semi-implicit Euler loop's matrix, its eigenvalues against exp(s·dt)
    A = np.array([[1 - dt * dt * kp, dt * (1 - dt * kd)], [-dt * kp, 1 - dt * kd]])
    s = complex(-ZETA * OMEGA, OMEGA * math.sqrt(1 - ZETA ** 2))
    assert sorted(np.linalg.eigvals(A), key=lambda z: z.imag) == pytest.approx(
        sorted([np.exp(s * dt), np.exp(s.conjugate() * dt)], key=lambda z: z.imag), abs=1e-12)
    assert ur5e.servo_gains(OMEGA, ZETA, 0.0) == (OMEGA ** 2, 2 * ZETA * OMEGA)
    assert kp == pytest.approx(OMEGA ** 2, rel=0.01) and kd == pytest.approx(2 * ZETA * OMEGA, rel=0.01)


def test_singularity_factors_are_the_jacobian_determinant():
    rng = np.random.default_rng(3)
    for _ in range(5):
        q = rng.uniform(-3, 3, 6)
        J, _ = ur5e._dh_jacobian(q)
        f = ur5e.singularity_factors(q)
        a2, a3 = ur5e_model.A[1], ur5e_model.A[2]
        product = abs(a2 * a3) * f["elbow"] * f["wrist"] * f["shoulder"] * (abs(a2) + abs(a3))
        assert abs(np.linalg.det(J)) == pytest.approx(product, rel=1e-9)


# ---- joint servos -----------------------------------------------------------------------------------

@pytest.mark.parametrize("joint", [1, 2])
def test_computed_torque_joint_step_is_h_of_s(joint):
    t, y = joint_step("computed_torque", joint)
    reference = h_step(t)
    mine = y[:, joint]
    # the response is h(s)'s: overshoot and rise within 3 % of the analytic ones, and the whole
    # curve within 0.5 % of the step
    overshoot, overshoot_ref = mine.max() - 1, reference.max() - 1
    assert overshoot == pytest.approx(overshoot_ref, rel=0.03)
    assert rise_10_90(t, mine) == pytest.approx(rise_10_90(t, reference), rel=0.03)
    assert np.abs(mine - reference).max() < 0.005
    # decoupled: the other joints hardly move
    assert np.abs(np.delete(y, joint, axis=1)).max() < 0.003


def test_independent_servo_couples_the_joints():
    t, y = joint_step("independent", 1)
    others = np.abs(np.delete(y, 1, axis=1)).max(axis=0)
    # a shoulder step drags the elbow and wrist 1 along by a tenth of it or more
    assert others.max() > 0.1
    # ... yet at its own start pose the stepped joint keeps about h(s)'s bandwidth
    assert rise_10_90(t, y[:, 1]) == pytest.approx(rise_10_90(t, h_step(t)), rel=0.15)


def test_resting_arm_holds_its_pose_and_the_wrist_reads_only_the_tool():
    for servo in ("computed_torque", "independent"):
        bench = ArmBench(servo=servo)
        p0, _ = bench.flange()
        for _ in range(100):
            bench.step_period()
        p, _ = bench.flange()
        assert np.abs(p - p0).max() < 2e-6  # gravity (arm, wrist, tool) is compensated
        # the wrist holds up the tool's 0.3 kg, nothing else (flange axes: z points down)
        assert bench.wrench() == pytest.approx([0, 0, -0.3 * 9.81, 0, 0, 0], abs=1e-3)


# ---- Fig. 8: the resolution ---------------------------------------------------------------------------

def test_resolved_joint_motion_reproduces_the_commanded_flange_twist():
    bench = ArmBench()
    twist = np.array([0.03, -0.02, 0.015, 0.05, -0.08, 0.2])
    driver = bench.driver
    T = bench.period
    poses = []
    for _ in range(120):
        bench.step_period(twist)
        F = ur5e_model.forward_kinematics(driver.q_d)  # the base is at W's origin on the bench
        poses.append((F[:3, 3].copy(), F[:3, :3].copy()))
        assert driver.departure == 0.0
    # the setpoint the servos get moves at the asked twist, period by period
    errors = []
    for (p0, R0), (p1, R1) in zip(poses, poses[1:]):
        resolved = np.concatenate([(p1 - p0) / T, ur5e._log_so3(R1 @ R0.T) / T])
        errors.append(np.linalg.norm(resolved - twist) / np.linalg.norm(twist))
    assert max(errors) < 0.01
    # and the arm follows: over the last half second the flange moves at the asked twist
    start = bench.flange()
    for _ in range(50):
        bench.step_period(twist)
    end = bench.flange()
    moved = np.concatenate([(end[0] - start[0]) / 0.5, ur5e._log_so3(end[1] @ start[1].T) / 0.5])
    assert np.linalg.norm(moved - twist) / np.linalg.norm(twist) < 0.01


# ---- supervision ---------------------------------------------------------------------------------------

def first_fault(twist_of, seconds: float, **bench_args):
    """Run the bench with ``twist_of(R_WF)`` until ``check`` reports; the fault or None."""
    bench = ArmBench(**bench_args)
    for _ in range(int(seconds / bench.period)):
        _, R = bench.flange()
        bench.step_period(twist_of(R))
        fault = bench.driver.check(bench.model, bench.data)
        if fault:
            return fault
    return None


def test_turning_wrist_3_past_360_degrees_is_a_joint_limit():
    fault = first_fault(lambda R: np.r_[0, 0, 0, 2.5 * R[:, 2]], 3.0)
    assert fault[0] == "joint limit"
    assert "q6 (wrist 3)" in fault[1] and "±360°" in fault[1]


def test_too_fast_a_turn_is_a_joint_speed_limit():
    fault = first_fault(lambda R: np.r_[0, 0, 0, 4.0 * R[:, 2]], 0.1)
    assert fault[0] == "joint speed limit"
    assert "q6 (wrist 3)" in fault[1] and "180°/s" in fault[1]


def test_tilting_into_the_wrist_singularity_stops_the_arm():
    fault = first_fault(lambda R: np.r_[0, 0, 0, -0.3 * R[:, 0]], 8.0)
    assert fault[0] == "singularity"
    assert "wrist 2 (q5)" in fault[1]


def test_leaving_the_reach_stops_the_arm():
    fault = first_fault(lambda R: np.r_[-0.2, -0.1, 0, 0, 0, 0], 3.0)
    assert fault[0] == "reach"
    assert "850 mm" in fault[1]


def test_a_link_touching_the_world_stops_the_arm():
    # a block under the flange (its top 100 mm below the flange face); the flange goes down
    block = ('<geom name="block" type="box" size="0.1 0.1 0.05" pos="-0.45 -0.25 0.0" '
             'contype="2" conaffinity="1"/>')
    fault = first_fault(lambda R: np.r_[0.0, 0.0, -0.1, 0, 0, 0], 1.5, obstacles=block)
    assert fault[0] == "collision"
    assert "link 6" in fault[1] and "touches `block`" in fault[1]


def test_the_figures_are_sane_when_nothing_is_wrong():
    assert first_fault(lambda R: np.r_[0.02, 0.0, 0.0, 0, 0, 0.1], 0.5) is None


# ---- the coupling figure ----------------------------------------------------------------------------------

def test_force_step_coupling_is_smaller_with_computed_torque():
    ct = ur5e.force_step("computed_torque", ur5e.COUPLING_POSES[0], direction=0, duration=0.8)
    ind = ur5e.force_step("independent", ur5e.COUPLING_POSES[0], direction=0, duration=0.8)
    for result in (ct, ind):
        assert result["final"] == pytest.approx(ur5e.COUPLING_STEP, rel=0.05)
    assert ct["coupling"] < ind["coupling"]
    assert ct["coupling"] < 0.03


# ---- in the MuJoCo world, under the executor ------------------------------------------------------------

PRESS = """
world wall3d { gap = 5 mm }
robot {
    arm ARM
    compliance { x: 0.32 mm/N  y: 0.32 mm/N  z: 0.32 mm/N
                 ax: 0.00002 rad/(N*mm)  ay: 0.00002 rad/(N*mm)  az: 0.0001 rad/(N*mm) }
    rate 100 Hz
    limit force 60 N
}
frame tool { origin at tool  orientation fixed to tool }
move compliantly in tool {
    x:  velocity 0 mm/s
    y:  velocity 0 mm/s
    z:  force 10 N using PI
    ax: force 0 N*mm
    ay: force 0 N*mm
    az: velocity 0 rad/s
} until time > 1.5 s => done
"""


def run_press(arm: str):
    from ctl_lang import compile_program
    from ctl_lang.backends.mujoco_world import MujocoBackend
    from ctl_lang.runtime import execute
    plan = compile_program(PRESS.replace("ARM", arm), "press.ctl")
    backend = MujocoBackend()
    result = execute(plan, backend, watchdog=0)
    joints = backend.read().joints
    backend.close()
    return result, joints


def test_the_arm_presses_on_wall3d_like_the_ideal_robot():
    arm, arm_joints = run_press("ur5e")
    point, point_joints = run_press("point")
    assert arm.outcome == "done" and point.outcome == "done"
    assert len(arm_joints) == 6 and point_joints == ()
    fz_arm = np.asarray(arm.trace["fz"])
    fz_point = np.asarray(point.trace["fz"])
    assert abs(fz_arm[0]) < 0.05  # at rest, before contact, the sensor reads nothing
    assert fz_arm[-1] == pytest.approx(10.0, abs=0.2)  # at the setpoint
    # the same force history as on the ideal robot, within a few percent of the setpoint
    assert np.abs(fz_arm - fz_point).max() < 0.05 * 10.0


# ---- programs on the arm: supervision, the contour, the insertion ------------------------------------------

FAULT_PROGRAM = """
world wall3d { gap = 50 mm }
robot {
    arm ur5e
    compliance { x: 0.32 mm/N  y: 0.32 mm/N  z: 0.32 mm/N
                 ax: 0.00002 rad/(N*mm)  ay: 0.00002 rad/(N*mm)  az: 0.0001 rad/(N*mm) }
    rate 100 Hz
}
frame tool { origin at tool  orientation fixed to tool }
move compliantly in tool {
    x:  velocity VX mm/s
    y:  velocity 0 mm/s
    z:  velocity VZ mm/s
    ax: velocity WX rad/s
    ay: velocity 0 rad/s
    az: velocity WZ rad/s
} until time > 40 s => done
"""

# (what the program does, its twist, the fault's words); the base stands at +x, the table is +z
FAULTS = [
    ("turn too fast", dict(WZ=4.0), "q6 (wrist 3) at 229°/s, over its 180°/s"),
    ("turn past 360 degrees", dict(WZ=2.5), "q6 (wrist 3) at 36"),
    ("leave the reach", dict(VX=-150.0), "beyond the arm's 850 mm reach"),
    ("rise until the elbow is stretched", dict(VZ=-30.0), "singularity of the elbow (q3)"),
    ("tilt the forearm into the table", dict(WX=0.3), "touches `table`"),
]


def fault_program(**twist) -> str:
    values = {"VX": 0.0, "VZ": 0.0, "WX": 0.0, "WZ": 0.0, **twist}
    text = FAULT_PROGRAM
    for key, value in values.items():
        text = text.replace(key, f"{value:g}")
    return text


@pytest.mark.parametrize("what,twist,words", FAULTS, ids=[f[0] for f in FAULTS])
def test_each_supervision_fault_is_a_safe_stop_naming_the_joint(what, twist, words):
    from ctl_lang import compile_program
    from ctl_lang.backends.mujoco_world import MujocoBackend
    from ctl_lang.runtime import execute
    plan = compile_program(fault_program(**twist), "fault.ctl")
    result = execute(plan, MujocoBackend(), watchdog=0)
    assert result.outcome == "stopped"
    assert words in result.message
    assert len(result.trace) > 0 and "q6" in result.trace.columns  # the trace is kept, joints in it


def test_ctl_run_exits_3_on_an_arm_fault(tmp_path):
    import subprocess
    import sys
    program = tmp_path / "fast.ctl"
    program.write_text(fault_program(WZ=4.0))
    done = subprocess.run([sys.executable, "-m", "ctl_lang", "run", str(program)], capture_output=True,
                          text=True, timeout=300, cwd=tmp_path)
    assert done.returncode == 3, done.stdout + done.stderr
    assert "safe stop: joint q6 (wrist 3)" in done.stdout
    assert "Traceback" not in done.stderr
    header = (tmp_path / "fast.trace.csv").read_text().splitlines()[0].split(",")
    assert {"q1", "q2", "q3", "q4", "q5", "q6"} <= set(header)


def on_the_arm(text: str) -> str:
    lines = [("    arm ur5e" if line.strip().startswith("arm ") else line) for line in text.splitlines()]
    if not any(line.strip() == "arm ur5e" for line in lines):
        lines = [line + ("\n    arm ur5e" if line.startswith("robot {") else "") for line in lines]
    return "\n".join(lines) + "\n"


def test_contour3d_runs_on_the_arm_within_15_percent_of_the_prediction():
    # the prediction: eq. (25) with the position loop's lag (docs/laws.md), which the compiler
    # gives for every contour move
    from ctl_lang import compile_program
    from ctl_lang.backends.mujoco_world import MujocoBackend
    from ctl_lang.backends.worlds import build_world
    from ctl_lang.compiler.plan import WorldPlan
    from ctl_lang.runtime import execute
    text = on_the_arm((PROGRAMS / "contour3d.ctl").read_text())
    plan = compile_program(text, "contour3d.ctl")
    assert plan.robot.arm == "ur5e"
    result = execute(plan, MujocoBackend(), watchdog=0)
    assert result.outcome == "done", result.message
    tr = result.trace
    follow = tr["move"] == 1
    edge = build_world(WorldPlan(name="contour"))
    s = np.array([edge.arc_length(p) for p in zip(tr["x"][follow], tr["y"][follow])])
    joins = np.array([0.0] + [p.s0 for p in edge.pieces[1:]])
    away = np.min(np.abs(s[:, None] - joins[None, :]), axis=1) > 40.0
    kinds = np.array([edge.piece_at(v) for v in s])
    prediction = plan.sequence[1].directions["y"].predictions["arc_force_error_with_lag"]
    error = tr["sp_y"][follow] - tr["fy"][follow]
    assert np.mean(error[(kinds == "convex") & away]) == pytest.approx(prediction, rel=0.15)
    assert -np.mean(error[(kinds == "concave") & away]) == pytest.approx(prediction, rel=0.15)
    assert np.max(np.abs(tr["fz"][follow][(kinds == "straight") & away] - 5.0)) < 0.5


@pytest.mark.parametrize("tilt", [(3, 0), (-3, 0), (0, 3), (0, -3)], ids=str)
def test_insertion3d_inserts_on_the_arm(tilt):
    import re
    from ctl_lang import compile_program
    from ctl_lang.backends.mujoco_world import MujocoBackend
    from ctl_lang.runtime import execute
    text = re.sub(r"world insertion3d \{[^}]*\}",
                  f"world insertion3d {{ tilt = ({tilt[0]} deg, {tilt[1]} deg), offset = (0.5 mm, -0.5 mm) }}",
                  on_the_arm((PROGRAMS / "insertion3d.ctl").read_text()))
    plan = compile_program(text, "insertion3d.ctl")
    assert plan.robot.arm == "ur5e"
    result = execute(plan, MujocoBackend(), watchdog=0)
    assert result.outcome == "done", result.message
    assert result.moves[-1].final["z"] > 43.0


def test_the_resolutions_kinematic_twin_has_the_worlds_jacobian():
    # the resolution evaluates the flange Jacobian on a model of the arm alone; it must be the
    # Jacobian of the arm in the world's model, wrist and tool hanging from it
    bench = ArmBench()
    m, d, driver = bench.model, bench.data, bench.driver
    for _ in range(20):
        bench.step_period(np.array([0.02, 0.01, -0.01, 0.1, 0.0, -0.2]))
    mujoco.mj_forward(m, d)
    jacp, jacr = np.zeros((3, m.nv)), np.zeros((3, m.nv))
    mujoco.mj_jacBody(m, d, jacp, jacr, m.body("flange").id)
    world = np.vstack([jacp[:, driver._ds], jacr[:, driver._ds]])
    twin, p, R = driver._jacobian(np.array(driver.joints(d)))
    assert np.abs(twin - world).max() < 1e-12
    assert np.abs(p - d.xpos[m.body("flange").id]).max() < 1e-12


@pytest.mark.parametrize("servo", ["computed_torque", "independent"])
def test_a_contact_does_not_push_the_arm_back(servo):
    # the flange setpoint pushed 3.2 mm into a tool the world holds: the wrist (0.32 mm/N) must
    # read 10 N, the arm not giving way (the contact forces on its joints are fed forward)
    bench = ArmBench(servo=servo, held=True)
    tare = bench.wrench()
    _, R = bench.flange()
    for k in range(100):
        bench.step_period(np.r_[R[:, 1] * 0.032, 0, 0, 0] if k < 10 else None)
    p, _ = bench.flange()
    assert np.linalg.norm(p - bench.driver.p_d) < 1e-5
    assert (bench.wrench() - tare)[1] == pytest.approx(10.0, rel=0.04)


def test_rotation_vector_round_trip():
    rng = np.random.default_rng(11)
    for _ in range(200):
        w = rng.normal(size=3)
        w *= rng.uniform(0.0, 3.1) / np.linalg.norm(w)
        assert np.abs(ur5e._log_so3(ur5e._expm_so3(w)) - w).max() < 1e-9


def test_checking_and_compiling_an_arm_program_imports_no_physics(tmp_path):
    import subprocess
    import sys
    program = tmp_path / "arm.ctl"
    program.write_text(fault_program(WZ=0.5))
    code = ("import sys; from ctl_lang.cli import main\n"
            "for command in ('check', 'compile'):\n"
            "    assert main([command, sys.argv[1]]) == 0\n"
            "bad = [m for m in ('mujoco', 'ctl_lang.backends.ur5e', 'ctl_lang.backends.ur5e_model') if m in sys.modules]\n"
            "print('heavy:', bad)")
    done = subprocess.run([sys.executable, "-c", code, str(program)], capture_output=True, text=True, timeout=120)
    assert done.returncode == 0, done.stderr
    assert done.stdout.strip().splitlines()[-1] == "heavy: []"


def test_constraint_forces_from_before_the_first_step_are_not_fed_forward():
    # what a backend computed while building (here: a stale 500 N·m on every joint) is not a
    # contact the servo should answer: the arm moves exactly as without it
    for servo in ("computed_torque", "independent"):
        runs = []
        for stale in (0.0, 500.0):
            bench = ArmBench(servo=servo)
            bench.data.qfrc_constraint[bench.driver._ds] = stale
            bench.step_period()
            assert bench.driver.check(bench.model, bench.data) is None
            runs.append(bench.data.qvel[bench.driver._ds].copy())
        assert np.array_equal(runs[0], runs[1])
