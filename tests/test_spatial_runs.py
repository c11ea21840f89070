# test_spatial_runs.py - spatial programs run end to end in the MuJoCo worlds, against the theory
"""Each spatial world runs its program to the expected outcome, and the figures part II gives
hold in six directions (tolerances stated per test):

* wall3d: approach speed under force control = K_vx·F_d (within 5 %), collision overshoot
  at most 25 %;
* contour3d at 10 and 20 mm/s: done; the force error on the arcs within 10 % of the compiler's
  prediction (the same loop model as in the plane); the z force on the table within 0.5 N of its
  setpoint on the straights;
* insertion3d: full depth for tilts up to 3° about either axis at offsets up to 1 mm.
"""

import re
from pathlib import Path

import numpy as np
import pytest

pytest.importorskip("mujoco")

from ctl_lang import compile_program  # noqa: E402
from ctl_lang.backends.mujoco_world import MujocoBackend  # noqa: E402
from ctl_lang.backends.worlds import build_world  # noqa: E402
from ctl_lang.compiler.plan import WorldPlan  # noqa: E402
from ctl_lang.runtime import execute  # noqa: E402

PROGRAMS = Path(__file__).resolve().parents[1] / "programs"


def run(text: str, **overrides):
    plan = compile_program(text, "t.ctl", overrides)
    return plan, execute(plan, MujocoBackend(), watchdog=0)


def test_wall3d_approach_speed_and_collision_overshoot():
    # from 40 mm away the position loop has settled (2ζ/ωp = 0.14 s of lag) long before the contact
    text = (PROGRAMS / "press3d.ctl").read_text().replace("gap = 10 mm", "gap = 40 mm")
    plan, result = run(text)
    assert result.outcome == "done", result.message
    tr = result.trace
    press = plan.sequence[0].directions["z"]
    first = tr["move"] == 0
    free = first & (tr["fz"] < 0.01) & (tr["t"] > 0.4)  # settled, before the contact
    assert free.sum() > 5
    measured = np.mean(tr["mvz"][free])
    assert measured == pytest.approx(press.K_vx * 20.0, rel=0.05)  # eq. (15), within 5 %
    peak = np.max(tr["fz"][first | (tr["move"] == 1)])
    assert (peak - 20.0) / 20.0 <= 0.25
    hold = (tr["move"] == 1) & (tr["t"] > tr["t"][tr["move"] == 1][0] + 0.5)
    assert abs(np.mean(tr["fz"][hold]) - 20.0) < 0.1


@pytest.fixture(scope="module", params=[10, 20], ids=["10mm/s", "20mm/s"])
def contour3d(request):
    text = (PROGRAMS / "contour3d.ctl").read_text()
    plan, result = run(text, v=f"{request.param} mm/s")
    edge = build_world(WorldPlan(name="contour"))  # the same S-edge, in the tool's start frame
    tr = result.trace
    follow = tr["move"] == 1
    s = np.array([edge.arc_length(p) for p in zip(tr["x"][follow], tr["y"][follow])])
    joins = np.array([0.0] + [p.s0 for p in edge.pieces[1:]])
    away = np.min(np.abs(s[:, None] - joins[None, :]), axis=1) > 40.0  # settled, 40 mm past a join
    kinds = np.array([edge.piece_at(v) for v in s])
    return plan, result, tr, follow, kinds, away


def test_contour3d_follows_the_edge_and_the_arc_error_matches_the_prediction(contour3d):
    plan, result, tr, follow, kinds, away = contour3d
    assert result.outcome == "done", result.message
    prediction = plan.sequence[1].predictions["contour"]
    error = tr["sp_y"][follow] - tr["fy"][follow]
    convex = np.mean(error[(kinds == "convex") & away])
    concave = np.mean(error[(kinds == "concave") & away])
    assert convex == pytest.approx(prediction["force_error_convex"], rel=0.10)
    assert concave == pytest.approx(prediction["force_error_concave"], rel=0.10)


def test_contour3d_presses_the_table_steadily(contour3d):
    plan, result, tr, follow, kinds, away = contour3d
    straight = (kinds == "straight") & away
    assert straight.sum() > 100
    assert np.max(np.abs(tr["fz"][follow][straight] - 5.0)) < 0.5


TILTS = [((3, 0), (0, 0)), ((-3, 0), (1, 0)), ((0, 3), (0, 1)), ((0, -3), (-1, 0)),
         ((3, 3), (1, 1)), ((-3, -3), (1, -1))]


@pytest.mark.parametrize("tilt,offset", TILTS, ids=lambda v: str(v))
def test_insertion3d_reaches_full_depth(tilt, offset):
    text = re.sub(r"world insertion3d \{[^}]*\}",
                  f"world insertion3d {{ tilt = ({tilt[0]} deg, {tilt[1]} deg), "
                  f"offset = ({offset[0]} mm, {offset[1]} mm) }}",
                  (PROGRAMS / "insertion3d.ctl").read_text())
    plan, result = run(text)
    assert result.outcome == "done", result.message
    assert result.moves[-1].final["z"] > 43.0


MOVE6 = """frame f { origin at tool  orientation fixed to tool }
move compliantly in f {
    x:  velocity 0 mm/s
    y:  velocity 0 mm/s
    z:  force 5 N
    ax: force 0 N*mm
    ay: force 0 N*mm
    az: velocity 0 rad/s
} until z force > 4.5 N for 0.2 s
"""


def test_a_user_mjcf_world_runs_and_a_broken_one_is_reported_at_the_world_line(tmp_path):
    import json
    import subprocess
    import sys
    # a plate 8 mm below the tool tip (+z), as the user writes it in metres
    (tmp_path / "bench.xml").write_text('<mujoco><worldbody><geom type="box" size="0.1 0.1 0.01" '
                                        'pos="0 0 0.0205"/></worldbody></mujoco>')
    (tmp_path / "broken.xml").write_text('<mujoco><worldbody><geom type="box" size="0.1 0.1" /></worldbody></mujoco>')
    (tmp_path / "ok.ctl").write_text('world "bench.xml"\n' + MOVE6)
    (tmp_path / "bad.ctl").write_text('world "broken.xml"\n' + MOVE6)
    ok = subprocess.run([sys.executable, "-m", "ctl_lang", "run", "ok.ctl", "--json", "--trace", "t.csv"],
                        capture_output=True, text=True, cwd=tmp_path)
    assert ok.returncode == 0, ok.stderr
    final = json.loads(ok.stdout)["moves"][0]["final"]
    assert final["fz"] == pytest.approx(5.0, abs=0.5) and final["z"] > 5.0
    bad = subprocess.run([sys.executable, "-m", "ctl_lang", "run", "bad.ctl"], capture_output=True, text=True,
                         cwd=tmp_path)
    assert bad.returncode == 2
    assert bad.stderr.startswith("bad.ctl:1:1: broken.xml") and "Traceback" not in bad.stderr


CORNER = """<mujoco><worldbody>
  <geom name="table" type="box" size="0.1 0.1 0.01" pos="0 0 0.0155"/>
  <geom name="wall_y" type="box" size="0.1 0.01 0.05" pos="0 0.0155 -0.03"/>
  <geom name="wall_x" type="box" size="0.01 0.1 0.05" pos="0.0155 0 -0.03"/>
</worldbody></mujoco>"""

CORNER_PROGRAM = """world "corner.xml"
robot {
    compliance { x: 0.32 mm/N  y: 0.32 mm/N  z: 0.32 mm/N
                 ax: 0.00002 rad/(N*mm)  ay: 0.00002 rad/(N*mm)  az: 0.0001 rad/(N*mm)
                 centre at (0 mm, 40 mm, -60 mm) }
    rate 100 Hz
}
frame corner { origin at tool  orientation fixed to tool }
move compliantly in corner {
    x: force 10 N  y: force 10 N  z: force 10 N  ax: force 0 N*mm  ay: force 0 N*mm  az: force 0 N*mm
} until time > 2 s
move compliantly in corner {
    x: force 10 N  y: force 20 N  z: force 10 N  ax: force 0 N*mm  ay: force 0 N*mm  az: force 0 N*mm
} until time > 1.5 s
"""


def test_the_decoupling_removes_the_wrists_coupling_from_a_force_step(tmp_path):
    """A stylus pressed into a corner (walls at +x and +y, the table at +z: three constrained
    translations) by a wrist whose centre is 60 mm behind the tip and 40 mm aside (a centre
    straight behind couples y only with the rotation about x, which a round stylus does not
    resist). A 10 N step of the y force: with the compliance block (K⁻¹) the other force
    readings move by < 5 % of the step; with each law on its own diagonal, the z force — coupled
    to y through the lever — moves visibly more."""
    (tmp_path / "corner.xml").write_text(CORNER)
    plan = compile_program(CORNER_PROGRAM, str(tmp_path / "corner.ctl"))
    deviation = {}
    for decouple in (True, False):
        result = execute(plan, MujocoBackend(), decouple=decouple, watchdog=0, base_dir=str(tmp_path))
        assert result.outcome == "done", result.message
        tr = result.trace
        before = (tr["move"] == 0) & (tr["t"] > 1.7)
        after = tr["move"] == 1
        step = np.mean(tr["fy"][after][-20:]) - np.mean(tr["fy"][before])
        assert step == pytest.approx(10.0, abs=0.1)
        deviation[decouple] = {c: np.max(np.abs(tr[c][after] - np.mean(tr[c][before]))) / step
                               for c in ("fx", "fz")}
    assert max(deviation[True].values()) < 0.05  # measured 0.4 %
    assert deviation[False]["fz"] > 0.05 and deviation[False]["fz"] > 5 * deviation[True]["fz"]  # 7.2 %


def test_the_repl_runs_a_spatial_world_and_reports_six_directions():
    import subprocess
    import sys
    entries = ("frame t { origin at tool  orientation fixed to tool }\n"
               "move compliantly in t { x: velocity 0 mm/s y: velocity 0 mm/s z: force 5 N "
               "ax: force 0 N*mm ay: force 0 N*mm az: velocity 0 rad/s } until z force > 4.5 N for 0.2 s\n"
               ":state\n"
               "world wall\n"
               "move compliantly in t { x: velocity 0 mm/s y: force 5 N az: velocity 0 rad/s } "
               "until y force > 4.5 N for 0.2 s\n")
    out = subprocess.run([sys.executable, "-m", "ctl_lang", "repl", "--world", "wall3d"], input=entries,
                         capture_output=True, text=True, timeout=300)
    assert out.returncode == 0, out.stderr
    text = out.stdout
    assert "fz     4." in text and "z     10.0" in text  # the spatial move pressed the table from 10 mm
    assert "wrench       fx 0.00 N, fy 0.00 N, fz 4." in text  # :state in six directions
    assert "world wall: the world is in its start state" in text  # the planar world again (pymunk)
    assert "fy     4." in text and "Traceback" not in out.stderr
