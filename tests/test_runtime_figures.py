# test_runtime_figures.py - the runtime in the pymunk world against part II's predictions (via the plan)
import math
from pathlib import Path

import numpy as np
import pytest

pytest.importorskip("pymunk")

from ctl_lang.backends.pymunk_world import PymunkBackend  # noqa: E402
from ctl_lang.backends.worlds import build_world  # noqa: E402
from ctl_lang.check import check  # noqa: E402
from ctl_lang.compiler import lower  # noqa: E402
from ctl_lang.runtime import execute  # noqa: E402
from ctl_lang.syntax import parse  # noqa: E402

PROGRAMS = Path(__file__).resolve().parents[1] / "programs"


def compiled(name, overrides=None):
    path = PROGRAMS / name
    text = path.read_text(encoding="utf-8")
    return lower(check(parse(text, str(path)), text, str(path)), overrides or {})


def run(plan):
    return execute(plan, PymunkBackend())


# ---- contour (paper §5.2, eq. 25) --------------------------------------------------------------

@pytest.fixture(scope="module", params=[10, 20], ids=["10mm/s", "20mm/s"])
def contour(request):
    plan = compiled("contour.ctl", {"speed": f"{request.param} mm/s"})
    result = run(plan)
    world = build_world(plan.world)
    tr = result.trace
    follow = tr["move"] == 1
    s = np.array([world.arc_length(p) for p in zip(tr["x"][follow], tr["y"][follow])])
    joins = np.array([p.s0 for p in world.pieces[1:]])
    away = np.min(np.abs(s[:, None] - joins[None, :]), axis=1) > 40.0  # settled, 40 mm past a join
    kinds = np.array([world.piece_at(v) for v in s])
    error = tr["sp_y"][follow] - tr["fy"][follow]
    return plan, result, world, s, kinds, away, error, tr["fy"][follow]


def test_contour_completes_the_edge_without_losing_contact(contour):
    plan, result, world, s, kinds, away, error, fy = contour
    assert result.outcome == "done"
    assert result.moves[-1].fired_text == "distance > 1100 mm"
    last_arc = world.pieces[-2]
    assert s[-1] > last_arc.s0 + last_arc.length + 100.0  # all three arcs and well into the last line
    assert fy.min() > 5.0  # never near losing contact (the program fails below 0.5 N)


def test_contour_force_error_on_the_arcs_matches_eq_25(contour):
    plan, result, world, s, kinds, away, error, fy = contour
    predicted = plan.sequence[1].directions["y"].predictions["arc_force_error"]
    f, tr_law = plan.sequence[1].directions["y"], plan.sequence[1].directions["az"].law
    v = plan.sequence[1].directions["x"].setpoint
    assert predicted == pytest.approx(v * v / (80.0 * f.K_vx * tr_law.ki))
    convex = np.mean(error[(kinds == "convex") & away])
    concave = np.mean(error[(kinds == "concave") & away])
    assert convex > 0 > concave  # pressing less on a convex arc, more on a concave one
    # each arc within 20 %; the excess over eq. (25) is the position loop's lag 2*zeta/omega in
    # the turning frame (about +14 % with ki = 1 /s), see the README, "Measured"
    for measured in (convex, -concave):
        assert measured == pytest.approx(predicted, rel=0.20)


def test_contour_force_error_on_the_straight_parts_is_small(contour):
    plan, result, world, s, kinds, away, error, fy = contour
    straight = (kinds == "straight") & away
    assert straight.sum() > 100
    assert abs(np.mean(error[straight])) < 0.1


# ---- wall approach (paper §3.1, Fig. 10) --------------------------------------------------------

def test_wall_approach_speed_and_collision_overshoot():
    plan = compiled("wall_approach.ctl")
    result = run(plan)
    assert result.outcome == "done"
    y = plan.sequence[0].directions["y"]
    assert y.law.designed and y.law.type == "PI"
    tr = result.trace
    free = tr["move"] == 0
    t_contact = tr["t"][free][-1]
    # the 0.2 s before the stylus touches (the last ticks of the move already see the impact)
    before = free & (tr["t"] > t_contact - 0.26) & (tr["t"] < t_contact - 0.05)
    assert np.mean(tr["mvy"][before]) == pytest.approx(y.approach_speed, rel=0.05)
    collision = (tr["move"] == 1)
    overshoot = tr["fy"][collision].max() / y.setpoint - 1.0
    assert 0.0 < overshoot <= 0.25
    step = tr["move"] == 2
    assert tr["fy"][step][-1] == pytest.approx(2 * y.setpoint, rel=0.01)


# ---- moving wall (paper §3.2, eq. 16, 17; §3.5) --------------------------------------------------

def steady_error(result, plan):
    tr = result.trace
    late = tr["t"] > tr["t"][-1] - 3.0
    return np.mean(plan.sequence[0].directions["y"].setpoint - tr["fy"][late])


def test_moving_wall_steady_error_is_v0_over_k_vx():
    plan = compiled("moving_wall.ctl")
    result = run(plan)
    assert result.outcome == "done"
    v0 = plan.world.params["velocity"]
    y = plan.sequence[0].directions["y"]
    assert steady_error(result, plan) == pytest.approx(v0 / y.K_vx, rel=0.10)


def test_moving_wall_feedforward_removes_the_error():
    plan = compiled("moving_wall_ff.ctl")
    result = run(plan)
    assert result.outcome == "done"
    assert abs(steady_error(result, plan)) < 0.3


def test_moving_wall_contact_is_lost_above_k_vx_times_f_d():
    base = compiled("moving_wall.ctl")
    y = base.sequence[0].directions["y"]
    limit = y.K_vx * y.setpoint  # eq. (17)
    slow = run(compiled("moving_wall.ctl", {"wall_speed": f"{0.9 * limit} mm/s"}))
    fast = run(compiled("moving_wall.ctl", {"wall_speed": f"{1.1 * limit} mm/s"}))
    assert slow.outcome == "done"
    assert fast.outcome == "fail" and fast.message == "lost contact"


# ---- insertion (paper §5.3) -----------------------------------------------------------------------

@pytest.mark.parametrize("offset", [0.0, 1.0], ids=["offset0", "offset1mm"])
def test_insertion_reaches_full_depth_for_every_tilt(offset):
    plan = compiled("peg_in_hole.ctl")
    world = build_world(plan.world)
    outcomes = {}
    for tilt in range(-3, 4):
        plan.world.params.update(tilt=math.radians(tilt), offset=offset)
        result = run(plan)
        outcomes[tilt] = (result.outcome, result.message)
        if result.outcome == "done":
            final = result.moves[-1].final
            assert final["y"] - world.mouth_y >= 38.0
            assert result.trace["fy"].max() < 40.0  # never jammed
    assert all(o == "done" for o, _ in outcomes.values()), outcomes


# ---- the picture ----------------------------------------------------------------------------------

def test_plot_of_a_run_is_a_png(tmp_path):
    from ctl_lang.runtime.plot import plot_run
    plan = compiled("peg_in_hole.ctl")
    result = run(plan)
    path = plot_run(result, str(tmp_path / "run.png"), plan=plan)
    data = Path(path).read_bytes()
    assert data[:8] == b"\x89PNG\r\n\x1a\n" and len(data) > 20_000
