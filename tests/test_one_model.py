# test_one_model.py - the compiler's predictions against the loop the pymunk world runs (issue 12)
"""DESIGN.md §4 "One model": what ``ctl compile`` predicts is what ``ctl run`` does.

* Force steps: for 21 loop configurations (compliance 0.1-1 mm/N, rate 25-250 Hz, I and PI at
  0.5-4x the design rule, the designed state feedback, two position loops; the damper changed,
  the delay or a resolution set in some) the compiler's 90 % rise, overshoot and 2 % settling
  are compared with a step simulated in the pymunk world with the runtime's own laws: within
  10 %. At 0.95x and 1.05x of the compiler's
  stability boundary the simulated loop decays and grows, as the compiler says.
* Contour: the modelled arc error against contour runs for r 40, 80, 120 mm at 10 and 20 mm/s,
  convex and concave: within 5 %; predicted contact loss against the run for tracking gains
  0.1-4 /s at 5-40 mm/s.

CI-lean: the steps drive the world directly (a few simulated seconds each, no executor), the
contour runs stop after the concave arc.
"""

import math

import pytest

from ctl_lang import compile_program, execute
from ctl_lang.backends.base import BackendOptions
from ctl_lang.backends.pymunk_world import PymunkBackend
from ctl_lang.compiler import predict, stability
from ctl_lang.compiler.plan import LawPlan, WorldPlan
from ctl_lang.runtime.laws import make_force_law

pytestmark = pytest.mark.filterwarnings("error")

PRELOAD, STEP = 20.0, 0.5  # N: the step starts in contact at rest, small enough to keep contact

STEP_PROGRAM = """world wall {{ gap = 0 mm }}
robot {{
    position_loop omega = {omega} rad/s, zeta = {zeta}
    compliance {c} mm/N
    rate {rate} Hz
    {extra}
}}
frame f {{ origin at tool  orientation fixed to tool }}
move compliantly in f {{
    x: velocity 0 mm/s
    y: force {force} N using {law}
    az: velocity 0 rad/s
}} until time > 1 s
"""

A, B = (11.0, 0.75), (30.0, 0.7)  # the paper's position loop, and a faster one
# (law, multiple of the design rule, compliance mm/N, rate Hz, position loop, extra robot settings)
CONFIGS = [
    ("I", 0.5, 0.1, 25, A, ""),
    ("I", 1.0, 0.32, 50, A, ""),
    ("I", 2.0, 1.0, 100, A, ""),
    ("I", 1.0, 0.32, 250, A, ""),
    ("I", 2.0, 0.1, 250, B, ""),
    ("I", 0.5, 1.0, 50, B, ""),
    ("I", 1.0, 0.32, 100, B, "delay 10 ms"),
    ("I", 2.0, 0.32, 50, A, "damping 0 s"),
    ("PI", 0.5, 0.32, 25, A, ""),
    ("PI", 1.0, 0.1, 50, A, ""),
    ("PI", 2.0, 1.0, 50, A, ""),
    ("PI", 4.0, 0.32, 50, A, ""),
    ("PI", 4.0, 0.32, 25, A, ""),
    ("PI", 1.0, 1.0, 250, A, "delay 4 ms"),
    ("PI", 2.0, 0.1, 100, B, ""),
    ("PI", 4.0, 0.32, 250, B, ""),
    ("PI", 1.0, 0.32, 50, B, "damping 20 ms"),
    ("PI", 2.0, 0.32, 50, A, "delay 20 ms"),
    # with a position resolution the servos interpolate the setpoint over the period
    ("PI", 1.0, 0.32, 50, A, "resolution 0.001 mm"),
    ("I", 2.0, 1.0, 25, A, "resolution 0.001 mm"),
    ("state_feedback", 1.0, 0.32, 50, A, ""),
]


def _law_text(law: str, factor: float, omega: float) -> str:
    # the design rule (DESIGN.md §4): I ki = 0.5 wp; PI kp = 1, ki = wp
    if law == "I":
        return f"I(ki = {0.5 * omega * factor:g} /s)"
    if law == "state_feedback":
        return f"state_feedback(speed = {100 * factor:g} %)"
    return f"PI(kp = {factor:g}, ki = {omega * factor:g} /s)"


def _compile(config):
    law, factor, c, rate, (omega, zeta), extra = config
    text = STEP_PROGRAM.format(omega=omega, zeta=zeta, c=c, rate=rate, extra=extra,
                               force=PRELOAD + STEP, law=_law_text(law, factor, omega))
    return compile_program(text, "step.ctl")


def _simulate_step(robot, law: LawPlan, ticks: int) -> list[float]:
    """A force step in the wall world with the runtime's laws: normalised force per tick.

    The tool is first pressed to PRELOAD N with the designed PI (3 s), then the law under test
    takes over (its history carried, as between moves) and the setpoint steps by STEP N. The
    commands reach the world ``robot.delay`` ticks late, as the executor sends them.
    """
    backend = PymunkBackend()
    backend.reset(BackendOptions(robot=robot, world=WorldPlan(name="wall", params={"gap": 0.0})))
    T, c = robot.period, robot.compliance["y"]
    settle = make_force_law(LawPlan("PI", kp=1.0, ki=robot.omega), c, T)
    under_test = make_force_law(law, c, T)
    queue = [0.0] * robot.delay
    preload = int(round(3.0 / T))
    out = []
    for k in range(preload + ticks):
        F = backend.read().wrench.fy
        if k < preload:
            v = settle.update(PRELOAD - F, F)
        else:
            if k == preload:
                under_test.carry_from(settle, STEP, F)
            out.append((F - PRELOAD) / STEP)
            v = under_test.update(PRELOAD + STEP - F, F)
        queue.append(v)
        backend.command((0.0, queue.pop(0), 0.0))
        backend.step()
    backend.close()
    return out


def _metrics(y: list[float], T: float):
    rise = next((k - 1 + (0.9 - y[k - 1]) / (y[k] - y[k - 1])) * T for k in range(1, len(y)) if y[k] >= 0.9)
    outside = [k for k in range(len(y)) if abs(y[k] - 1.0) > 0.02]
    return rise, max(0.0, max(y) - 1.0), (outside[-1] + 1) * T if outside else 0.0


def _ids(config):
    law, factor, c, rate, (omega, _), extra = config
    return f"{law}x{factor:g}-c{c:g}-{rate}Hz-w{omega:g}" + (f"-{extra.replace(' ', '')}" if extra else "")


@pytest.mark.parametrize("config", CONFIGS, ids=_ids)
def test_force_step_as_predicted(config):
    plan = _compile(config)
    y_plan = plan.sequence[0].directions["y"]
    p, robot = y_plan.predictions, plan.robot
    assert p["stability"]["stable"]
    T = robot.period
    ticks = int(round((p["settling_time_2"] + 1.0) / T))
    rise, overshoot, settling = _metrics(_simulate_step(robot, y_plan.law, ticks), T)
    assert rise == pytest.approx(p["rise_time_90"], rel=0.10)
    assert overshoot == pytest.approx(p["overshoot"], rel=0.10, abs=0.005)
    assert settling == pytest.approx(p["settling_time_2"], rel=0.10, abs=1.01 * T)


def _decays(y: list[float]) -> bool:
    """The error at the end is half of what it was early on, or down to the floor that a
    position resolution's limit cycle leaves (2 % of the step)."""
    n = len(y)
    early = max(abs(v - 1.0) for v in y[n // 6: n // 3])
    late = max(abs(v - 1.0) for v in y[2 * n // 3:])
    return late < 0.5 * early or late < 0.02


@pytest.mark.parametrize("config", CONFIGS, ids=_ids)
def test_stability_boundary_as_predicted(config):
    plan = _compile(config)
    y_plan, robot = plan.sequence[0].directions["y"], plan.robot
    margin = y_plan.predictions["stability"]["gain_margin"]
    assert margin < 999, "the model finds a finite boundary in every configuration here"
    model = stability.LoopModel(robot.omega, robot.zeta, robot.period, robot.delay, robot.damping,
                                hold="ramp" if robot.resolution > 0 else "step")  # as the compiler's
    law_type, gains = stability.law_gains(y_plan.law)
    for factor, expect_decay in ((0.95, True), (1.05, False)):
        scaled = tuple(g * margin * factor for g in gains)
        radius = stability.spectral_radius(law_type, scaled, model)
        assert (radius < 1) == expect_decay
        # long enough for the model's slowest mode to change by a factor of 10 and more
        ticks = min(3000, max(150, int(3 * math.log(10) / abs(math.log(radius)))))
        if law_type == "state_feedback":
            law = LawPlan(law_type, kp=scaled[1], ki=scaled[0], gains=scaled)
        else:
            law = LawPlan(law_type, kp=scaled[0] if law_type == "PI" else 0.0, ki=scaled[-1])
        y = _simulate_step(robot, law, ticks)
        assert _decays(y) == expect_decay, f"{factor}x the boundary"


# ---- the contour ---------------------------------------------------------------------------

CONTOUR = """world contour {{ radius = {r} mm }}
robot {{ compliance 0.32 mm/N  rate 50 Hz }}
frame contact {{ origin at tool  orientation tracked }}
move compliantly in contact {{
    x: velocity 0 mm/s
    y: force 10 N using PI
    az: velocity 0 rad/s
}} until y force > 9 N for 0.2 s
move compliantly in contact {{
    x: velocity {v} mm/s
    y: force 10 N using PI(kp = 0.75, ki = 8.3 /s)
    az: track on velocity using I(ki = {ki} /s)
}} until {{
    distance > {stop} mm      => done
    y force < 0.5 N for 0.1 s => fail "lost contact"
}}
"""


def _contour_run(r: float, v: float, ki: float = 1.0):
    """Run the contour move to just past the concave arc; (plan, per-piece run errors, least force)."""
    stop = 200.0 + 2 * math.pi * r + 5.0
    plan = compile_program(CONTOUR.format(r=r, v=v, ki=ki, stop=stop), "contour.ctl")
    backend = PymunkBackend()
    result = execute(plan, backend, max_time=stop / v + 30.0)
    trace, world = result.trace, backend.world
    move = trace["move"] == 1
    errors = {}
    for x, y, fy in zip(trace["x"][move], trace["y"][move], trace["fy"][move]):
        s, _ = world.nearest((x, y))
        for i, piece in enumerate(world.pieces):
            if piece.s0 <= s <= piece.s0 + piece.length:
                errors.setdefault(i, []).append(((s - piece.s0) / piece.length, 10.0 - fy))
                break
    return plan, result, errors, float(trace["fy"][move].min())


def _window_mean(samples):
    lo, hi = predict.ARC_WINDOW
    window = [e for f, e in samples if lo <= f <= hi]
    return sum(window) / len(window)


@pytest.mark.parametrize("r", [40, 80, 120])
@pytest.mark.parametrize("v", [10, 20])
def test_arc_force_error_as_predicted(r, v):
    plan, result, errors, _ = _contour_run(r, v)
    contour = plan.sequence[1].predictions["contour"]
    convex, concave = contour["pieces"][0], contour["pieces"][1]
    assert (convex["convex"], concave["convex"]) == (True, False)
    assert _window_mean(errors[1]) == pytest.approx(convex["force_error"], rel=0.05)
    assert _window_mean(errors[2]) == pytest.approx(concave["force_error"], rel=0.05)
    # the best prediction is what ctl compile shows; eq. 25 alone is 10-40 % low here
    assert plan.sequence[1].directions["y"].predictions["arc_force_error_model"] == convex["force_error"]


# (tracking gain /s, speed mm/s): on both sides of the boundary, from the slow tracking law that
# eq. 25 says keeps contact at 10 mm/s (4.7 N of 10 N) and that loses it
LOSS_CASES = [(0.1, 5), (0.1, 10), (0.25, 10), (0.25, 20), (0.5, 20), (0.5, 40), (1.0, 20), (1.0, 40),
              (2.0, 40), (4.0, 40)]


@pytest.mark.parametrize("ki, v", LOSS_CASES)
def test_contact_loss_as_predicted(ki, v):
    plan, result, errors, least = _contour_run(80, v, ki)
    pieces = plan.sequence[1].predictions["contour"]["pieces"][:2]  # the run stops after them
    predicted_lost = min(p["least_force"] for p in pieces) <= 0.0
    lost = result.outcome == "fail" and result.message.endswith("lost contact")
    assert lost == predicted_lost, (least, pieces)
    warned = any("contact will be lost" in w.message for w in plan.warnings)
    assert warned == plan.sequence[1].predictions["contour"]["contact_lost"]


# ---- the robot settings and the compiler's report -------------------------------------------

def test_damping_and_delay_are_robot_settings():
    plan = _compile(("PI", 1.0, 0.32, 50, A, "damping 8 ms\n    delay 5 ms"))
    assert plan.robot.damping == pytest.approx(0.008)
    assert plan.robot.delay == 1  # 5 ms at 50 Hz: the command goes out with the next tick
    assert _compile(("PI", 1.0, 0.32, 50, A, "delay 40 ms")).robot.delay == 2
    default = _compile(("PI", 1.0, 0.32, 50, A, ""))
    assert (default.robot.damping, default.robot.delay) == (0.0056, 0)
    assert default.to_json()["robot"]["damping"] == 0.0056


def test_the_world_builds_the_damping_it_is_given():
    plan = _compile(("PI", 1.0, 0.32, 50, A, "damping 10 ms"))
    backend = PymunkBackend()
    backend.reset(BackendOptions(robot=plan.robot, world=WorldPlan(name="wall", params={"gap": 0.0})))
    k = backend.stiffness
    assert backend._c == pytest.approx((k[0] * 0.01, k[1] * 0.01, k[2] * 0.01))


def test_one_more_tick_of_delay_is_reported_and_warned_about():
    ok = _compile(("PI", 1.0, 0.32, 50, A, "")).sequence[0]
    stab = ok.directions["y"].predictions["stability"]
    assert stab["stable_with_one_more_tick"] and stab["gain_margin"] > stab["gain_margin_one_more_tick"] > 1
    assert not any("one more tick" in w.message for w in ok.warnings)
    # I 1.1x its limit-with-a-tick: stable as configured, not with one more tick of delay
    model = stability.LoopModel(11.0, 0.75, 0.02, 0, 0.0056)
    with_tick = stability.analyse("I", (5.5,), model).margin_one_more_tick
    plan = _compile(("I", 1.1 * with_tick, 0.32, 50, A, ""))
    y = plan.sequence[0].directions["y"].predictions["stability"]
    assert y["stable"] and not y["stable_with_one_more_tick"]
    (w,) = [w for w in plan.warnings if "one more tick" in w.message]
    assert w.line == 11 and "20 ms" in w.message and "I ki" in w.hint


def test_nearly_unstable_includes_the_boundary():
    assert stability.StabilityResult(True, 0.99, 1.5).nearly_unstable
    assert not stability.StabilityResult(True, 0.99, 1.5001).nearly_unstable


def test_slow_laws_get_a_rise_time():
    # I at a tenth of the design rule: its 90 % rise takes longer than the old 3 s cut-off
    p = _compile(("I", 0.1, 0.32, 50, A, "")).sequence[0].directions["y"].predictions
    assert p["rise_time_90"] > 3.0 and p["settling_time_2"] > p["rise_time_90"]


def test_a_world_file_gives_its_arcs_to_the_compiler(tmp_path):
    world = tmp_path / "arc.toml"
    world.write_text('[[path]]\nstart = [-50.0, 5.0]\nheading = "0 deg"\n'
                     'steps = [{ line = 300.0 }, { arc = 60.0, turn = "90 deg" }, { line = 100.0 }]\n')
    text = CONTOUR.format(r=80, v=10, ki=1, stop=500).replace("world contour { radius = 80 mm }",
                                                              'world "arc.toml"')
    plan = compile_program(text, str(tmp_path / "t.ctl"))
    contour = plan.sequence[1].predictions["contour"]
    assert contour["radius"] == 60.0
    assert [(p["radius"], p["convex"]) for p in contour["pieces"] if p["kind"] == "arc"] == [(60.0, True), (60.0, False)]


def test_a_lost_contact_warning_names_a_speed_that_keeps_it():
    # I 0.1 /s at 10 mm/s loses contact (eq. 25 says 4.7 N of 10 N: kept); the hint's speed keeps it
    plan, result, _, _ = _contour_run(80, 10, 0.1)
    assert result.message.endswith("lost contact")
    kept = plan.sequence[1].predictions["contour"]["contact_kept_below"]
    (w,) = [w for w in plan.warnings if "contact will be lost" in w.message]
    assert f"go slower than {kept:.3g} mm/s" in w.hint and 5.0 < kept < 10.0
    plan, result, _, least = _contour_run(80, 0.95 * kept, 0.1)
    assert result.outcome == "done" and least > 0.5
    assert not plan.sequence[1].predictions["contour"]["contact_lost"]


def test_ctl_run_applies_the_declared_delay_as_the_compiler_models_it():
    # the executor takes the delay from the plan: a force step through execute() as predicted
    text = STEP_PROGRAM.format(omega=11, zeta=0.75, c=0.32, rate=50, extra="delay 20 ms", force=5,
                               law="PI").replace("until time > 1 s", "until time > 3 s")
    plan = compile_program(text, "step.ctl")
    assert plan.robot.delay == 1
    p = plan.sequence[0].directions["y"].predictions
    trace = execute(plan, PymunkBackend()).trace
    rise, overshoot, settling = _metrics([f / 5.0 for f in trace["fy"]], plan.robot.period)
    assert rise == pytest.approx(p["rise_time_90"], rel=0.10)
    assert overshoot == pytest.approx(p["overshoot"], rel=0.10, abs=0.005)
    assert settling == pytest.approx(p["settling_time_2"], rel=0.10, abs=0.0201)
    # without the delay the same law is faster and overshoots less: the delay is really there
    assert p["overshoot"] > _compile(("PI", 1.0, 0.32, 50, A, "")).sequence[0].directions["y"].predictions["overshoot"]


def test_the_damped_loop_matches_an_independent_transfer_function_model():
    # the plant from the held setpoint to the reading is (1 + tau*s)*h(s) under a ZOH, times the
    # accumulator T*z/(z - 1); closed with the PI in error form C(z) = kp*(1 - 1/z)/T + ki
    signal = pytest.importorskip("scipy.signal")
    np = pytest.importorskip("numpy")
    w, z, T, tau, kp, ki = 11.0, 0.75, 0.02, 0.0056, 0.75, 8.3
    A = np.array([[0.0, 1.0], [-w * w, -2 * z * w]])
    B = np.array([[0.0], [w * w]])
    C = np.array([[1.0, tau]])
    Ad, Bd, Cd, Dd, _ = signal.cont2discrete((A, B, C, np.zeros((1, 1))), T, method="zoh")
    num, den = signal.ss2tf(Ad, Bd, Cd, Dd)
    num = np.trim_zeros(np.squeeze(num), "f")
    N = np.polymul(np.polymul(num, [T, 0.0]), [kp / T + ki, -kp / T])
    D = np.polymul(np.polymul(np.squeeze(den), [1, -1]), [1, 0])
    expected = max(abs(np.roots(np.polyadd(D, N))))
    model = stability.LoopModel(w, z, T, damping=tau)
    assert stability.spectral_radius("PI", (kp, ki), model) == pytest.approx(expected, rel=1e-9)


# (speed mm/s): a light touch (3 N) whose lost-contact guard `y force < 0.5 N for 0.05 s` the arcs
# trip from about 24.5 mm/s on, though contact is kept (the least force stays above 0)
GUARD = CONTOUR.replace("y: force 10 N using PI\n    az: velocity", "y: force 3 N using PI\n    az: velocity") \
    .replace("y: force 10 N using PI(kp = 0.75, ki = 8.3 /s)", "y: force 3 N using PI") \
    .replace("until y force > 9 N for 0.2 s", "until y force > 2.7 N for 0.2 s") \
    .replace("y force < 0.5 N for 0.1 s", "y force < 0.5 N for 0.05 s")


@pytest.mark.parametrize("v", [22, 24, 24.5, 25])
def test_a_force_guard_the_arcs_will_trip_is_predicted(v):
    stop = 200.0 + 2 * math.pi * 80 + 5.0
    plan = compile_program(GUARD.format(r=80, v=v, ki=1.0, stop=stop), "guard.ctl")
    assert not plan.sequence[1].predictions["contour"]["contact_lost"]
    warned = any("will fire on the arcs" in w.message for w in plan.warnings)
    result = execute(plan, PymunkBackend(), max_time=stop / v + 30.0)
    fired = result.outcome == "fail" and result.message.endswith("lost contact")
    assert warned == fired, (v, result.message)
    assert fired == (v >= 24.5)  # both sides of the boundary are in the cases
