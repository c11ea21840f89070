# test_stability.py - the discrete-time external loop: the paper's verdicts, margins, errors
import numpy as np
import pytest

from ctl_lang.check import check
from ctl_lang.compiler import lower
from ctl_lang.compiler import stability
from ctl_lang.errors import CtlSemanticError
from ctl_lang.syntax import parse

PAPER = stability.LoopModel(omega=11.0, zeta=0.75, period=1 / 50)  # no computation delay (§5)
# what the compiler analyses by default: the same loop with the world's damper (docs/laws.md)
DAMPED = stability.LoopModel(omega=11.0, zeta=0.75, period=1 / 50, damping=0.0056)


def plan_of(text: str):
    return lower(check(parse(text, "t.ctl"), text, "t.ctl"))


PROGRAM = """world wall
robot {{ rate {rate} }}
frame f {{ origin at tool  orientation tracked }}
move compliantly in f {{
    x: velocity 10 mm/s
    y: force 10 N using {law}
    az: track on velocity using {track}
}} until time > 1 s
"""


@pytest.mark.parametrize("law, gains", [("PI", (1.0, 11.0)), ("PI", (0.75, 8.3)), ("I", (5.5,))])
def test_the_paper_designs_are_stable_at_50_Hz(law, gains):
    result = stability.analyse(law, gains, PAPER)
    assert result.stable and result.spectral_radius < 1
    assert not result.nearly_unstable
    assert result.gain_margin > stability.NEARLY_UNSTABLE_MARGIN


def test_PI_ki_60_is_unstable_at_50_Hz():
    result = stability.analyse("PI", (1.0, 60.0), PAPER)
    assert not result.stable and result.spectral_radius > 1
    assert 0 < result.gain_margin < 1
    # the margin is the boundary: just below it stable, just above it not
    m = result.gain_margin
    assert stability.spectral_radius("PI", (0.99 * m, 0.99 * 60 * m), PAPER) < 1
    assert stability.spectral_radius("PI", (1.02 * m, 1.02 * 60 * m), PAPER) > 1


def test_unstable_law_is_an_error_with_its_position_and_the_largest_stable_gain():
    text = PROGRAM.format(rate="50 Hz", law="PI(kp = 1, ki = 60 /s)", track="I")
    with pytest.raises(CtlSemanticError) as info:
        plan_of(text)
    (diag,) = info.value.diagnostics
    assert (diag.line, diag.col) == (6, 19)  # the `using PI(...)` of line 6
    assert "unstable at 50 Hz" in diag.message and "y" in diag.message
    margin = stability.gain_margin("PI", (1.0, 60.0), DAMPED)
    assert f"ki {60 * margin:.4g} /s" in diag.hint and f"{margin:.0%}" in diag.hint
    assert "t.ctl:6:19" in info.value.render(text)


def test_a_faster_rate_makes_the_same_law_stable():
    # a large proportional gain moves the setpoint by c*kp*dF per tick: too much at 50 Hz
    # (kp 40: with the compliance's damper in the loop kp 15 is still stable at 50 Hz)
    text = PROGRAM.format(rate="500 Hz", law="PI(kp = 40, ki = 11 /s)", track="I")
    assert plan_of(text).sequence[0].directions["y"].predictions["stability"]["stable"]
    with pytest.raises(CtlSemanticError):
        plan_of(PROGRAM.format(rate="50 Hz", law="PI(kp = 40, ki = 11 /s)", track="I"))


def test_nearly_unstable_is_a_warning():
    # I with 2.4 times the designed gain: stable, but within 30 % of the limit (2ζωp = 16.5 /s)
    result = stability.analyse("I", (13.0,), PAPER)
    assert result.stable and result.nearly_unstable
    plan = plan_of(PROGRAM.format(rate="50 Hz", law="I(ki = 13 /s)", track="I"))
    (w,) = [w for w in plan.warnings if "nearly unstable" in w.message]
    assert (w.line, w.col) == (6, 19)
    assert "speed" in w.hint


def test_tracking_loops_are_checked_too():
    # the frame's angle loop: phi += T*ki*theta, unstable beyond ki = 2/T (100 /s at 50 Hz)
    with pytest.raises(CtlSemanticError) as info:
        plan_of(PROGRAM.format(rate="50 Hz", law="PI", track="I(ki = 120 /s)"))
    assert "tracking law of `az`" in info.value.diagnostics[0].message
    assert info.value.diagnostics[0].line == 7
    ok = plan_of(PROGRAM.format(rate="50 Hz", law="PI", track="I(ki = 1 /s)"))
    assert ok.sequence[0].directions["az"].predictions["stability"]["gain_margin"] > 10


def test_all_unstable_laws_are_reported_at_once():
    text = PROGRAM.format(rate="50 Hz", law="PI(kp = 1, ki = 60 /s)", track="I(ki = 120 /s)")
    with pytest.raises(CtlSemanticError) as info:
        plan_of(text)
    assert [d.line for d in info.value.diagnostics] == [6, 7]


def test_the_delay_costs_margin():
    one_tick = stability.LoopModel(11.0, 0.75, 0.02, 1)
    with_delay = stability.gain_margin("PI", (1.0, 11.0), one_tick)
    assert stability.gain_margin("PI", (1.0, 11.0), PAPER) > with_delay > 1.5


def test_the_paper_verdicts_and_margins():
    # docs/laws.md: gain margins at 50 Hz with the position setpoint held over the period
    assert stability.gain_margin("PI", (1.0, 11.0), PAPER) == pytest.approx(5.71, abs=0.01)
    assert stability.gain_margin("PI", (0.75, 8.3), PAPER) == pytest.approx(7.56, abs=0.01)
    assert stability.gain_margin("I", (5.5,), PAPER) == pytest.approx(3.0, abs=0.01)
    assert stability.gain_margin("PI", (1.0, 60.0), PAPER) == pytest.approx(0.364, abs=0.005)
    # I: the hold's half-period lag and the accumulator's half-period lead cancel, so the
    # critical gain is the continuous one, 2*zeta*omega_p
    assert stability.gain_margin("I", (1.0,), PAPER) == pytest.approx(16.5, rel=1e-3)


def test_zoh_plant_matches_scipy():
    # (p, p') follow the held setpoint through the ZOH discretisation of h(s); x_d += T*u first
    signal = pytest.importorskip("scipy.signal")
    Phi, Gam, C = stability.zoh_plant(PAPER)
    w, z, T = 11.0, 0.75, 0.02
    A = np.array([[0.0, 1.0], [-w * w, -2 * z * w]])
    B = np.array([[0.0], [w * w]])
    Ad, Bd, *_ = signal.cont2discrete((A, B, np.eye(2), np.zeros((2, 1))), T, method="zoh")
    assert Phi[0] == pytest.approx([1.0, 0.0, 0.0], abs=1e-15)
    assert Phi[1:, 1:] == pytest.approx(Ad, abs=1e-12) and Phi[1:, :1] == pytest.approx(Bd, abs=1e-12)
    assert Gam[0, 0] == pytest.approx(T) and Gam[1:] == pytest.approx(Bd * T, abs=1e-12)


def test_closed_loop_poles_match_the_characteristic_polynomial():
    # independent route: transfer functions. P(z) = Z_zoh{h(s)} * T z/(z - 1) (the setpoint
    # accumulates this tick's command and is held), C(z) = kp/T (1 - z^-1) + ki; poles of 1 + C P
    signal = pytest.importorskip("scipy.signal")
    w, z, T, kp, ki = 11.0, 0.75, 0.02, 0.75, 8.3
    num, den, _ = signal.cont2discrete(([w * w], [1, 2 * z * w, w * w]), T, method="zoh")
    num = np.trim_zeros(np.squeeze(num), "f")
    # C(z) = ((kp/T + ki) z - kp/T) / z;  P(z) = T z num / ((z - 1) den)
    N = np.polymul(np.polymul(num, [T, 0.0]), [kp / T + ki, -kp / T])
    D = np.polymul(np.polymul(den, [1, -1]), [1, 0])
    char = np.polyadd(D, N)
    expected = max(abs(np.roots(char)))
    assert stability.spectral_radius("PI", (kp, ki), PAPER) == pytest.approx(expected, rel=1e-9)


def test_step_response_is_the_world_timing():
    # the PI's P term acts on the measured force: from rest no kick, the first tick moves the
    # setpoint by c*ki*T*e only (normalised: ki*T), and the force rises like the position loop
    y = stability.step_response("PI", (1.0, 11.0), PAPER, seconds=1.0)
    Phi, Gam, C = stability.zoh_plant(PAPER)
    assert y[1] == pytest.approx(float((C @ Gam)[0, 0]) * 11.0, rel=1e-12)
    assert stability.rise_time("PI", (1.0, 11.0), PAPER) == pytest.approx(0.257, abs=2e-3)


def test_step_response_settles_at_the_setpoint():
    for law, gains in [("PI", (1.0, 11.0)), ("I", (5.5,))]:
        y = stability.step_response(law, gains, PAPER, seconds=5.0)
        assert y[0] == 0.0 and y[-1] == pytest.approx(1.0, abs=1e-3)
