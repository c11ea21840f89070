# test_trial_spatial.py - what a new user's trial of the six directions found (README "Six
# directions", "On an arm"; DESIGN.md §8): each test failed before its fix
"""Spatial programs as a new user writes them: the trace's task-frame angles, the checker's
messages for spatial mistakes, the compiler's warnings and predictions. Null backend or no
run at all, except where MuJoCo is the point (kept to a fraction of a second of robot time)."""

import math

import numpy as np
import pytest

from ctl_lang import compile_program
from ctl_lang.backends.base import BackendOptions
from ctl_lang.backends.null import NullBackend
from ctl_lang.runtime import execute

ROBOT = """robot {
    compliance { x: 0.32 mm/N  y: 0.32 mm/N  z: 0.32 mm/N
                 ax: 0.00002 rad/(N*mm)  ay: 0.00002 rad/(N*mm)  az: 0.0001 rad/(N*mm) }
    rate 100 Hz
}
"""

FREE = {"x": "velocity 0 mm/s", "y": "velocity 0 mm/s", "z": "velocity 0 mm/s",
        "ax": "velocity 0 rad/s", "ay": "velocity 0 rad/s", "az": "velocity 0 rad/s"}


def move(dirs: dict, frame: str = "f", until: str = "time > 1 s") -> str:
    body = "\n".join(f"    {d}: {v}" for d, v in {**FREE, **dirs}.items())
    return f"move compliantly in {frame} {{\n{body}\n}} until {until}\n"


def on_world(tmp_path, world: str, body: str):
    """``p.ctl`` in ``tmp_path``: ``body`` (the moves) on the world file ``world``, the robot and
    a frame ``f`` fixed to the tool."""
    path = tmp_path / "p.ctl"
    path.write_text(f'world "{world}"\n' + ROBOT + "frame f { origin at tool  orientation fixed to tool }\n" + body)
    return path


def run_null(text: str):
    plan = compile_program(text, "t.ctl")
    options = BackendOptions(robot=plan.robot, world=plan.world, extra={"wrench": (0.0,) * 6})
    return execute(plan, NullBackend(), options=options, watchdog=0)


# ---- the trace: a frame turning past a half turn reads on, as the tool does ----------------

def test_a_tracked_frame_turning_past_180_deg_is_unwrapped_in_the_trace_like_the_tool():
    # contour3d's frame ends at 180°: its tf_az flipped between +180° and -179° from tick to
    # tick (a comb in --plot) while the tool's az read 180.2°. Here two moves in one tracked
    # frame turn it 9 rad (past 180° and 360°); the second move carries the frame on.
    text = ("world wall3d\n" + ROBOT + "frame f { origin at tool  orientation tracked }\n"
            + move({"az": "velocity 3 rad/s"}, until="time >= 2 s")
            + move({"az": "velocity 3 rad/s"}, until="time >= 1 s"))
    result = run_null(text)
    assert result.outcome == "done"
    tr = result.trace
    tf_az, az = np.asarray(tr["tf_az"]), np.asarray(tr["az"])
    assert np.max(np.abs(np.diff(tf_az))) < 0.05  # 0.03 rad a tick, no jump of 2 pi
    assert tf_az[-1] == pytest.approx(az[-1], abs=1e-6)
    assert tf_az[-1] == pytest.approx(3.0 * 3.0, rel=0.02)


# ---- the checker and the compiler: spatial mistakes said where they are --------------------

def ctl(capsys, *args) -> tuple[int, str, str]:
    from ctl_lang.cli import main
    rc = main([str(a) for a in args])
    out = capsys.readouterr()
    return rc, out.out, out.err


PRESS = move({"z": "force 5 N"}, until="time > 0.2 s")


def test_an_mjcf_world_with_parameters_is_a_check_error_at_the_parameter(tmp_path, capsys):
    # `ctl check` said ok; `ctl run` then refused the world at 1:1 ("an MJCF world takes no parameters")
    (tmp_path / "bench.xml").write_text("<mujoco><worldbody><geom type='box' size='.1 .1 .01' "
                                        "pos='0 0 .02'/></worldbody></mujoco>")
    path = tmp_path / "p.ctl"
    path.write_text('world "bench.xml" { gap = 3 mm }\n' + ROBOT
                    + "frame f { origin at tool  orientation fixed to tool }\n" + PRESS)
    rc, _, err = ctl(capsys, "check", path)
    assert rc == 2
    assert err.startswith(f"{path}:1:21: an MJCF world takes no parameters, got `gap`"), err
    assert "hint: its workpieces, their poses and their friction are in the file itself" in err


def test_an_xml_error_in_a_world_file_counts_columns_from_one(tmp_path, capsys):
    # expat's columns count from 0: `<geom …>` left open was reported at "line 4, column 4"
    (tmp_path / "bench.xml").write_text("<mujoco>\n  <worldbody>\n    <geom type='box'>\n  </worldbody>\n</mujoco>\n")
    path = on_world(tmp_path, "bench.xml", PRESS)
    rc, _, err = ctl(capsys, "check", path)
    assert rc == 2
    assert err.startswith(f"{path}:1:1: world file bench.xml is not well-formed XML: mismatched tag "
                          "at line 4, column 5"), err  # `</worldbody>`'s name starts at column 5


def test_a_world_file_read_as_planar_says_how_its_space_is_told(tmp_path, capsys):
    (tmp_path / "bench.mjcf").write_text("<mujoco><worldbody/></mujoco>")
    path = on_world(tmp_path, "bench.mjcf", PRESS)
    rc, _, err = ctl(capsys, "check", path)
    assert rc == 2
    assert "a world file is spatial when it is MJCF, named `….xml`" in err, err


def test_mujoco_refusing_a_world_file_is_said_on_one_line(tmp_path, capsys):
    pytest.importorskip("mujoco")
    (tmp_path / "bench.xml").write_text("<mujoco>\n  <worldbody>\n\n    <geom type='boxx' size='.1 .1 .01'/>\n"
                                        "  </worldbody>\n</mujoco>\n")
    path = on_world(tmp_path, "bench.xml", PRESS)
    rc, _, err = ctl(capsys, "run", path, "--trace", tmp_path / "t.csv")
    assert rc == 2
    first = err.splitlines()[0]  # MuJoCo's own message had a line break and a blank line in it
    assert first.startswith(f"{path}:1:1: bench.xml: MuJoCo cannot build the world: "), err
    assert "invalid keyword: 'boxx'; Element 'geom', line 4" in first, err
    assert err.splitlines()[1].strip() == 'world "bench.xml"', err


def test_tracking_about_the_axis_of_the_motion_is_warned(capsys, tmp_path):
    # `ax` tracks from `y` and `z`; moving along `x` with `y` at 0 gives it no direction, but
    # the warning looked at every translation (x moves), so none came
    text = ("world wall3d\n" + ROBOT + "frame f { origin at tool  orientation tracked }\n"
            + move({"x": "velocity 10 mm/s", "z": "force 5 N", "ax": "track on velocity", "ay": "force 0 N*mm"}))
    plan = compile_program(text, "t.ctl")
    messages = [w.message for m in plan.sequence for w in m.warnings]
    assert any(m.startswith("`ax` tracks on velocity from `y`, the velocity direction perpendicular to its "
                            "axis, but `y` is zero") for m in messages), messages
    # with `y` moving there is nothing to say
    text = text.replace("y: velocity 0 mm/s", "y: velocity 10 mm/s")
    plan = compile_program(text, "t.ctl")
    assert not any("tracks on velocity" in w.message for m in plan.sequence for w in m.warnings)


def test_the_arm_gets_the_tick_by_tick_contour_prediction_of_the_ideal_robot(capsys):
    # `arm ur5e` was given eq. 25 alone (0.471 N) while the arm measures 0.545 / 0.535 N, as
    # the ideal robot does (README "On an arm"); now both get the model's +0.546 / -0.535 N
    from pathlib import Path
    programs = Path(__file__).resolve().parents[1] / "programs"
    point = compile_program((programs / "contour3d.ctl").read_text(), "contour3d.ctl")
    arm = compile_program((programs / "contour3d_arm.ctl").read_text(), "contour3d_arm.ctl")
    assert arm.robot.arm == "ur5e" and point.robot.arm == "point"
    a, p = arm.sequence[1].predictions["contour"], point.sequence[1].predictions["contour"]
    assert a["force_error_convex"] == pytest.approx(p["force_error_convex"]) == pytest.approx(0.5455, abs=1e-3)
    assert a["force_error_concave"] == pytest.approx(p["force_error_concave"]) == pytest.approx(-0.5354, abs=1e-3)
    rc, out, _ = ctl(capsys, "compile", programs / "contour3d_arm.ctl")
    assert rc == 0
    assert "-0.5354 N concave" in out and "modelled with the ideal robot's loop" in out, out


# ---- ctl compile and --plot of spatial runs ------------------------------------------------

def test_compile_shows_move_to_angles_in_deg(capsys, tmp_path):
    # was `move to world (20 mm, -10 mm, 3 mm, 0.0349065850399 rad, …)`
    path = tmp_path / "p.ctl"
    path.write_text("world wall3d\nmove to world (20 mm, -10 mm, 3 mm, 2 deg, -3 deg, 15 deg) at 20 mm/s\n")
    rc, out, _ = ctl(capsys, "compile", path)
    assert rc == 0
    assert "move to world (20 mm, -10 mm, 3 mm, 2 deg, -3 deg, 15 deg) at 20 mm/s" in out, out


def test_the_spatial_plot_draws_a_path_along_y_from_its_side(tmp_path):
    pytest.importorskip("matplotlib")
    from ctl_lang.runtime.plot3d import plot_spatial_run, side_axis
    text = ("world wall3d\n" + ROBOT + "frame f { origin at tool  orientation fixed to tool }\n"
            + move({"y": "velocity 20 mm/s", "z": "velocity 5 mm/s"}, until="time > 0.5 s"))
    result = run_null(text)
    tr = result.trace
    assert side_axis(tr, None) == "y"             # was always x: the path a vertical line
    assert side_axis(tr, [[(0, 0), (1, 1)]]) == "x"  # a workpiece's x–z section keeps x
    out = plot_spatial_run(result, str(tmp_path / "run.png"), compile_program(text, "t.ctl"))
    assert out.endswith("run.png") and (tmp_path / "run.png").stat().st_size > 10_000


# ---- wall3d's moving table: the prediction and the warning of the plane, along z -----------

TABLE = ("world wall3d { gap = 5 mm, velocity = V }\n" + ROBOT
         + "frame f { origin at tool  orientation fixed to tool }\n"
         + move({"z": "force 10 N using I(ki = 2 /s)", "ax": "force 0 N*mm", "ay": "force 0 N*mm"},
                until="time > 5 s"))


def test_wall3d_moving_table_gets_the_force_error_and_the_contact_loss_warning():
    # the planar wall's eq. 16 / 17 were looked for on `y` only; wall3d's table moves along z
    plan = compile_program(TABLE.replace("V", "4 mm/s"), "t.ctl")
    z = plan.sequence[0].directions["z"]
    assert z.predictions["moving_world_force_error"] == pytest.approx(4.0 / 0.64)  # v / K_vx, eq. 16
    assert not plan.sequence[0].warnings
    plan = compile_program(TABLE.replace("V", "8 mm/s"), "t.ctl")
    assert any(w.message.startswith("contact will be lost: the workpiece moves away at 8 mm/s, faster than "
                                    "K_vx·F_d = 6.4 mm/s") for w in plan.sequence[0].warnings)


def test_wall3d_moving_table_force_error_is_as_predicted():
    pytest.importorskip("mujoco")
    from ctl_lang.backends.mujoco_world import MujocoBackend
    text = TABLE.replace("V", "4 mm/s")
    plan = compile_program(text, "t.ctl")
    result = execute(plan, MujocoBackend(), watchdog=0)
    tr = result.trace
    late = np.asarray(tr["t"]) > 4.0
    error = 10.0 - float(np.mean(np.asarray(tr["fz"])[late]))
    assert error == pytest.approx(plan.sequence[0].directions["z"].predictions["moving_world_force_error"], rel=0.03)


def test_a_servo_on_the_ideal_robot_is_warned_as_having_no_effect():
    # `robot { servo independent }` (arm point, the default) was accepted silently and ignored
    from ctl_lang.check import check
    from ctl_lang.syntax import parse
    body = "frame f { origin at tool  orientation fixed to tool }\n" + PRESS
    for robot, warned in (("servo independent", True), ("arm point  servo computed_torque", True),
                          ("arm ur5e  servo independent", False)):
        text = "world wall3d\n" + ROBOT.replace("robot {", "robot { " + robot) + body
        checked = check(parse(text, "t.ctl"), text, "t.ctl")
        messages = [w.message for w in checked.warnings]
        assert any("has no effect: the robot is `arm point`" in m for m in messages) == warned, (robot, messages)


# ---- move to tool turns as written, as in the plane ----------------------------------------

@pytest.mark.parametrize("angles", [(0.0, 0.0, 270.0), (20.0, 0.0, 200.0), (0.0, -10.0, 45.0)])
def test_move_to_tool_turns_the_way_the_angles_are_written(angles):
    # `move to tool (0 mm, 0 mm, 0 mm, 0 deg, 0 deg, 270 deg)` turned -90° (the rotation's log)
    # where the planar `move to tool (0 mm, 0 mm, 270 deg)` turns 270°
    from ctl_lang.rotations import from_xyz
    ax, ay, az = angles
    text = f"world wall3d\nmove to tool (0 mm, 0 mm, 0 mm, {ax} deg, {ay} deg, {az} deg) at 100 mm/s\n"
    result = run_null(text)
    assert result.outcome == "done"
    tr = result.trace
    wz, t = np.asarray(tr["wz"]), np.asarray(tr["t"])
    turned = float(np.sum(wz[:-1] * np.diff(t)))  # the commanded turn about z, rad
    final = result.moves[-1].final
    R, want = from_xyz(final["ax"], final["ay"], final["az"]), from_xyz(*np.radians(angles))
    assert max(abs(a - b) for a, b in zip(R, want)) < 1e-3  # the orientation asked for
    if angles == (0.0, 0.0, 270.0):
        assert turned == pytest.approx(math.radians(270.0), rel=0.01)
        assert final["az"] == pytest.approx(math.radians(270.0), abs=1e-3)


# ---- the arm's supervision names the cause ---------------------------------------------------

def test_an_arm_link_against_a_workpiece_is_a_collision_not_a_joint_speed(tmp_path, capsys):
    # a beam across the forearm: the contact throws the elbow and wrist 1 about in the first
    # period and the stop said "joint q4 (wrist 1) at 187°/s, over its 180°/s"
    pytest.importorskip("mujoco")
    (tmp_path / "beam.xml").write_text('<mujoco><worldbody><geom name="beam" type="box" size="0.02 0.2 0.02" '
                                       'pos="0.258 0.026 -0.30"/></worldbody></mujoco>')
    path = tmp_path / "p.ctl"
    path.write_text('world "beam.xml"\n' + ROBOT.replace("robot {", "robot { arm ur5e")
                    + "move to world (0 mm, 0 mm, -150 mm) at 50 mm/s\n")
    rc, out, err = ctl(capsys, "run", path, "--json", "--trace", tmp_path / "t.csv")
    assert rc == 3, err
    import json
    data = json.loads(out)
    assert data["outcome"] == "stopped"
    assert data["message"] == "safe stop: link 3 of the arm, moved by joint q3 (elbow), touches `beam`"


@pytest.mark.parametrize("until, hint", [
    ("mx force > 3 N*mm", "the moment about x is `ax force` (N*mm)"),
    ("wz velocity > 1 rad/s", "the angular velocity about z is `az velocity` (rad/s)"),
    ("fz force > 2 N", "the translation along z is `z`: `z force`"),
])
def test_a_component_named_as_elsewhere_gets_the_direction_it_means(until, hint):
    # `until mx force > 3 N*mm` was told "did you mean `x`?"
    from ctl_lang.check import check
    from ctl_lang.errors import CtlError
    from ctl_lang.syntax import parse
    text = ("world wall3d\n" + ROBOT + "frame f { origin at tool  orientation fixed to tool }\n"
            + move({"z": "force 5 N"}, until=until))
    with pytest.raises(CtlError) as caught:
        check(parse(text, "t.ctl"), text, "t.ctl")
    hints = [d.hint or "" for d in caught.value.diagnostics]
    assert any(h.startswith(hint) for h in hints), hints


@pytest.mark.parametrize("compliance, where, message, hint", [
    ("compliance 0.3 mm/N  centre at (0 mm, 0 mm, -60 mm)", (2, 30), "unexpected `centre`",
     "the compliance centre goes inside the compliance's braces"),
    ("compliance { x: 0.3 mm/N\n    center at (0 mm, 0 mm, -60 mm) }", (3, 5), "unknown word `center`",
     "did you mean `centre`?"),
])
def test_a_misplaced_or_misspelt_centre_is_told_what_to_write(compliance, where, message, hint):
    # were "expected `+`, `-`, `arm`, …" and "unexpected `at`, expected `:`"
    from ctl_lang.errors import CtlError
    from ctl_lang.syntax import parse
    text = ("world wall3d\nrobot { " + compliance + " }\nframe f { origin at tool  orientation fixed to tool }\n"
            + move({"z": "force 5 N"}))
    with pytest.raises(CtlError) as caught:
        parse(text, "t.ctl")
    d = caught.value.diagnostics[0]
    assert (d.line, d.col) == where and d.message == message and d.hint.startswith(hint), d


@pytest.mark.parametrize("world, where, message", [
    ("insertion3d { tilt = (25 deg, 0 deg) }", 29, "`tilt` must be within ±20 deg, got 25 deg"),
    ("insertion3d { tilt = (3 deg, -21 deg) }", 36, "`tilt` must be within ±20 deg, got -21 deg"),
    ("contour3d { table_gap = -2 mm }", 31, "`table_gap` cannot be negative, got -2 mm"),
])
def test_the_spatial_worlds_limits_are_check_errors_at_the_value(world, where, message):
    # `ctl check` said ok; `ctl run` then stopped at 1:1 of the world statement
    from ctl_lang.check import check
    from ctl_lang.errors import CtlError
    from ctl_lang.syntax import parse
    text = f"world {world}\n" + ROBOT + "move to tool (0 mm, 0 mm, 1 mm) at 10 mm/s\n"
    with pytest.raises(CtlError) as caught:
        check(parse(text, "t.ctl"), text, "t.ctl")
    d = caught.value.diagnostics[0]
    assert (d.line, d.col, d.message) == (1, where, message), d
    plan = compile_program(f"world {world.replace('25 deg', '19 deg').replace('-21', '-19').replace('-2 mm', '0 mm')}\n"
                           + ROBOT + "move to tool (0 mm, 0 mm, 1 mm) at 10 mm/s\n", "t.ctl")
    assert plan.world.name in ("insertion3d", "contour3d")  # the values inside the limits pass


def test_ramp_track3d_tracks_the_ramp_of_its_mjcf_world_about_x():
    # programs/ramp_track3d.ctl: the shipped example of a user MJCF world and of tracking about x
    pytest.importorskip("mujoco")
    from pathlib import Path
    from ctl_lang.backends.mujoco_world import MujocoBackend
    path = Path(__file__).resolve().parents[1] / "programs" / "ramp_track3d.ctl"
    plan = compile_program(path.read_text(), str(path))
    result = execute(plan, MujocoBackend(), base_dir=str(path.parent), watchdog=0)
    assert result.outcome == "done", result.message
    tr = result.trace
    assert math.degrees(tr["tf_ax"][-1]) == pytest.approx(8.0, abs=0.05)
    assert math.degrees(tr["ax"][-1]) == pytest.approx(8.0, abs=0.1)
    assert tr["fz"][-1] == pytest.approx(5.0, abs=0.02)


def test_the_compliance_matrix_of_a_world_frame_says_where_the_tool_is_taken(capsys, tmp_path):
    # a frame at a world point: the matrix is the one with the tool in its start pose (the
    # runtime recomputes it); the header said "at the move's start", wherever the tool then was
    path = tmp_path / "p.ctl"
    frame = "frame w { origin at world (0 mm, 0 mm, 10 mm)  orientation fixed to world (0 deg, 0 deg, 30 deg) }\n"
    path.write_text("world wall3d\n" + ROBOT + frame
                    + move({"x": "force 0 N", "y": "force 0 N", "z": "force 5 N", "ay": "velocity 0.1 rad/s"},
                           frame="w"))
    rc, out, _ = ctl(capsys, "compile", path)
    assert rc == 0
    assert "compliance in the task frame with the tool in its start pose (rows" in out, out


def test_an_mjcf_world_includes_files_from_its_own_folder(tmp_path, capsys):
    # `<include file="part.xml"/>` was read from the folder ctl ran in: the same program built
    # its world from its own folder and failed from any other ("Error opening file 'part.xml'")
    pytest.importorskip("mujoco")
    (tmp_path / "part.xml").write_text('<mujoco><geom name="table" type="box" size="0.3 0.3 0.01" '
                                       'pos="0 0 0.0175"/></mujoco>')
    (tmp_path / "bench.xml").write_text('<mujoco><worldbody><include file="part.xml"/></worldbody></mujoco>')
    path = on_world(tmp_path, "bench.xml", move({"z": "force 5 N", "ax": "force 0 N*mm", "ay": "force 0 N*mm"},
                                                until="z force > 4 N"))
    assert tmp_path.resolve() != __import__("pathlib").Path.cwd().resolve()
    rc, _, err = ctl(capsys, "run", path, "--trace", tmp_path / "t.csv", "--max-time", "3")
    assert rc == 0, err


def test_the_run_table_shows_the_tilts_of_a_move_that_ends_tilted():
    from types import SimpleNamespace

    from ctl_lang.commands.run import format_result

    def result(ax):
        final = {"fx": 0.0, "fy": 0.0, "fz": 5.0, "mx": 0.0, "my": 0.0, "mz": 0.0,
                 "x": 0.0, "y": 1.0, "z": 2.0, "ax": ax, "ay": 0.0, "az": 0.0}
        move = SimpleNamespace(fired_line=3, fired_text="time > 1 s", message=None, outcome="done", task="main",
                               line=2, t_start=0.0, t_end=1.0, final=final)
        return SimpleNamespace(moves=[move], wall_time=0.0, sim_time=0.0, outcome="done", message="1 move done",
                               trace=SimpleNamespace(path="t.csv"))
    plan = SimpleNamespace(world=SimpleNamespace(space="spatial", name="wall3d", path=None), sequence=[1])
    tilted = format_result(result(0.14), plan, "p.ctl").splitlines()[1]
    level = format_result(result(0.0), plan, "p.ctl").splitlines()[1]
    assert "ax deg" in tilted and "ay deg" not in tilted and "ax deg" not in level


def test_mjcf_includes_nest_and_their_mistakes_are_named(tmp_path, capsys):
    # an include inside an included file (and a worldbody that comes from one) is read as MuJoCo
    # reads it; a file that includes itself or is missing is a check error at the world
    import xml.etree.ElementTree as ET

    from ctl_lang.backends.base import BackendError
    from ctl_lang.backends.mujoco_scenes import expand_includes
    (tmp_path / "part.xml").write_text('<mujoco><geom name="table" type="box" size="0.3 0.3 0.01"/></mujoco>')
    (tmp_path / "scene.xml").write_text('<mujoco><worldbody><include file="part.xml"/></worldbody></mujoco>')
    root = ET.fromstring('<mujoco><include file="scene.xml"/></mujoco>')
    expand_includes(root, str(tmp_path), "top.xml")
    assert [e.tag for e in root] == ["worldbody"] and root.find("worldbody/geom").get("name") == "table"
    (tmp_path / "loop.xml").write_text('<mujoco><include file="loop.xml"/></mujoco>')
    with pytest.raises(BackendError, match="loop.xml includes itself"):
        expand_includes(ET.parse(tmp_path / "loop.xml").getroot(), str(tmp_path), "loop.xml")
    (tmp_path / "top.xml").write_text('<mujoco><include file="scene.xml"/></mujoco>')
    (tmp_path / "gone.xml").write_text('<mujoco><worldbody><include file="zz.xml"/></worldbody></mujoco>')
    for world, problem in (("top.xml", None), ("gone.xml", "included file zz.xml not found")):
        path = on_world(tmp_path, world, move({"z": "force 5 N", "ax": "force 0 N*mm", "ay": "force 0 N*mm"},
                                              until="z force > 4 N"))
        rc, _, err = ctl(capsys, "check", path)
        assert (rc == 0) == (problem is None), err
        assert problem is None or problem in err
