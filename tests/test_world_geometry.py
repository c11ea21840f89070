# test_world_geometry.py - the built-in workpieces: contour edge, insertion hole, wall; stylus sliding
import math
import subprocess
import sys

import numpy as np
import pytest

from ctl_lang.backends import BackendOptions, Twist
from ctl_lang.backends.null import NullBackend
from ctl_lang.backends.pymunk_world import PymunkBackend
from ctl_lang.backends.worlds import (WORLD_PARAMS, WorldError, build_world, contour, insertion,
                                      wall)
from ctl_lang.compiler.plan import RobotPlan, WorldPlan
from ctl_lang.errors import CtlError


def test_contour_edge_length_and_pieces():
    world = contour()
    assert world.radius == 80
    assert world.length == pytest.approx(400 + 3 * math.pi * 80, abs=1e-9)  # about 1154 mm
    kinds = [world.piece_at(s) for s in (100, 300, 600, 900, 1100)]
    assert kinds == ["straight", "convex", "concave", "convex", "straight"]
    # the traced edge starts straight ahead of the tool, on its +y side
    assert world.point_at(0.0) == pytest.approx((0.0, 5.0 + 2.5))
    assert world.start.x == 0 and world.start.y == 0 and world.start.az == 0


def test_contour_edge_is_smooth_and_finely_divided():
    world = contour()
    pts = np.array(world.edge_path())
    seg = np.diff(pts, axis=0)
    lengths = np.hypot(seg[:, 0], seg[:, 1])
    assert lengths.sum() == pytest.approx(world.length, rel=1e-4)  # chords of 1 degree
    heading = np.unwrap(np.arctan2(seg[:, 1], seg[:, 0]))
    turn = np.abs(np.diff(heading))
    assert turn.max() <= math.radians(1.0) + 1e-9  # no kink: joints are tangent, arcs fine
    # net turning: left half turn, right half turn, left half turn
    assert heading[-1] - heading[0] == pytest.approx(math.pi, abs=1e-9)


def test_contour_arc_length_of_points():
    world = contour()
    for s in (0.0, 50.0, 199.0, 201.0, 450.0, 700.0, 702.0, 1000.0, world.length):
        x, y = world.point_at(s)
        assert world.arc_length((x, y)) == pytest.approx(s, abs=1e-6)
        # a point 2.5 mm off the edge along its normal (a stylus centre) maps to the same place
        (ax, ay), (bx, by) = world.point_at(s - 0.01), world.point_at(s + 0.01)
        n = math.hypot(bx - ax, by - ay)
        s2, d = world.nearest((x + 2.5 * (by - ay) / n, y - 2.5 * (bx - ax) / n))
        assert s2 == pytest.approx(s, abs=1e-3) and d == pytest.approx(2.5, abs=1e-6)
    assert world.arc_length((100.0, 0.0), offset=(0.0, -5.0)) == pytest.approx(100.0)


def test_contour_arcs_collide_exactly_and_the_concave_one_also_has_pieces():
    world = contour()
    convex = [pc for pc in world.pieces if pc.kind == "arc" and pc.sweep > 0]
    (concave,) = [pc for pc in world.pieces if pc.kind == "arc" and pc.sweep < 0]
    assert world.discs == tuple((pc.centre, 80.0) for pc in convex)
    assert world.disc_sweeps == tuple((pc.angle0, math.pi) for pc in convex)  # the rim on the edge
    assert world.hollows == ((concave.centre, 80.0, concave.angle0, concave.sweep),)
    # the straight pieces of the hollow (for a tool that is not round) follow its circle
    (chain,) = world.hollow_chains()
    assert chain[0] == pytest.approx(concave.p0) and chain[-1] == pytest.approx(concave.p1)
    assert len(chain) == 181
    assert all(math.dist(p, concave.centre) == pytest.approx(80.0) for p in chain)
    # the rest collides as straight pieces, none of them on the arcs
    for piece in world.collision_chains():
        for p in piece:
            assert all(math.dist(p, pc.centre) >= 80.0 - 1e-9 for pc in (*convex, concave))


def test_contour_plate_closes_far_from_the_start():
    (chain,) = contour().chains
    assert chain[0] == chain[-1]
    xs = [p[0] for p in chain]
    assert min(xs) <= -100.0  # the start straight extends backwards past the tool


def test_insertion_geometry():
    world = insertion(tilt=math.radians(2), offset=1.0)
    assert world.hole_width == pytest.approx(30.1)
    assert world.hole_depth == 40.0
    assert world.friction == 0.1
    assert world.start.x == 1.0 and world.start.az == pytest.approx(math.radians(2))
    # the lowest corner of the tilted peg starts `gap` above the surface
    corner_y = max(y for _, y in world.tool.outline(world.start))
    assert world.mouth_y - corner_y == pytest.approx(5.0)
    (chain,) = world.chains
    xs_at_bottom = sorted(x for x, y in chain if y == pytest.approx(world.mouth_y + 40.0))
    assert xs_at_bottom == pytest.approx([-15.05, 15.05])
    assert (-15.05 - 1.5, world.mouth_y) in chain  # the chamfer starts 1.5 mm out
    assert world.depth(world.start) < 0


def test_world_parameters_are_validated():
    with pytest.raises(WorldError, match="no parameter `tilt`") as info:
        wall(tilt=1.0)
    assert "gap" in info.value.diagnostics[0].hint
    with pytest.raises(WorldError, match="unknown world `moon`"):
        build_world(WorldPlan(name="moon"))
    with pytest.raises(WorldError, match="gap"):
        wall(gap=-1.0)
    with pytest.raises(WorldError, match="peg_width"):
        insertion(peg_width=0.0)
    with pytest.raises(CtlError):  # a CtlError too, so the CLI shows it to a person
        contour(friction=-0.5)
    assert set(WORLD_PARAMS["insertion"]) >= {"tilt", "offset", "clearance", "peg_width", "depth", "chamfer"}


def test_a_plan_without_a_world_is_the_wall():
    assert build_world(WorldPlan()).name == "wall"


def test_stylus_dragged_along_the_contour_does_not_snag():
    # force control (PI, normal) with velocity tracking along the edge at 20 mm/s, pressing 10 N
    backend = PymunkBackend()
    backend.reset(BackendOptions(RobotPlan(), WorldPlan(name="contour")))
    world, T, c = backend.world, backend.period, 0.32
    phi, e_prev, samples = 0.0, 0.0, []
    for k in range(1400):
        st = backend.read()
        cp, sp = math.cos(phi), math.sin(phi)
        fn = -sp * st.wrench.fx + cp * st.wrench.fy
        e = 10.0 - fn
        vn = c * (8.3 * e + 0.75 * (e - e_prev) / T)
        e_prev = e
        moving = k > 50
        vt = 20.0 if moving else 0.0
        tx = cp * st.twist.vx + sp * st.twist.vy
        ty = -sp * st.twist.vx + cp * st.twist.vy
        w = math.atan2(ty, tx) if moving and tx * tx + ty * ty > 1.0 else 0.0
        backend.command(Twist(cp * vt - sp * vn, sp * vt + cp * vn, w))
        backend.step()
        phi += w * T
        if k > 100:
            samples.append((world.arc_length((st.pose.x, st.pose.y)), fn))
    s, f = np.array(samples).T
    assert s[-1] > 480.0  # well into the concave arc
    jumps = np.abs(np.diff(f))
    assert jumps.max() < 0.3  # no catching on the joints of the 1-degree pieces
    single_dips = [i for i in range(1, len(f) - 1) if f[i] < min(f[i - 1], f[i + 1]) - 0.1]
    assert not single_dips
    assert f.min() > 6.0 and f.max() < 14.0


def test_null_backend_integrates_the_command():
    backend = NullBackend()
    backend.reset(BackendOptions(RobotPlan(rate=100.0), None, extra={"wrench": (0.0, 5.0, 0.0)}))
    for _ in range(100):
        backend.command(Twist(10.0, 0.0, 0.1))
        backend.step()
    st = backend.read()
    assert st.t == pytest.approx(1.0)
    assert st.pose.x == pytest.approx(10.0) and st.pose.az == pytest.approx(0.1)
    assert st.wrench.fy == 5.0
    with pytest.raises(Exception, match="non-finite"):
        backend.command(Twist(math.nan, 0.0, 0.0))
    backend.close()
    backend.close()


def test_worlds_module_imports_neither_pymunk_nor_numpy():
    code = ("import sys, ctl_lang.backends, ctl_lang.backends.worlds as w; w.contour(); "
            "assert 'pymunk' not in sys.modules and 'numpy' not in sys.modules, sorted(sys.modules)")
    subprocess.run([sys.executable, "-c", code], check=True)
