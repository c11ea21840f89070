# test_world_files.py - user worlds from TOML: the example file, the format, and the error messages
import math
from pathlib import Path

import pytest

from ctl_lang.backends import BackendError, BackendOptions, Twist
from ctl_lang.backends.pymunk_world import PymunkBackend
from ctl_lang.backends.worlds import WorldError, build_world, load_world_file
from ctl_lang.compiler.plan import RobotPlan, WorldPlan
from ctl_lang.errors import CtlError

PROGRAMS = Path(__file__).resolve().parent.parent / "programs"


def write(tmp_path, text, name="w.toml"):
    path = tmp_path / name
    path.write_text(text)
    return str(path)


def test_example_step_world_loads_and_runs():
    backend = PymunkBackend()
    # resolved against the program's folder, as `world "worlds/step.toml"` in programs/x.ctl
    backend.reset(BackendOptions(RobotPlan(), WorldPlan(path="worlds/step.toml", params={"friction": 0.2}),
                                 base_dir=str(PROGRAMS)))
    world = backend.world
    assert world.name == "step" and world.friction == 0.2
    assert world.start.az == 0.0 and world.tool.kind == "circle" and world.tool.radius == 2.5
    for _ in range(100):  # press on the surface 5 mm ahead
        backend.command(Twist(0.0, 10.0, 0.0))
        backend.step()
    st = backend.read()
    assert st.pose.y == pytest.approx(5.0, abs=0.02)
    assert st.wrench.fy > 10.0


def test_the_step_surface_is_smooth_and_rises_towards_the_tool():
    world = load_world_file(str(PROGRAMS / "worlds" / "step.toml"))
    path = max(world.chains, key=len)
    heading = [math.atan2(b[1] - a[1], b[0] - a[0]) for a, b in zip(path, path[1:])]
    assert max(abs(h2 - h1) for h1, h2 in zip(heading, heading[1:])) <= math.radians(1.0) + 1e-9
    assert path[0][1] - path[-1][1] == pytest.approx(2 * 20 * (1 - math.cos(math.radians(30))) + 10.0)


def test_every_piece_kind(tmp_path):
    path = write(tmp_path, """
name = "all"
[params]
friction = 0.3
velocity = "1 cm/s"
[start]
x = "1 cm"
az = "90 deg"
[tool]
shape = "box"
width = 10
length = 40
rounding = 0.1
[[segment]]
a = [0, 0]
b = [10, 0]
[[polyline]]
points = [[0, 10], [10, 10], [10, 20]]
closed = true
[[arc]]
center = [0, 0]
radius = 5
start = "0 deg"
end = "-90 deg"
[[box]]
center = [50, 50]
size = [10, 20]
angle = "45 deg"
[[polygon]]
points = [[0, 100], [10, 100], [5, 90], [0, 95]]
[[path]]
start = [0, 200]
steps = [{ line = 10 }, { arc = 5, turn = "180 deg" }]
""")
    world = load_world_file(path, {"friction": 0.5})
    assert world.friction == 0.5 and world.velocity == 10.0  # the world statement wins
    assert world.start.x == 10.0 and world.start.az == pytest.approx(math.pi / 2)
    assert world.approach_axis == pytest.approx((-1.0, 0.0))
    assert world.tool.kind == "polygon" and len(world.tool.points) == 4
    assert len(world.chains) == 6
    arc = world.chains[2]
    assert arc[0] == pytest.approx((5.0, 0.0)) and arc[-1] == pytest.approx((0.0, -5.0), abs=1e-12)
    assert len(arc) == 91  # clockwise, 1 degree pieces
    box = world.chains[3]
    assert box[0] == box[-1] and len(box) == 5
    turtle = world.chains[5]
    assert turtle[-1] == pytest.approx((10.0, 210.0))
    backend = PymunkBackend()
    backend.reset(BackendOptions(RobotPlan(), WorldPlan(path=path)))
    backend.command(Twist(0.0, 0.0, 0.0))
    backend.step()
    assert backend.workpiece_offset() == pytest.approx((-0.2, 0.0), abs=1e-9)  # along start +y


@pytest.mark.parametrize("text, message, line", [
    ("[[segment]]\na = [0, 0]\nb = [1, \n", "not valid TOML", 3),
    ("[[segment]]\na = [0, 0]\nb = [10, 0]\nc = 3\n", "unknown key `c`", 4),
    ("[[arc]]\ncenter = [0, 0]\nradius = -5\nstart = 0\nend = 1\n", "`radius` in [[arc]] #1 must be > 0", 3),
    ("[[arc]]\ncenter = [0, 0]\nstart = 0\nend = 1\n", "[[arc]] #1 needs `radius`", 1),
    ("[[segment]]\na = [0, 0]\nb = [10, 0]\n[[segment]]\na = [0, 0]\nb = \"far\"\n", "must be a point", 6),
    ("[start]\naz = \"3 mm\"\n[[segment]]\na = [0, 0]\nb = [1, 0]\n", "must be an angle", 2),
    ("[start]\naz = \"3 furlongs\"\n[[segment]]\na = [0, 0]\nb = [1, 0]\n", "unknown unit", 2),
    ("[tool]\nshape = \"polygon\"\npoints = [[0, 0], [10, 0], [5, 1], [5, 10]]\n[[segment]]\na = [0, 0]\nb = [1, 0]\n",
     "must be convex", 3),
    ("[tool]\nshape = \"star\"\n[[segment]]\na = [0, 0]\nb = [1, 0]\n", "unknown tool shape", 2),
    ("name = \"empty\"\n", "no workpiece", 0),
    ("[segment]\na = [0, 0]\nb = [1, 0]\n", "write `[[segment]]`", 1),
    ("[params]\ntilt = 1\n[[segment]]\na = [0, 0]\nb = [1, 0]\n", "unknown key `tilt`", 2),
    ("[[path]]\nstart = [0, 0]\nsteps = [{ line = 10 }, { jump = 3 }]\n", "each step is", 3),
])
def test_broken_world_files_say_where_and_what(tmp_path, text, message, line):
    path = write(tmp_path, text, "broken.toml")
    with pytest.raises(WorldError) as info:
        load_world_file(path)
    err = info.value
    assert isinstance(err, CtlError) and isinstance(err, BackendError)
    d = err.diagnostics[0]
    assert d.file == path
    assert message in d.message
    assert d.line == line
    rendered = err.render()
    assert rendered.startswith(f"{path}:{line}:" if line else f"{path}: ")


def test_missing_world_file(tmp_path):
    with pytest.raises(WorldError, match="no such world file"):
        build_world(WorldPlan(path="nowhere.toml"), base_dir=str(tmp_path))


def test_a_straight_edge_of_many_short_segments_becomes_one_segment(tmp_path):
    """A world file may list a straight edge as thousands of short segments; they are joined
    into one (pymunk's index of static shapes degrades when they lie on one line: 100,000 took
    82 s to add), and the tool meets the same edge."""
    n = 20_000
    pieces = "".join(f"[[segment]]\na = [{-0.01 * n + 0.02 * i:.3f}, 5.0]\nb = [{-0.01 * n + 0.02 * (i + 1):.3f}, 5.0]\n"
                     for i in range(n))
    many = write(tmp_path, 'name = "many"\n' + pieces, "many.toml")
    one = write(tmp_path, f'name = "one"\n[[segment]]\na = [{-0.01 * n:.3f}, 5.0]\nb = [{0.01 * n:.3f}, 5.0]\n',
                "one.toml")
    readings = []
    for path in (many, one):
        backend = PymunkBackend()
        backend.reset(BackendOptions(RobotPlan(), WorldPlan(path=path)))
        assert len([s for s in backend._space.shapes if s.body is backend._space.static_body]) == 1
        for _ in range(100):
            backend.command(Twist(0.0, 10.0, 0.0))
            backend.step()
        readings.append(backend.read())
    assert readings[0].wrench.fy == pytest.approx(readings[1].wrench.fy, rel=1e-9) and readings[0].wrench.fy > 10.0
