# test_spatial.py - six directions without physics: compliance matrix, decoupling, 6-D tick loop
"""The spatial pipeline on the null backend (no MuJoCo): what the compiler computes for the
6x6 compliance, and what the 6-D tick loop sends and measures. The MuJoCo worlds are tested
in test_mujoco_world.py and test_spatial_runs.py."""

import json
import math
import subprocess
import sys

import numpy as np
import pytest

from ctl_lang import compile_program
from ctl_lang.backends.null import NullBackend
from ctl_lang.compiler.spatial import angles_xyz, couplings, rotation_xyz, task_compliance
from ctl_lang.runtime import execute

SIX = {"x": 0.32, "y": 0.25, "z": 0.4, "ax": 2e-5, "ay": 3e-5, "az": 1e-4}

ROBOT = """robot {
    compliance { x: 0.32 mm/N  y: 0.25 mm/N  z: 0.4 mm/N
                 ax: 0.00002 rad/(N*mm)  ay: 0.00003 rad/(N*mm)  az: 0.0001 rad/(N*mm) CENTRE }
    rate 100 Hz
}
"""


def program(dirs: dict, *, frame="origin at tool  orientation fixed to tool", centre="",
            until="time > 1 s", world="wall3d"):
    body = "\n".join(f"    {d}: {v}" for d, v in dirs.items())
    return (f"world {world}\n" + ROBOT.replace("CENTRE", centre) + f"frame f {{ {frame} }}\n"
            f"move compliantly in f {{\n{body}\n}} until {until}\n")


FREE = {"x": "velocity 0 mm/s", "y": "velocity 0 mm/s", "z": "velocity 0 mm/s",
        "ax": "velocity 0 rad/s", "ay": "velocity 0 rad/s", "az": "velocity 0 rad/s"}


def run_null(text, wrench=(0.0,) * 6, **kw):
    plan = compile_program(text, "t.ctl")
    backend = NullBackend()
    from ctl_lang.backends.base import BackendOptions
    options = BackendOptions(robot=plan.robot, world=plan.world, extra={"wrench": wrench})
    return plan, execute(plan, backend, options=options, watchdog=0, **kw)


# ---- the compliance matrix -----------------------------------------------------------------

def _skew(v):
    x, y, z = v
    return np.array([[0, -z, y], [z, 0, -x], [-y, x, 0]])


def _reference(c6, centre, R, origin):
    """An independent construction: deflection of the tip under a unit wrench at the origin,
    through the wrist's springs at the centre (numpy, adjoint maps written out)."""
    Cc = np.diag([c6[d] for d in ("x", "y", "z", "ax", "ay", "az")])
    # a wrench (f, m_o) in frame axes at the origin → tool axes at the origin → about the centre
    Rb = np.block([[R, np.zeros((3, 3))], [np.zeros((3, 3)), R]])
    o, c = np.asarray(origin, float), np.asarray(centre, float)
    to_centre = np.block([[np.eye(3), np.zeros((3, 3))], [_skew(o - c), np.eye(3)]])  # m_c = m_o + (o − c) × f
    W = to_centre @ Rb
    return W.T @ Cc @ W  # the deflection at the origin, in frame axes, is Wᵀ·C_c·W·w


@pytest.mark.parametrize("seed", range(5))
def test_task_compliance_matches_an_independent_construction(seed):
    rng = np.random.default_rng(seed)
    centre = rng.uniform(-80, 80, 3)
    origin = rng.uniform(-50, 50, 3)
    R = np.array(rotation_xyz(*rng.uniform(-math.pi, math.pi, 3)))
    ours = np.array(task_compliance(SIX, tuple(centre), R.tolist(), tuple(origin)))
    assert np.allclose(ours, _reference(SIX, centre, R, origin), rtol=1e-12, atol=1e-15)
    assert np.allclose(ours, ours.T)  # a compliance is symmetric
    assert np.all(np.linalg.eigvalsh(ours) > 0)  # and positive definite


def test_centre_behind_the_tip_couples_force_and_tilt():
    C = task_compliance(SIX, (0.0, 0.0, -60.0))
    # a force along +y at the tip turns the tool about −x (the lever of 60 mm): C[ax][y] = −60·c_ax
    assert C[3][1] == pytest.approx(-60.0 * SIX["ax"])
    assert C[1][3] == pytest.approx(C[3][1])
    assert C[1][1] == pytest.approx(SIX["y"] + 60.0 ** 2 * SIX["ax"])  # the lever adds compliance
    assert C[2][2] == pytest.approx(SIX["z"])  # along the lever: none added
    modes = {"x": "velocity", "y": "force", "z": "force", "ax": "velocity", "ay": "force", "az": "velocity"}
    pairs = {(v, f) for v, f, _ in couplings(C, modes)}
    assert ("ax", "y") in pairs and ("x", "ay") in pairs


def test_angles_round_trip():
    rng = np.random.default_rng(1)
    for _ in range(20):
        a = tuple(rng.uniform([-3, -1.5, -3], [3, 1.5, 3]))
        assert np.allclose(angles_xyz(rotation_xyz(*a)), a, atol=1e-12)


def test_compile_shows_the_matrix_and_warns_of_couplings():
    text = program({**FREE, "y": "force 10 N", "ay": "force 0 N*mm"}, centre="centre at (0 mm, 0 mm, -60 mm)")
    plan = compile_program(text, "t.ctl")
    move = plan.sequence[0]
    assert np.allclose(move.compliance_matrix, task_compliance(SIX, (0, 0, -60)))
    # each direction is designed on the diagonal the frame sees
    assert move.directions["y"].compliance == pytest.approx(SIX["y"] + 3600 * SIX["ax"])
    assert move.directions["y"].K_vx == pytest.approx(move.directions["y"].compliance * 11.0)
    messages = [w.message for w in move.warnings]
    assert any("`ay` (force) is coupled to `x` (velocity)" in m for m in messages), messages
    data = plan.to_json()
    assert len(data["tasks"]["main"]["moves"][0]["compliance_matrix"]) == 6
    assert data["robot"]["compliance_centre"] == [0.0, 0.0, -60.0]
    assert data["world"]["space"] == "spatial"


# ---- the tick loop -------------------------------------------------------------------------

def test_free_approach_in_every_force_direction_is_K_vx_times_F_d():
    text = program({**FREE, "y": "force 10 N using I", "z": "force -5 N using PI", "ax": "force 200 N*mm"},
                   frame="origin at tool  orientation fixed to world (0 deg, 0 deg, 0 deg)")
    plan, result = run_null(text)
    tr = result.trace
    K = {d: p.K_vx for d, p in plan.sequence[0].directions.items() if p.mode == "force"}
    assert tr["vy"][0] == pytest.approx(K["y"] * 10.0)  # later the turned wrist couples y and z
    assert tr["vz"][0] == pytest.approx(K["z"] * -5.0)
    assert tr["wx"][0] == pytest.approx(K["ax"] * 200.0)
    # and the tool moves so (the null backend integrates the twist)
    assert tr["z"][-1] == pytest.approx(K["z"] * -5.0 * tr["t"][-1], rel=0.02)


def test_the_force_laws_are_decoupled_by_the_compliance_block():
    """With a centre offset, the velocities of the force directions are C_FF·g, g the laws'
    own outputs (I law: g = ki·e); without decoupling, the diagonal only."""
    dirs = {**FREE, "y": "force 10 N using I", "z": "force 5 N using I", "ax": "force 100 N*mm using I"}
    text = program(dirs, centre="centre at (0 mm, 0 mm, -60 mm)", until="time >= 0.05 s")
    wrench = (0.0, 2.0, 1.0, 30.0, 0.0, 0.0)  # what the sensor reads (world = frame axes here)
    plan, result = run_null(text, wrench)
    C = np.array(task_compliance(SIX, (0, 0, -60)))
    F = [1, 2, 3]  # y, z, ax
    ki = 0.5 * 11.0
    g = ki * (np.array([10.0, 5.0, 100.0]) - np.array([2.0, 1.0, 30.0]))
    want = C[np.ix_(F, F)] @ g
    tr = result.trace
    got = np.array([tr["vy"][0], tr["vz"][0], tr["wx"][0]])
    assert np.allclose(got, want, rtol=1e-12)
    _, plain = run_null(text, wrench, decouple=False)
    tp = plain.trace
    assert np.allclose([tp["vy"][0], tp["vz"][0], tp["wx"][0]], np.diag(C)[F] * g, rtol=1e-12)
    assert abs(got[2] - tp["wx"][0]) > 0.1 * abs(tp["wx"][0])  # the coupling is not small here


def test_a_tracked_frame_turns_about_each_axis_with_rotation_matrices():
    for axis, col in (("ax", "tf_ax"), ("ay", "tf_ay"), ("az", "tf_az")):
        dirs = {**FREE, axis: "velocity 0.5 rad/s"}
        _, result = run_null(program(dirs, frame="origin at tool  orientation tracked", until="time >= 1 s"))
        tr = result.trace
        assert tr[col][-1] == pytest.approx(0.5 * tr["t"][-1], rel=1e-6), axis
        assert tr[axis][-1] == pytest.approx(0.5 * tr["t"][-1], rel=1e-6), axis  # the tool turned too
    # a tool turning about x while moving along its own y describes a circle: the frame's y
    # follows (a fixed-to-world frame would not)
    dirs = {**FREE, "y": "velocity 10 mm/s", "ax": "velocity 0.5 rad/s"}
    _, result = run_null(program(dirs, frame="origin at tool  orientation tracked", until="time >= 2 s"))
    tr = result.trace
    radius = 10.0 / 0.5
    assert math.hypot(tr["y"][-1], tr["z"][-1] - radius) == pytest.approx(radius, rel=0.01)


def test_a_world_origin_takes_moments_about_itself():
    dirs = {**FREE}
    text = program(dirs, frame="origin at world (0 mm, 0 mm, -50 mm)  orientation fixed to world (0 deg, 0 deg, 90 deg)")
    _, result = run_null(text, wrench=(4.0, 0.0, 0.0, 0.0, 0.0, 0.0))
    tr = result.trace
    # r = tip − origin = (0, 0, 50); m_o = r × f = (0, 200, 0) in world; the frame is turned
    # 90° about z, so world y is the frame's −x and world x its y
    assert tr["mx"][0] == pytest.approx(200.0)
    assert tr["fy"][0] == pytest.approx(-4.0)
    assert tr["tf_z"][0] == pytest.approx(-50.0)


def test_until_reads_six_directions_and_limits_stop_safely():
    dirs = {**FREE, "z": "velocity 10 mm/s"}
    _, result = run_null(program(dirs, until="z position > 5 mm or ax force > 1000 N*mm"))
    assert result.outcome == "done" and result.moves[0].final["z"] > 5.0
    _, result = run_null(program(dirs, until="ay force > 10 N*mm"), wrench=(0, 0, 0, 0, 20.0, 0))
    assert result.moves[0].t_end == 0.0
    text = program(dirs).replace("rate 100 Hz", "rate 100 Hz\n    limit force 30 N")
    _, result = run_null(text, wrench=(0.0, 0.0, 40.0, 0.0, 0.0, 0.0))
    assert result.outcome == "stopped" and result.cause == "force limit"
    assert "40.0 N > 30 N" in result.message


def test_ctl_run_json_on_a_spatial_program(tmp_path):
    path = tmp_path / "p.ctl"
    path.write_text(program({**FREE, "x": "velocity 5 mm/s"}))
    out = subprocess.run([sys.executable, "-m", "ctl_lang", "run", str(path), "--backend", "null", "--json",
                          "--trace", str(tmp_path / "t.csv")], capture_output=True, text=True)
    assert out.returncode == 0, out.stderr
    data = json.loads(out.stdout)
    final = data["moves"][0]["final"]
    assert set(final) >= {"fx", "fy", "fz", "mx", "my", "mz", "x", "y", "z", "ax", "ay", "az"}
    assert final["x"] == pytest.approx(5.0, rel=0.05)
    header = (tmp_path / "t.csv").read_text().splitlines()[0].split(",")
    assert header[:9] == ["t", "move", "line", "x", "y", "z", "ax", "ay", "az"]
    assert "q6" in header and len(header) == len(set(header))


def test_check_and_compile_of_a_spatial_program_import_no_physics(tmp_path):
    path = tmp_path / "p.ctl"
    path.write_text(program({**FREE, "z": "force 5 N"}, centre="centre at (0 mm, 0 mm, -60 mm)"))
    code = ("import sys, runpy; sys.argv = ['ctl', 'check', %r]\n"
            "from ctl_lang.cli import main\n"
            "rc = main(sys.argv[1:])\n"
            "bad = [m for m in ('mujoco', 'pymunk', 'matplotlib', 'numpy') if m in sys.modules]\n"
            "print(rc, bad)") % str(path)
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True)
    assert out.stdout.strip().splitlines()[-1] == "0 []", out.stdout + out.stderr


@pytest.mark.parametrize("content, message", [
    (None, "no such world file: bench.xml"),
    ("<mujoco><worldbody>", "world file bench.xml is not well-formed XML"),
    ("<robot name='r'/>", "world file bench.xml is not MJCF: its root element is <robot>, not <mujoco>"),
    ("<mujoco><option timestep='0.001'/></mujoco>", "world file bench.xml has no <worldbody>"),
])
def test_a_bad_mjcf_world_file_is_reported_at_the_world_line_by_check(tmp_path, content, message):
    if content is not None:
        (tmp_path / "bench.xml").write_text(content)
    path = tmp_path / "p.ctl"
    path.write_text(program({**FREE, "z": "force 5 N"}).replace("world wall3d", 'world "bench.xml"'))
    out = subprocess.run([sys.executable, "-m", "ctl_lang", "check", str(path)], capture_output=True, text=True)
    assert out.returncode == 2
    first = out.stderr.splitlines()[0]
    assert first.startswith(f"{path}:1:1: {message}"), out.stderr
    assert "Traceback" not in out.stderr


def test_feedforward_in_six_directions_in_frame_and_world_axes():
    frame = ("origin at tool  orientation fixed to world (0 deg, 0 deg, 90 deg)  "
             "feedforward x 4 mm/s  feedforward z 3 mm/s in world  feedforward ax 0.1 rad/s in world")
    _, result = run_null(program({**FREE, "z": "velocity 2 mm/s"}, frame=frame, until="time >= 1 s"))
    tr = result.trace
    t = tr["t"][-1]
    assert tr["y"][-1] == pytest.approx(4.0 * t, rel=1e-6)  # frame x = world y (turned 90° about z)
    assert tr["z"][-1] == pytest.approx(5.0 * t, rel=1e-6)  # 2 mm/s commanded + 3 mm/s in world
    assert tr["ax"][-1] == pytest.approx(0.1 * t, rel=1e-6)


def test_the_reading_that_trips_a_limit_is_the_last_row_of_the_trace():
    # a force of 40 N in z against a 30 N limit, from the third tick: the stopping reading (40 N)
    # must be in the trace, marked, with zero commanded, not only the tick before it
    plan = compile_program(program(FREE, until="time > 1 s").replace("rate 100 Hz", "rate 100 Hz\n    limit force 30 N"),
                           "t.ctl")
    backend = NullBackend()
    from ctl_lang.backends.base import BackendOptions
    backend.reset(BackendOptions(robot=plan.robot, world=plan.world))
    original = backend.read

    def pressed():
        s = original()
        return s._replace(wrench=(0.0, 0.0, 40.0 if s.t > 0.015 else 0.0, 0.0, 0.0, 0.0))
    backend.read = pressed
    backend.reset = lambda options: None
    result = execute(plan, backend, watchdog=0)
    assert result.cause == "force limit"
    trace = result.trace
    assert trace["fz"][-1] == 40.0 and trace["fz"][-2] == 0.0
    assert trace.marks[len(trace) - 1] == "stopped"
    assert all(trace[c][-1] == 0.0 for c in ("vx", "vy", "vz", "wx", "wy", "wz"))  # commanded
