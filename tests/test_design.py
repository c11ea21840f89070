# test_design.py - the design rules and predictions against the numbers of part II
from pathlib import Path

import numpy as np
import pytest

from ctl_lang.check import check
from ctl_lang.compiler import lower
from ctl_lang.compiler import design, predict, stability
from ctl_lang.syntax import parse

WP, ZP = 11.0, 0.75  # the paper's position loop (§5)
ROOT = Path(__file__).resolve().parents[1]


def plan_of(text: str):
    return lower(check(parse(text, "t.ctl"), text, "t.ctl"))


ONE_DIR = """
world wall
robot {{ {robot} }}
frame f {{ origin at tool  orientation fixed to tool }}
move compliantly in f {{
    x: velocity 0 mm/s
    y: force {force} {law}
    az: velocity 0 rad/s
}} until time > 1 s
"""


def y_of(robot="", force="15 N", law=""):
    plan = plan_of(ONE_DIR.format(robot=robot, force=force, law=law))
    return plan.sequence[0].directions["y"]


# ---- paper numbers -----------------------------------------------------------------------

def test_K_vx_of_the_contour_PI_is_2_65():
    # §5.2: PI kfp 0.75, kfi 8.3 /s, compliance 0.32 mm/N -> (K_vx)_f = 2.65 mm/(s*N)
    y = y_of("compliance 0.32 mm/N", "10 N", "using PI(kp = 0.75, ki = 8.3 /s)")
    assert y.K_vx == pytest.approx(2.65, rel=0.005)
    assert y.law.designed is False and (y.law.kp, y.law.ki) == (0.75, 8.3)


@pytest.mark.parametrize("speed, paper", [(10.0, 0.47), (20.0, 1.9)])
def test_contour_arc_force_error(speed, paper):
    # eq. (25) with r = 80 mm, K_f = 2.656, K_tr = 1 /s. The paper prints 0.47 N and 1.93 N; since
    # the error grows with v², the second must be 4 x the first (1.88 N), so 1.93 is a rounding
    # slip of the paper and we hold 1.9 N.
    text = (ROOT / "programs" / "contour.ctl").read_text().replace("param speed = 10 mm/s", f"param speed = {speed} mm/s")
    plan = plan_of(text)
    contour = plan.sequence[1].predictions["contour"]
    assert contour["radius"] == 80.0
    assert contour["arc_force_error"] == pytest.approx(paper, rel=0.01)
    assert plan.sequence[1].directions["y"].predictions["arc_force_error"] == contour["arc_force_error"]


def test_arc_error_scales_with_speed_squared():
    e10 = predict.arc_force_error(10, 80, 2.656, 1.0)
    e20 = predict.arc_force_error(20, 80, 2.656, 1.0)
    assert e20 / e10 == pytest.approx(4.0)
    # contact is lost on the arc where the error reaches the setpoint
    v = predict.arc_contact_loss_speed(10.0, 80, 2.656, 1.0)
    assert predict.arc_force_error(v, 80, 2.656, 1.0) == pytest.approx(10.0)


def test_approach_speed_for_15_N_with_3_N_per_mm():
    # §5.1: k0 about 3 N/mm, F_d = 15 N, designed PI -> approach at 56 mm/s (eq. 15)
    y = y_of("compliance 1 mm / 3 N", "15 N", "using PI")
    assert y.law.designed and (y.law.kp, y.law.ki) == (1.0, WP)
    assert 55.0 <= y.approach_speed <= 56.0
    assert y.predictions["approach_speed"] == y.approach_speed
    assert y.predictions["contact_loss_speed"] == pytest.approx(y.approach_speed)  # eq. (17)


def test_default_force_law_is_the_designed_PI():
    y = y_of("compliance 0.32 mm/N", "10 N", "")
    assert (y.law.type, y.law.kp, y.law.ki, y.law.designed) == ("PI", 1.0, WP, True)
    assert y.K_vx == pytest.approx(0.32 * WP)  # eq. (14)


# ---- design rules ------------------------------------------------------------------------

def test_I_design_is_half_the_position_loop_bandwidth():
    law = design.design_force_law(design.LawSpec("I", {}), WP, ZP)
    assert law.ki == pytest.approx(0.5 * WP) and law.kp == 0.0  # eq. (9)
    assert design.K_vx_force(law, 0.32) == pytest.approx(0.5 * 0.32 * WP)  # eq. (10)


def test_speed_scales_designed_gains_only():
    scaled = design.design_force_law(design.LawSpec("PI", {"speed": 0.71}), WP, ZP)
    assert (scaled.kp, scaled.ki) == pytest.approx((0.71, 0.71 * WP))
    y = y_of("", "10 N", "using PI(speed = 50 %)")
    assert (y.law.kp, y.law.ki, y.law.speed) == pytest.approx((0.5, 5.5, 0.5))
    explicit = design.design_force_law(design.LawSpec("PI", {"kp": 0.75, "ki": 8.3, "speed": 0.5}), WP, ZP)
    assert (explicit.kp, explicit.ki) == (0.75, 8.3)


def test_one_written_PI_gain_sets_the_other_by_the_break_frequency():
    law = design.design_force_law(design.LawSpec("PI", {"ki": 5.5}), WP, ZP)
    assert law.kp == pytest.approx(5.5 / WP)  # eq. (12): ki / kp = wp
    law = design.design_force_law(design.LawSpec("PI", {"kp": 0.5}), WP, ZP)
    assert law.ki == pytest.approx(0.5 * WP)


def test_design_follows_the_robot_position_loop():
    y = y_of("position_loop omega = 20 rad/s, zeta = 0.8", "10 N", "using I")
    assert y.law.ki == pytest.approx(10.0)


def test_tracking_laws_default_to_one_per_second():
    law = design.design_tracking_law(None, WP)
    assert (law.type, law.ki, law.kp) == ("I", 1.0, 0.0)
    assert design.K_vx_tracking(law) == 1.0
    pi = design.design_tracking_law(design.LawSpec("PI", {}), WP)
    assert pi.ki == 1.0 and pi.kp == pytest.approx(1.0 / WP)


def test_state_feedback_places_the_recorded_poles():
    signal = pytest.importorskip("scipy.signal")
    law = design.design_force_law(design.LawSpec("state_feedback", {}), WP, ZP)
    poles = design.state_feedback_poles(WP, ZP)
    A, B = design.plant_phase_variable(WP, ZP)
    K = signal.place_poles(np.array(A), np.array(B), poles).gain_matrix[0]
    assert law.gains == pytest.approx(tuple(K), rel=1e-9)
    assert sorted(law.poles, key=lambda p: (p.real, p.imag)) == pytest.approx(
        sorted(poles, key=lambda p: (p.real, p.imag)), abs=1e-9)
    closed = np.linalg.eigvals(np.array(A) - np.array(B) @ K[None, :])
    assert sorted(closed, key=lambda p: (p.real, p.imag)) == pytest.approx(
        sorted(poles, key=lambda p: (p.real, p.imag)), abs=1e-9)
    # the poles sit relative to the position loop: one at -wp, a pair of the loop's damping
    assert min(abs(p) for p in law.poles) == pytest.approx(WP)
    assert law.ki == law.gains[0]
    assert design.K_vx_force(law, 0.32) == pytest.approx(0.32 * law.gains[0])


def test_state_feedback_in_a_program_is_stable_and_recorded():
    y = y_of("", "10 N", "using state_feedback")
    assert y.law.type == "state_feedback" and len(y.law.poles) == 3
    assert y.predictions["stability"]["stable"]
    out = y.law.to_json()
    assert len(out["gains"]) == 3 and len(out["poles"]) == 3


def test_I_is_about_half_as_fast_as_PI():
    # §5.1: the designed PI is as fast as the position loop (90 % rise 0.254 s for h(s)), the
    # designed I about half as fast: it overshoots, so compare when each settles within 2 %
    model = stability.LoopModel(WP, ZP, 0.02)
    assert stability.rise_time("PI", (1.0, WP), model) == pytest.approx(0.254, rel=0.03)

    def settle(law, gains):
        y = stability.step_response(law, gains, model, seconds=4.0)
        return (np.nonzero(np.abs(y - 1.0) > 0.02)[0][-1] + 1) * 0.02

    assert 1.6 < settle("I", (0.5 * WP,)) / settle("PI", (1.0, WP)) < 2.6


def test_limit_cycle_bound_with_a_resolution():
    y = y_of("compliance 0.32 mm/N  resolution 0.01 mm", "10 N", "")
    assert y.predictions["limit_cycle_bound"] == pytest.approx(0.01 / 0.32)  # eq. (21): k0 dx
    assert "limit_cycle_bound" not in y_of("", "10 N", "").predictions


def test_moving_wall_force_error_and_contact_loss():
    text = ONE_DIR.format(robot="compliance 0.32 mm/N", force="10 N", law="").replace(
        "world wall", "world wall { velocity = 20 mm/s }")
    y = plan_of(text).sequence[0].directions["y"]
    assert y.predictions["moving_world_force_error"] == pytest.approx(20 / (0.32 * WP))  # eq. (16)
    fast = text.replace("20 mm/s", "50 mm/s")
    warnings = plan_of(fast).warnings
    assert any("contact will be lost" in w.message for w in warnings)  # 50 > K_vx F_d = 35.2 (eq. 17)
    assert not any("contact will be lost" in w.message for w in plan_of(text).warnings)
