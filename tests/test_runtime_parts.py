# test_runtime_parts.py - the runtime's pieces on their own: laws, estimators, conditions, trace
import math

import pytest

from ctl_lang.compiler.plan import LawPlan, UntilPlan
from ctl_lang.runtime import conditions as C
from ctl_lang.runtime.laws import ILaw, PILaw, StateFeedbackLaw, make_force_law, make_track_law
from ctl_lang.runtime.trace import COLUMNS, NUMERIC_COLUMNS, TraceWriter, read_csv
from ctl_lang.runtime.tracking import ForceEstimator, VelocityEstimator, make_estimator

from runtime_fakes import cond

T = 0.02


# ---- laws (docs/laws.md) --------------------------------------------------------------------

def test_pi_velocity_form_matches_the_position_form():
    """Summing the PI's velocity over the ticks gives c*(-kp*(F - F_0) + ki*sum(e*T)) — paper
    eq. (11) with the proportional term on the measured force (setpoint weight 0, docs/laws.md)."""
    c, kp, ki = 0.32, 0.75, 8.3
    law = PILaw(kp, ki, c, T)
    forces = [0.0, 2.0, 5.0, 5.0, 11.0, 10.0, 7.5]
    position = 0.0
    for k, F in enumerate(forces):
        position += law.update(10.0 - F, F) * T
        integral = sum(10.0 - f for f in forces[: k + 1]) * T
        expected = c * (-kp * (F - forces[0]) + ki * integral)
        assert position == pytest.approx(expected, rel=1e-12, abs=1e-12)


def test_pi_setpoint_step_gives_no_kick_and_the_history_carries():
    fresh = PILaw(1.0, 11.0, 0.32, T)
    fresh.carry_from(None, 10.0, 0.0)
    # a setpoint step of 10 N: only the integral term acts (no c*kp*dF/T velocity spike)
    assert fresh.update(10.0, 0.0) == pytest.approx(0.32 * 11.0 * 10.0)
    fresh.update(8.0, 2.0)
    carried = PILaw(1.0, 11.0, 0.32, T)
    carried.carry_from(fresh, 0.0, 0.0)  # the previous move controlled this direction in force
    # the measured force went on from 2 N to 3 N: the P term sees that change, not the setpoint
    assert carried.update(12.0, 3.0) == pytest.approx(0.32 * (11.0 * 12.0 - 1.0 * (3.0 - 2.0) / T))
    restarted = PILaw(1.0, 11.0, 0.32, T)
    restarted.carry_from(None, 0.0, 0.0)  # a fresh history: F_{k-1} = F_k, no derivative kick
    assert restarted.update(5.0, 7.0) == pytest.approx(0.32 * 11.0 * 5.0)


def test_i_law_and_its_k_vx():
    law = make_force_law(LawPlan("I", ki=5.5), 0.32, T)
    assert isinstance(law, ILaw)
    # with no contact (F = 0) the output is the approach speed K_vx*F_d, paper eq. (15)
    assert law.update(10.0, 0.0) == pytest.approx(0.32 * 5.5 * 10.0)


def test_state_feedback_uses_backward_differences_of_the_measured_force():
    g1, g2, g3 = 11.0, 0.5, 0.01
    law = make_force_law(LawPlan("state_feedback", kp=g2, ki=g1, gains=(g1, g2, g3)), 0.32, T)
    assert isinstance(law, StateFeedbackLaw)
    forces = [0.0, 1.0, 3.0, 4.0]
    outs = [law.update(10.0 - F, F) for F in forces]
    assert outs[0] == pytest.approx(0.32 * g1 * 10.0)  # first tick: F_{k-1} = F_{k-2} = F_k
    F0, F1, F2 = forces[3], forces[2], forces[1]
    expected = 0.32 * (g1 * (10.0 - F0) - g2 * (F0 - F1) / T - g3 * (F0 - 2 * F1 + F2) / T ** 2)
    assert outs[3] == pytest.approx(expected)


def test_tracking_law_has_no_compliance():
    assert make_track_law(LawPlan("I", ki=1.0), T).update(0.1, 0.0) == pytest.approx(0.1)
    pi = make_track_law(LawPlan("PI", kp=0.2, ki=2.0), T)
    assert pi.update(0.1, 0.0) == pytest.approx(0.2 * 0.1 / T + 2.0 * 0.1)
    assert make_track_law(None, T).update(0.3, 0.0) == pytest.approx(0.3)


# ---- tracking estimators (DESIGN.md §4) -------------------------------------------------------

def test_velocity_estimate_is_the_angle_of_motion_in_the_task_frame():
    est = VelocityEstimator((1.0, 0.0), 0.5)
    theta = math.radians(7.0)
    assert est.estimate(0, 0, 10 * math.cos(theta), 10 * math.sin(theta)) == pytest.approx(theta)
    assert est.estimate(0, 0, 0.1, 0.3) == 0.0  # too slow: the estimate is held at zero
    assert est.estimate(0, 0, -10.0, 1.0) == 0.0  # moving backwards: undefined


def test_force_estimate_is_the_angle_of_the_contact_normal():
    est = ForceEstimator((0.0, 1.0), 0.5)
    theta = math.radians(-4.0)
    # the normal turned by theta from +y: f = F*(-sin, cos)
    assert est.estimate(-10 * math.sin(theta), 10 * math.cos(theta), 0, 0) == pytest.approx(theta)
    assert est.estimate(0.2, 0.1, 0, 0) == 0.0  # no contact


def test_estimators_follow_which_directions_are_velocity_and_force():
    # y is the velocity direction moving along -y, x the force direction pressing along +x
    modes = {"x": "force", "y": "velocity", "az": "track"}
    est_v = make_estimator("velocity", modes, {"x": 10.0, "y": -5.0})
    theta = math.radians(3.0)
    # the tangent -y turned counter-clockwise by theta: (sin, -cos)
    assert est_v.estimate(0, 0, 5 * math.sin(theta), -5 * math.cos(theta)) == pytest.approx(theta)
    est_f = make_estimator("force", modes, {"x": 10.0, "y": -5.0})
    assert est_f.estimate(10 * math.cos(theta), 10 * math.sin(theta), 0, 0) == pytest.approx(theta)


# ---- conditions ------------------------------------------------------------------------------

def _until(*items):
    out = []
    for k, (text, outcome) in enumerate(items):
        node, duration = cond(text)
        out.append(UntilPlan(10 + k, 1, node, duration, outcome))
    return out


def test_condition_shapes_and_boolean_operators():
    S = [0.0] * C.N_SLOTS
    check = C.compile_cond(cond("y force > 8 N and not (x velocity < -1 mm/s or time >= 2 s)")[0], S)
    S[C.SLOT_FORCE["y"]] = 9.0
    assert check()
    S[C.SLOT_TIME] = 2.0
    assert not check()
    mirrored = C.compile_cond(cond("5 mm < y displacement")[0], S)
    S[C.SLOT_DISPLACEMENT["y"]] = 6.0
    assert mirrored()
    arithmetic = C.compile_cond(cond("abs(x force) + 1 N > 2 * az force")[0], S)
    S[C.SLOT_FORCE["x"]], S[C.SLOT_FORCE["az"]] = -3.0, 1.9
    assert arithmetic()
    S[C.SLOT_FORCE["az"]] = 2.1
    assert not arithmetic()


def test_for_timer_needs_the_condition_to_hold_without_a_break():
    S = [0.0] * C.N_SLOTS
    until = C.UntilSet(_until(("y force > 8 N for 0.2 s", "next")), S)
    fired_at = None
    forces = [9.0] * 5 + [7.0] + [9.0] * 20
    for k, F in enumerate(forces):
        S[C.SLOT_TIME] = k * T
        S[C.SLOT_FORCE["y"]] = F
        if until.check() >= 0:
            fired_at = k
            break
    assert fired_at == 6 + 10  # true again from tick 6; 0.2 s = 10 periods later


def test_first_line_in_source_order_wins():
    S = [0.0] * C.N_SLOTS
    S[C.SLOT_DISTANCE] = 2000.0
    S[C.SLOT_FORCE["y"]] = 0.0
    until = C.UntilSet(_until(("y force < 0.5 N", "fail"), ("distance > 1100 mm", "done")), S)
    assert until.check() == 0


def test_unknown_measurement_is_refused():
    with pytest.raises(ValueError, match="no measurement"):
        C.slot_of("z", "force")


# ---- trace -----------------------------------------------------------------------------------

def test_trace_streams_blocks_and_reads_back(tmp_path, monkeypatch):
    import ctl_lang.runtime.trace as trace_mod
    monkeypatch.setattr(trace_mod, "BLOCK", 7)
    path = str(tmp_path / "t.csv")
    writer = TraceWriter(path)
    n = len(NUMERIC_COLUMNS)
    for k in range(20):
        writer.append(tuple(float(k + i) for i in range(n)))
        if k == 8:
            writer.mark("next@12")
        if k == 14:  # two blocks are on disk already
            with open(path) as f:
                assert len(f.read().splitlines()) == 1 + 14
    writer.mark("done@13")
    trace = writer.finish()
    assert len(trace) == 20 and trace["fy"][3] == 3.0 + NUMERIC_COLUMNS.index("fy")
    back = read_csv(path)
    assert back.marks == {8: "next@12", 19: "done@13"}
    assert (back.data == trace.data).all()
    with open(path) as f:
        assert f.readline().strip().split(",") == list(COLUMNS)
