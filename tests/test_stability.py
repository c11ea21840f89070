# test_stability.py - the discrete-time external loop: the paper's verdicts, margins, errors
import numpy as np
import pytest

from ctl_lang.check import check
from ctl_lang.compiler import lower
from ctl_lang.compiler import stability
from ctl_lang.errors import CtlSemanticError
from ctl_lang.syntax import parse

PAPER = stability.LoopModel(omega=11.0, zeta=0.75, period=1 / 50, delay=1)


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
    margin = stability.gain_margin("PI", (1.0, 60.0), PAPER)
    assert f"ki {60 * margin:.3g} /s" in diag.hint and f"{margin:.0%}" in diag.hint
    assert "t.ctl:6:19" in info.value.render(text)


def test_a_faster_rate_makes_the_same_law_stable():
    text = PROGRAM.format(rate="500 Hz", law="PI(kp = 1, ki = 30 /s)", track="I")
    assert plan_of(text).sequence[0].directions["y"].predictions["stability"]["stable"]
    with pytest.raises(CtlSemanticError):
        plan_of(PROGRAM.format(rate="50 Hz", law="PI(kp = 1, ki = 30 /s)", track="I"))


def test_nearly_unstable_is_a_warning():
    # I with twice the designed gain: stable, but within a few percent of the limit
    result = stability.analyse("I", (11.0,), PAPER)
    assert result.stable and result.nearly_unstable
    plan = plan_of(PROGRAM.format(rate="50 Hz", law="I(ki = 11 /s)", track="I"))
    (w,) = [w for w in plan.warnings if "nearly unstable" in w.message]
    assert (w.line, w.col) == (6, 19)
    assert "speed" in w.hint


def test_tracking_loops_are_checked_too():
    with pytest.raises(CtlSemanticError) as info:
        plan_of(PROGRAM.format(rate="50 Hz", law="PI", track="I(ki = 40 /s)"))
    assert "tracking law of `az`" in info.value.diagnostics[0].message
    assert info.value.diagnostics[0].line == 7
    ok = plan_of(PROGRAM.format(rate="50 Hz", law="PI", track="I(ki = 1 /s)"))
    assert ok.sequence[0].directions["az"].predictions["stability"]["gain_margin"] > 10


def test_all_unstable_laws_are_reported_at_once():
    text = PROGRAM.format(rate="50 Hz", law="PI(kp = 1, ki = 60 /s)", track="I(ki = 40 /s)")
    with pytest.raises(CtlSemanticError) as info:
        plan_of(text)
    assert [d.line for d in info.value.diagnostics] == [6, 7]


def test_the_delay_costs_margin():
    no_delay = stability.LoopModel(11.0, 0.75, 0.02, 0)
    with_delay = stability.gain_margin("PI", (1.0, 11.0), PAPER)
    assert stability.gain_margin("PI", (1.0, 11.0), no_delay) > with_delay > 1.5


def test_zoh_plant_matches_scipy():
    signal = pytest.importorskip("scipy.signal")
    Phi, Gam, C = stability.zoh_plant(PAPER)
    w, z, T = 11.0, 0.75, 0.02
    A = np.array([[0.0, 0.0, 0.0], [0.0, 0.0, 1.0], [w * w, -w * w, -2 * z * w]])
    B = np.array([[1.0], [0.0], [0.0]])
    Ad, Bd, *_ = signal.cont2discrete((A, B, C, np.zeros((1, 1))), T, method="zoh")
    assert Phi == pytest.approx(Ad, abs=1e-12) and Gam == pytest.approx(Bd, abs=1e-12)


def test_closed_loop_poles_match_the_characteristic_polynomial():
    # independent route: transfer functions. L(z) = C(z) z^-1 P(z), poles = roots of den + num
    signal = pytest.importorskip("scipy.signal")
    w, z, T, kp, ki = 11.0, 0.75, 0.02, 0.75, 8.3
    num, den, _ = signal.cont2discrete(([w * w], np.polymul([1, 2 * z * w, w * w], [1, 0])), T, method="zoh")
    num = np.trim_zeros(np.squeeze(num), "f")
    N = np.polymul(num, [kp / T + ki, -kp / T])
    D = np.polymul(np.polymul(den, [1, 0]), [1, 0])
    char = np.polyadd(D, N)
    expected = max(abs(np.roots(char)))
    assert stability.spectral_radius("PI", (kp, ki), PAPER) == pytest.approx(expected, rel=1e-9)


def test_step_response_settles_at_the_setpoint():
    for law, gains in [("PI", (1.0, 11.0)), ("I", (5.5,))]:
        y = stability.step_response(law, gains, PAPER, seconds=5.0)
        assert y[0] == 0.0 and y[-1] == pytest.approx(1.0, abs=1e-3)
