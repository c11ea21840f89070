# claims.py - the claims of part II that `ctl reproduce` holds our runtime against
"""The claim registry.

Each :class:`Claim` names a result of the paper (§2, §3, §5), the runs it needs (programs of
``experiments/`` with ``-p`` overrides), and a judge that reads the runs' traces and returns a
:class:`Verdict`: what our theory says (the compiler's predictions, or the paper's linear model
evaluated by :mod:`ctl_lang.reproduce.theory` and the compiler's stability module), what our
simulation did, the relative error against the claim's reference and whether the claim holds
within its stated tolerance. Claims 1-12 are the paper's planar experiments; 13-17 the same
results in six directions on the ideal robot and on the arm (:mod:`.spatial`).

``--quick`` keeps every claim but runs smaller sweeps (fewer insertion poses, shorter contours).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any, Callable, Optional

import numpy as np

from . import analysis as an
from . import theory
from .runner import EXECUTOR_DELAY, Run, RunData

__all__ = ["Claim", "Verdict", "CLAIMS", "claim_ids", "runs_for", "judge", "ClaimResult"]

F_D = 15.0  # N, the paper's force step and approach (§5.1)
K0 = 3.0  # N/mm, the paper's contact stiffness for those tests (§5.1)
GAINS = (100, 71, 50)  # % of the designed PI gains (Fig. 10)
RESOLUTION = 0.1  # mm, position resolution of the limit-cycle experiments
CONTOUR_SPEEDS = (10, 20)  # mm/s (Fig. 12)
V0 = 20.0  # mm/s, the moving wall of claims 9 and 10
LOSS_RATIOS = (0.8, 0.9, 1.1, 1.2)  # wall speeds around K_vx·F_d for the contact-loss sweep
DISTURBANCE = 50.0  # N, step force in the actuation (claim 11): 0.5 mm at k_pp 100 N/mm


@dataclass(frozen=True)
class Verdict:
    """A judged claim: theory, simulation, relative error (None for order/bound claims), pass."""

    theory: Any
    simulated: Any
    rel_error: Optional[float]
    passed: bool
    note: str = ""


@dataclass(frozen=True)
class Claim:
    """One claim of the paper and how we test it.

    ``paper`` is the paper's figure (a number in ``unit`` or a phrase), ``figure`` where it is
    in the paper, ``tolerance`` what counts as a pass, in words.
    """

    id: str
    claim: str
    paper: Any
    figure: str
    tolerance: str
    unit: str
    runs: Callable[[bool], list[Run]]
    judge: Callable[[dict[str, RunData], bool], Verdict]


@dataclass(frozen=True)
class ClaimResult:
    """A claim with its verdict, ready for the report and ``--json``."""

    claim: Claim
    verdict: Verdict

    def to_json(self) -> dict:
        v = self.verdict
        return {"id": self.claim.id, "claim": self.claim.claim, "paper": _plain(self.claim.paper),
                "theory": _plain(v.theory), "simulated": _plain(v.simulated),
                "rel_error": _plain(v.rel_error), "tolerance": self.claim.tolerance,
                "pass": bool(v.passed), "unit": self.claim.unit, "figure": self.claim.figure,
                "note": v.note}


def _plain(value):
    """JSON-friendly: numpy scalars to floats, NaN to None, tuples to lists."""
    if isinstance(value, (list, tuple)):
        return [_plain(v) for v in value]
    if isinstance(value, (np.floating, float)):
        return None if math.isnan(float(value)) else round(float(value), 6)
    if isinstance(value, np.integer):
        return int(value)
    return value


class MissingRun(Exception):
    """A run a claim needs failed or is absent; the claim then fails with this message."""


def _need(results: dict[str, RunData], key: str) -> RunData:
    data = results.get(key)
    if data is None:
        raise MissingRun(f"run `{key}` did not take place")
    if not data.ok:
        raise MissingRun(f"run `{key}` failed: {data.error.splitlines()[0]}")
    if not data.trace:
        raise MissingRun(f"run `{key}` left an empty trace")
    return data


def _rel(simulated: float, reference: float) -> float:
    return abs(simulated - reference) / abs(reference) if reference else math.nan


def _ok(value: float) -> bool:
    return value is not None and not math.isnan(value)


# ---- what the plan says ------------------------------------------------------------------------

def _robot(data: RunData) -> dict:
    return data.plan.get("robot", {})


def _force_direction(data: RunData, move: int = -1, direction: str = "y") -> dict:
    """The plan JSON of ``direction`` in the run's ``move``-th move (of the sequence)."""
    moves = [m for task in data.plan.get("tasks", {}).values() for m in task.get("moves", [])]
    order = data.plan.get("sequence")
    if order:  # moves in run order
        by_line = {m.get("line"): m for m in moves}
        moves = [by_line[s["line"]] for s in order if s.get("line") in by_line] or moves
    return moves[move]["directions"][direction]


def _prediction(direction: dict, *names: str) -> Optional[float]:
    """A prediction of the compiler for this direction, by any of its likely names."""
    for name in names:
        if direction.get(name) is not None:
            return float(direction[name])
        value = direction.get("predictions", {}).get(name)
        if isinstance(value, (int, float)):
            return float(value)
    return None


def _law_gains(direction: dict) -> tuple[float, float]:
    law = direction["law"]
    return float(law.get("kp", 0.0)), float(law["ki"])


def _loop_model(data: RunData):
    from ..compiler.stability import LoopModel

    robot = _robot(data)
    # the compiler's model of the run: with the compliance's damper, and the interpolating servos
    # of a position resolution (docs/laws.md, "One model")
    return LoopModel(robot["omega"], robot["zeta"], 1.0 / robot["rate"], EXECUTOR_DELAY,
                     float(robot.get("damping", 0.0)), hold="ramp" if robot.get("resolution") else "step")


def _model_rise(data: RunData) -> float:
    """Theory: 90 % rise time of a force step with the run's law (the compiler's loop model)."""
    from ..compiler.stability import rise_time

    d = _force_direction(data)
    kp, ki = _law_gains(d)
    if d["law"]["type"] == "I":
        return rise_time("I", (ki,), _loop_model(data)) or math.nan
    return rise_time("PI", (kp, ki), _loop_model(data)) or math.nan


def _model_loop(data: RunData, **kwargs) -> theory.LoopResponse:
    """Theory: the sampled force loop of the run's law and robot (see theory.force_loop)."""
    d = _force_direction(data)
    robot = _robot(data)
    kp, ki = _law_gains(d)
    options = dict(kp=kp, ki=ki, compliance=d["compliance"], force=d["setpoint"],
                   omega=robot["omega"], zeta=robot["zeta"], rate=robot["rate"], delay=EXECUTOR_DELAY)
    options.update(kwargs)
    return theory.force_loop(**options)


# ---- what the trace says -----------------------------------------------------------------------

def _move_rows(data: RunData, index: int) -> np.ndarray:
    """Mask of the trace rows of the ``index``-th move executed (0-based)."""
    move = data.trace["move"]
    ids = list(dict.fromkeys(move.tolist()))
    return move == ids[index]


def _force_step(data: RunData) -> tuple[float, float]:
    """(90 % rise time, overshoot) of a force step from contact at zero force."""
    t, fy = data.trace["t"], data.trace["fy"]
    return an.rise_time(t, fy, F_D, t0=t[0]), an.overshoot(fy, F_D)


def _approach(data: RunData) -> tuple[float, float, float]:
    """(steady approach speed, collision overshoot, contact time) of an approach run."""
    t, fy = data.trace["t"], data.trace["fy"]
    tc = an.contact_time(t, fy)
    if not _ok(tc):
        return math.nan, math.nan, math.nan
    speed = an.approach_speed(t, data.trace["x"], data.trace["y"], tc)
    return speed, an.overshoot(fy[t >= tc], F_D), tc


def _position_step(data: RunData) -> tuple[float, float, float]:
    """(90 % rise time, step size, time of the equivalent ideal step) of the position-step run.

    The setpoint the robot received (trace column ``cmd_y``: the setpoint held over the period
    that ends at the row's time) steps at the start of each period of the velocity pulse; time
    counts from the centroid of those steps (weighted by their size), where one ideal step of
    the whole size would have been.
    """
    t, y, cmd = data.trace["t"], data.trace["y"], data.trace["cmd_y"]
    steps = np.diff(cmd)
    moving = np.nonzero(np.abs(steps) > 1e-9)[0]  # row j+1 holds a new setpoint, taken at t[j]
    if len(moving) == 0:
        return math.nan, 0.0, math.nan
    step = float(cmd[-1] - cmd[0])
    middle = float(np.sum(t[moving] * steps[moving]) / np.sum(steps[moving]))
    return an.rise_time(t, y - y[0], step, t0=middle), step, middle


# ---- the runs ----------------------------------------------------------------------------------

def _run(key: str, program: str, cost: float = 1.0, task: Optional[str] = None,
         **overrides: str) -> Run:
    return Run(key, program, tuple(sorted(overrides.items())), task=task, seed=0, cost=cost)


def _step_run(gain: int) -> Run:
    return _run(f"pi{gain}_step", "force_pi.ctl", task=f"pi_{gain}", duration="2 s")


def _approach_run(gain: int) -> Run:
    duration = {100: "3 s", 71: "3.5 s", 50: "4.5 s"}[gain]
    return _run(f"pi{gain}_approach", "force_pi.ctl", 2.0, task=f"pi_{gain}", gap="60 mm",
                duration=duration)


POSITION_STEP = _run("position_step", "position_step.ctl")
I_STEP = _run("i_step", "force_i.ctl", duration="2.5 s")
STATIC_RES = _run("static_resolution", "force_pi.ctl", 2.0, task="pi_100", resolution=f"{RESOLUTION} mm",
                  duration="8 s")
MOVING = _run("moving", "moving_wall.ctl", 2.0, v0=f"{V0} mm/s")
MOVING_FF = _run("moving_ff", "moving_wall.ctl", 2.0, v0=f"{V0} mm/s", ff=f"{V0} mm/s")
DISTURBED = _run("disturbance", "disturbance.ctl", 2.0, disturbance=f"{DISTURBANCE} N")


def _designed_loss_speed() -> float:
    """K_vx·F_d of the designed PI at the paper's stiffness, from the compiler's design rules."""
    from ..compiler.design import K_vx_force, design_force_law

    law = design_force_law(None, 11.0, 0.75)
    return K_vx_force(law, 1.0 / K0) * F_D


def _loss_runs(quick: bool) -> list[Run]:
    v_loss = _designed_loss_speed()
    ratios = (0.9, 1.1) if quick else LOSS_RATIOS
    return [_run(f"moving_x{r:.2f}", "moving_wall.ctl", 3.0, v0=f"{r * v_loss:.4g} mm/s",
                 duration="6 s") for r in ratios]


def _contour_run(speed: int, quick: bool, resolution: float = 0.0) -> Run:
    # --quick stops after the second (concave) arc: every kind of arc is still measured
    length = "800 mm" if quick else "1100 mm"
    extra = {"resolution": f"{resolution} mm"} if resolution else {}
    name = f"contour{speed}" + ("_res" if resolution else "")
    return _run(name, "contour.ctl", 1100.0 / speed, speed=f"{speed} mm/s", length=length, **extra)


CLAIM_OFFSETS = (0.0, 0.5, 1.0)  # mm: start offsets within the hole's 1.5 mm chamfer
# The insertion map as `ctl sweep experiments/insertion.ctl --vary ...` writes it (full, quick).
INSERTION_VARY = {False: ("tilt=-5deg..5deg:11", "offset=0mm..2mm:5"),
                  True: ("tilt=-3deg..3deg:3", "offset=0mm..1mm:2")}


def insertion_grid(quick: bool) -> tuple[tuple[float, ...], tuple[float, ...]]:
    """(tilts in deg, offsets in mm) of the insertion sweep: the grid of :data:`INSERTION_VARY`,
    read by the sweep engine's own parser (:func:`ctl_lang.sweep.spec.grid_values`).

    The claim counts |tilt| <= 3° at the offsets of :data:`CLAIM_OFFSETS` (the chamfer catches
    the peg); the full sweep goes wider, for the map.
    """
    from ..sweep.spec import grid_values

    tilt, offset = (grid_values(item.partition("=")[2])[0] for item in INSERTION_VARY[quick])
    return tilt, offset


def insertion_key(tilt: float, offset: float) -> str:
    return f"insert_t{tilt:+.1f}_o{offset:.1f}"


def _insertion_runs(quick: bool) -> list[Run]:
    tilts, offsets = insertion_grid(quick)
    return [_run(insertion_key(a, o), "insertion.ctl", 4.0, tilt=f"{a:g} deg", offset=f"{o:g} mm")
            for a in tilts for o in offsets]


# ---- judges ------------------------------------------------------------------------------------

def _judge_position_step(results, quick):
    data = _need(results, POSITION_STEP.key)
    rise, step, _ = _position_step(data)
    robot = _robot(data)
    predicted = theory.position_step_rise(robot["omega"], robot["zeta"])
    rel = _rel(rise, 0.24)
    return Verdict(predicted, rise, rel, _ok(rel) and rel <= 0.10,
                   f"{step:.1f} mm setpoint step; h(s) gives {predicted:.3f} s")


def _judge_force_step(results, quick):
    pos = _need(results, POSITION_STEP.key)
    data = _need(results, _step_run(100).key)
    rise, over = _force_step(data)
    pos_rise = _position_step(pos)[0]
    rel = _rel(rise, pos_rise)
    # the same loop with the proportional term on the error (eq. 11 as written: a setpoint kick)
    kick = _model_loop(data, duration=2.0, setpoint_weight=1.0)
    kick_rise = an.rise_time(kick.t, kick.force, F_D)
    return Verdict(_model_rise(data), rise, rel, _ok(rel) and rel <= 0.15,
                   f"position step {pos_rise:.3f} s (sim); force-step overshoot {100 * over:.0f} %. "
                   f"The PI's proportional term acts on the measured force (docs/laws.md); on the error "
                   f"instead, its setpoint kick c·kp·F_d would give {kick_rise:.3f} s in the model")


def _judge_collision(results, quick):
    data = _need(results, _approach_run(100).key)
    _, over, _ = _approach(data)
    gap = 60.0
    model = _model_loop(data, gap=gap, duration=3.0)
    predicted = an.overshoot(model.force, F_D)
    fine = _model_loop(data, gap=gap, duration=3.0, rate=2000.0)  # near the continuous limit
    return Verdict(100 * predicted, 100 * over, None, _ok(over) and over < 0.20,
                   f"theory: the linear loop (eq. 11, P term on the measured force, position "
                   f"setpoint held over the period) at 50 Hz with a unilateral contact; in "
                   f"continuous time (2 kHz) it gives {100 * an.overshoot(fine.force, F_D):.0f} %")


def _judge_approach_speed(results, quick):
    data = _need(results, _approach_run(100).key)
    speed, _, _ = _approach(data)
    d = _force_direction(data)
    predicted = _prediction(d, "approach_speed")
    if predicted is None:
        from ..compiler.predict import approach_speed
        predicted = approach_speed(d["K_vx"], d["setpoint"])
    rel = _rel(speed, 56.0)
    return Verdict(predicted, speed, rel, _ok(rel) and rel <= 0.05,
                   f"K_vx = {d['K_vx']:.3f} mm/(s·N) at k0 = {K0:g} N/mm")


def _judge_gain_rise(results, quick):
    rises, model = [], []
    for g in GAINS:
        data = _need(results, _step_run(g).key)
        rises.append(_force_step(data)[0])
        model.append(_model_rise(data))
    ordered = all(_ok(r) for r in rises) and rises[0] < rises[1] < rises[2]
    return Verdict(model, rises, None, ordered, "100 % / 71 % / 50 % of the designed gains")


def _judge_gain_overshoot(results, quick):
    overs, model = [], []
    for g in GAINS:
        data = _need(results, _approach_run(g).key)
        overs.append(100 * _approach(data)[1])
        model.append(100 * an.overshoot(_model_loop(data, gap=60.0, duration=4.5).force, F_D))
    # decreasing; two overshoots both below 0.5 % count as equal (nothing left to decrease)
    ordered = all(_ok(o) for o in overs) and overs[0] > overs[1] and (overs[1] > overs[2] or overs[1] < 0.5)
    return Verdict(model, overs, None, ordered, "collision at the steady approach speed")


SETTLE_BAND = 0.02  # the 2 % band of the settling time (claim 6)


def _settling_time(t: np.ndarray, y: np.ndarray, final: float, band: float = SETTLE_BAND) -> float:
    """Time after ``t[0]`` after which ``y`` stays within ``band`` of ``final`` (NaN: never)."""
    outside = np.nonzero(np.abs(y - final) > band * abs(final))[0]
    if len(outside) == 0:
        return 0.0
    i = int(outside[-1])
    return float(t[i + 1] - t[0]) if i + 1 < len(t) else math.nan


def _judge_i_ratio(results, quick):
    pi = _need(results, _step_run(100).key)
    i = _need(results, I_STEP.key)

    def settle(data):
        return _settling_time(data.trace["t"], data.trace["fy"], F_D)

    def model_settle(data):
        m = _model_loop(data, duration=3.0)
        return _settling_time(m.t, m.force, F_D)

    ratio = settle(i) / settle(pi)
    predicted = model_settle(i) / model_settle(pi)
    rel = _rel(ratio, 2.0)
    rise_ratio = _force_step(i)[0] / _force_step(pi)[0]
    i_over = an.overshoot(_model_loop(i, duration=3.0).force, F_D)
    return Verdict(predicted, ratio, rel, _ok(rel) and rel <= 0.25,
                   f"I ki = {_law_gains(_force_direction(i))[1]:.2f} /s (designed, eq. 9); settling "
                   f"into ±{100 * SETTLE_BAND:g} % of F_d: I {settle(i):.2f} s, PI {settle(pi):.2f} s. "
                   f"The 90 % rise-time ratio is only {rise_ratio:.2f}: the I law overshoots "
                   f"({100 * i_over:.0f} % in the model) and so reaches 90 % early; its dominant poles "
                   f"are slower and it settles about twice as late")


def _contour_judge(speed: int, paper: float):
    def judge(results, quick):
        data = _need(results, _contour_run(speed, quick).key)
        errors = contour_arc_errors(data)
        simulated = float(np.mean([abs(e) for e in errors])) if errors else math.nan
        d = _force_direction(data)
        predicted = _prediction(d, "arc_force_error", "contour_force_error", "arc_error")
        if predicted is None:
            from ..compiler.predict import arc_force_error
            predicted = arc_force_error(speed, 80.0, d["K_vx"], 1.0)
        rel = _rel(simulated, paper)
        detail = ", ".join(f"{e:+.2f}" for e in errors)
        # eq. 25 takes the motion to follow the command at once; the position loop lags it by
        # 2ζ/ωp, which turns the velocity direction further (the compiler's lag-corrected value)
        with_lag = _prediction(d, "arc_force_error_with_lag")
        note = (f"mean |error| over the middle of each arc ({detail} N); outcome {data.outcome}. "
                f"Eq. 25 with the position loop's lag 2ζ/ωp taken into account "
                f"(v²/(r·K_f)·(1/K_tr + 2ζ/ωp), the compiler's arc_force_error_with_lag): "
                + (f"{with_lag:.2f} N" if with_lag is not None else "not in the plan")
                + (f"; the compiler's tick-by-tick model of the world's loop (what ctl compile prints): "
                   f"{modelled:.3f} N convex" if (modelled := _prediction(d, "arc_force_error_model")) is not None
                   else ""))
        return Verdict(predicted, simulated, rel, _ok(rel) and rel <= 0.20 and data.outcome == "done",
                       note)
    return judge


def _judge_limit_cycle_static(results, quick):
    data = _need(results, STATIC_RES.key)
    t, fy = data.trace["t"], data.trace["fy"]
    cycle = an.peak_to_peak(fy[an.window(t, t[-1] - 2.0)])  # 6 s after the step: sustained only
    d = _force_direction(data)
    bound = _prediction(d, "limit_cycle_bound", "limit_cycle")
    if bound is None:
        from ..compiler.predict import limit_cycle_bound
        bound = limit_cycle_bound(d["compliance"], RESOLUTION)
    present = cycle > 0.1 * bound
    return Verdict(bound, cycle, None, present and cycle <= bound * 1.0001,
                   f"peak-to-peak over the last 2 s of an 8 s press, Δx = {RESOLUTION} mm; a "
                   f"limit cycle must be there (> 10 % of the bound) and within the bound")


def _judge_limit_cycle_moving(results, quick):
    ref = _need(results, _contour_run(10, quick).key)
    res = _need(results, _contour_run(10, quick, RESOLUTION).key)
    added = contour_resolution_ripple(ref, res)
    bound = RESOLUTION / _force_direction(res)["compliance"]
    straight = added["straight"]
    worst = max(straight) if straight else math.nan
    text = "; ".join(f"{kind}s " + ", ".join(f"{v:.3f}" for v in vals) for kind, vals in added.items() if vals)
    static = _need(results, STATIC_RES.key)
    t, fy = static.trace["t"], static.trace["fy"]
    static_cycle = an.peak_to_peak(fy[an.window(t, t[-1] - 2.0)])
    # "no limit cycle": the ripple the resolution adds on the straight parts must be small
    # against the bound AND clearly below the static cycle (else nothing has gone away)
    passed = _ok(worst) and worst <= 0.25 * bound and worst < 0.5 * static_cycle
    return Verdict(0.0, worst, None, passed,
                   f"force ripple added by Δx = {RESOLUTION} mm at 10 mm/s (2-s peak-to-peak about "
                   f"the trend), per piece of the edge: {text} N; judged on the straight parts, where "
                   f"the tool moves at constant velocity (on the arcs the tangent passes the encoder "
                   f"axes, which then stand still and cycle). Must be <= 25 % of k0·Δx = {bound:.2f} N "
                   f"and < half the static cycle ({static_cycle:.3f} N). The joint servos round "
                   f"to counts at 1 kHz while interpolating the 50 Hz setpoints: moving, the "
                   f"rounding averages out")


def _judge_moving_error(results, quick):
    data = _need(results, MOVING.key)
    error = F_D - an.steady_mean(data.trace["t"], data.trace["fy"], 1.0)
    d = _force_direction(data)
    predicted = _prediction(d, "moving_force_error", "moving_world_force_error", "force_error")
    if predicted is None:
        from ..compiler.predict import moving_world_force_error
        predicted = moving_world_force_error(d["K_vx"], V0)
    rel = _rel(error, predicted)
    return Verdict(predicted, error, rel, _ok(rel) and rel <= 0.10,
                   f"v0 = {V0:g} mm/s; mean force error over the last 1 s")


def _judge_contact_loss(results, quick):
    kept, lost = [], []
    predicted = None
    for run in _loss_runs(quick):
        data = _need(results, run.key)
        d = _force_direction(data)
        predicted = _prediction(d, "contact_loss_speed") or d["K_vx"] * d["setpoint"]
        v0 = float(dict(run.overrides)["v0"].split()[0])
        t, fy = data.trace["t"], data.trace["fy"]
        in_contact = an.steady_mean(t, fy, 1.0) > 0.2
        (kept if in_contact else lost).append(v0)
    if not kept or not lost:
        return Verdict(predicted, math.nan, None, False,
                       f"kept contact at {kept} mm/s, lost it at {lost} mm/s")
    edge_kept, edge_lost = max(kept), min(lost)
    simulated = 0.5 * (edge_kept + edge_lost)
    rel = _rel(simulated, predicted)
    consistent = edge_kept < edge_lost and all(v < predicted for v in kept) and all(v > predicted for v in lost)
    return Verdict(predicted, simulated, rel, consistent and rel <= 0.10,
                   f"contact kept up to {edge_kept:.1f} mm/s, lost from {edge_lost:.1f} mm/s")


def _judge_feedforward(results, quick):
    data = _need(results, MOVING_FF.key)
    plain = _need(results, MOVING.key)
    error = F_D - an.steady_mean(data.trace["t"], data.trace["fy"], 1.0)
    without = F_D - an.steady_mean(plain.trace["t"], plain.trace["fy"], 1.0)
    return Verdict(0.0, error, abs(error / without) if without else None, abs(error) <= 0.3,
                   f"{without:.2f} N without feedforward; |error| must be <= 0.3 N")


def _judge_disturbance(results, quick):
    data = _need(results, DISTURBED.key)
    t, fy = data.trace["t"], data.trace["fy"]
    at = float(dict(DISTURBED.overrides).get("disturbance_at", "1.5 s").split()[0])
    after = an.window(t, at)
    peak = float(np.max(np.abs(fy[after] - F_D))) if after.any() else math.nan
    error = F_D - an.steady_mean(t, fy, 1.0)
    acted = _ok(peak) and peak >= 0.5
    return Verdict(0.0, error, None, acted and abs(error) <= 0.15,
                   f"{DISTURBANCE:g} N step at {at:g} s moved the force by up to {peak:.2f} N; "
                   "|steady error| must be <= 0.15 N (1 % of F_d)")


def _judge_insertion(results, quick):
    tilts, offsets = insertion_grid(quick)
    offsets = [o for o in offsets if o in CLAIM_OFFSETS]
    failed = sorted(abs(a) for a in tilts for o in offsets
                    if not _inserted(results.get(insertion_key(a, o))))
    inside = [(a, o) for a in tilts for o in offsets if abs(a) <= 3.0]
    n_fail_inside = sum(1 for f in failed if f <= 3.0)
    # the largest tilt of the grid up to which every insertion succeeds
    reach = max((abs(a) for a in tilts if not failed or abs(a) < failed[0]), default=math.nan)
    return Verdict(math.nan, reach, None, n_fail_inside == 0 and bool(inside),
                   f"{len(inside) - n_fail_inside}/{len(inside)} insertions with |tilt| <= 3° "
                   f"reach 38 mm depth (offsets {', '.join(f'{o:g}' for o in offsets)} mm); "
                   f"simulated = largest tilt of the sweep with no failure up to it")


def _inserted(data: Optional[RunData]) -> bool:
    return data is not None and data.ok and data.outcome == "done"


# ---- contour geometry --------------------------------------------------------------------------

def contour_world(data: RunData):
    """The contour world of a run, rebuilt from its plan (geometry only, no physics)."""
    from ..backends.worlds import contour

    return contour(**data.plan.get("world", {}).get("params", {}))


def contour_profile(data: RunData) -> dict[str, np.ndarray]:
    """Along the edge during the tracking move: arc length ``s`` of the nearest edge point,
    the edge kind there (0 straight, +1 convex, -1 concave), and the force error ``F - F_d``."""
    world = contour_world(data)
    rows = _move_rows(data, -1)
    x, y, fy = data.trace["x"][rows], data.trace["y"][rows], data.trace["fy"][rows]
    s = np.array([world.nearest((a, b))[0] for a, b in zip(x.tolist(), y.tolist())])
    kinds = {"straight": 0, "convex": 1, "concave": -1}
    kind = np.array([kinds[world.piece_at(v)] for v in s.tolist()])
    return {"t": data.trace["t"][rows], "s": s, "kind": kind,
            "error": fy - _force_direction(data)["setpoint"]}


ARC_WINDOW = (0.35, 0.95)  # part of each arc (fraction of its length) where the error is steady


def contour_arc_errors(data: RunData, part: tuple[float, float] = ARC_WINDOW) -> list[float]:
    """Mean force error (F - F_d, N) on each arc the run reached, over ``part`` of the arc.

    The first third of an arc is left out: there the tracking loop (time constant 1/ki = 1 s)
    is still turning the frame after the change of curvature.
    """
    world = contour_world(data)
    profile = contour_profile(data)
    s, error = profile["s"], profile["error"]
    out = []
    for piece in world.pieces:
        if piece.kind != "arc":
            continue
        lo, hi = piece.s0 + part[0] * piece.length, piece.s0 + part[1] * piece.length
        mask = (s >= lo) & (s <= hi)
        if mask.sum() >= 5:
            out.append(float(np.mean(error[mask])))
    return out


def ripple(y: np.ndarray, samples: int) -> float:
    """Peak-to-peak of ``y`` about its centred moving average over ``samples`` samples.

    Removes the slow changes of the force (an arc's steady error coming and going) and keeps
    oscillations faster than the window: a limit cycle's amplitude.
    """
    if len(y) <= samples:
        return an.peak_to_peak(y - np.mean(y))
    kernel = np.ones(samples) / samples
    trend = np.convolve(y, kernel, mode="same")
    half = samples // 2
    return an.peak_to_peak((y - trend)[half:len(y) - half])


def contour_resolution_ripple(ref: RunData, res: RunData, part=(0.2, 0.95)) -> dict[str, list[float]]:
    """Per edge piece (straight / arc), how much a position resolution raises the force ripple.

    Both runs are the same deterministic program but for the resolution; on the middle ``part``
    of each piece the 2-s ripple (:func:`ripple`) of the run with resolution minus that of the
    run without is what the quantisation adds.
    """
    world = contour_world(ref)
    samples = int(2 * _robot(res)["rate"])  # 2 s
    out: dict[str, list[float]] = {"straight": [], "arc": []}
    pa, pb = contour_profile(ref), contour_profile(res)
    for piece in world.pieces:
        lo, hi = piece.s0 + part[0] * piece.length, piece.s0 + part[1] * piece.length
        ma, mb = (pa["s"] >= lo) & (pa["s"] <= hi), (pb["s"] >= lo) & (pb["s"] <= hi)
        if ma.sum() < 2 * samples or mb.sum() < 2 * samples:
            continue
        added = ripple(pb["error"][mb], samples) - ripple(pa["error"][ma], samples)
        out["straight" if piece.kind == "line" else "arc"].append(added)
    return out


# ---- the registry ------------------------------------------------------------------------------

CLAIMS: tuple[Claim, ...] = (
    Claim("1", "position step of the identified loop (ζ 0.75, 11 rad/s): 90 % rise time",
          0.24, "§5, Fig. 9", "±10 % of the paper", "s",
          lambda q: [POSITION_STEP], _judge_position_step),
    Claim("2", "force step, designed PI: 90 % rise time equal to the position step's",
          0.24, "§5.1, Fig. 10A", "±15 % of our position step", "s",
          lambda q: [POSITION_STEP, _step_run(100)], _judge_force_step),
    Claim("3", "collision at the steady approach speed, designed PI: force overshoot",
          "< 20 %", "§3.1, §5.1, Fig. 10B", "below 20 %", "%",
          lambda q: [_approach_run(100)], _judge_collision),
    Claim("4", "approach speed for 15 N at 3 N/mm, designed PI (eq. 15)",
          56.0, "§5.1", "±5 % of the paper", "mm/s",
          lambda q: [_approach_run(100)], _judge_approach_speed),
    Claim("5a", "PI at 100 / 71 / 50 % of the designed gains: force-step rise time grows",
          "slower in that order", "§5.1, Fig. 10A", "strictly increasing", "s",
          lambda q: [_step_run(g) for g in GAINS], _judge_gain_rise),
    Claim("5b", "PI at 100 / 71 / 50 %: collision overshoot shrinks",
          "smaller in that order", "§5.1, Fig. 10B", "decreasing", "%",
          lambda q: [_approach_run(g) for g in GAINS], _judge_gain_overshoot),
    Claim("6", "designed I law vs designed PI: force-step settling-time (2 %) ratio",
          2.0, "§2.1, §5.1", "±25 % of 2", "",
          lambda q: [_step_run(100), I_STEP], _judge_i_ratio),
    Claim("7a", "contour force error on the 80 mm arcs at 10 mm/s (eq. 25)",
          0.47, "§5.2, Fig. 12A", "±20 % of the paper", "N",
          lambda q: [_contour_run(10, q)], _contour_judge(10, 0.47)),
    Claim("7b", "contour force error on the 80 mm arcs at 20 mm/s (eq. 25)",
          1.93, "§5.2, Fig. 12B", "±20 % of the paper", "N",
          lambda q: [_contour_run(20, q)], _contour_judge(20, 1.93)),
    Claim("8a", "finite position resolution: static limit cycle, peak-to-peak at most k0·Δx",
          "<= k0·Δx", "§3.6 eq. 21, Fig. 10", "present and <= k0·Δx", "N",
          lambda q: [STATIC_RES], _judge_limit_cycle_static),
    Claim("8b", "finite position resolution: no limit cycle while moving along the contour",
          "none", "§3.6, Fig. 12", "straight parts: <= 25 % of k0·Δx and < ½ static cycle", "N",
          lambda q: [_contour_run(10, q), _contour_run(10, q, RESOLUTION), STATIC_RES],
          _judge_limit_cycle_moving),
    Claim("9a", f"workpiece moving away at {V0:g} mm/s: steady force error v0/K_vx (eq. 16)",
          "v0/K_vx", "§3.2", "±10 % of theory", "N",
          lambda q: [MOVING], _judge_moving_error),
    Claim("9b", "workpiece moving away: contact lost beyond K_vx·F_d (eq. 17)",
          "K_vx·F_d", "§3.2", "±10 % of theory", "mm/s",
          _loss_runs, _judge_contact_loss),
    Claim("10", "feedforward of the known workpiece velocity removes the force error",
          0.0, "§3.5, Fig. 5", "|error| <= 0.3 N", "N",
          lambda q: [MOVING, MOVING_FF], _judge_feedforward),
    Claim("11", "step force disturbance in the actuation: no steady-state force error (eq. 19)",
          0.0, "§3.3.2", "|error| <= 0.15 N", "N",
          lambda q: [DISTURBED], _judge_disturbance),
    Claim("12", "peg-in-hole, 30 mm, 0.1 mm clearance: succeeds for orientation errors up to 3°",
          3.0, "§5.3", "all |tilt| <= 3° succeed", "deg",
          _insertion_runs, _judge_insertion),
)

# The spatial rows, 13a-17b (spatial.py): six directions in the MuJoCo worlds, on `arm point`
# and on `arm ur5e`, and the arm's coupling figure. Imported here, below the classes they use.
from .spatial import spatial_claims  # noqa: E402

CLAIMS = CLAIMS + spatial_claims()


def claim_ids() -> list[str]:
    return [c.id for c in CLAIMS]


def runs_for(claims, quick: bool) -> list[Run]:
    """Every run the claims need (duplicates removed, keys unique)."""
    seen: dict[str, Run] = {}
    for claim in claims:
        for run in claim.runs(quick):
            seen.setdefault(run.key, run)
    return list(seen.values())


def judge(claims, results: dict[str, RunData], quick: bool) -> list[ClaimResult]:
    """Judge every claim on the runs' results; a missing or failed run fails its claim, and so
    does a judge that breaks (a plan without a figure it reads): the other claims are still judged."""
    out = []
    for claim in claims:
        try:
            verdict = claim.judge(results, quick)
        except MissingRun as exc:
            verdict = Verdict(None, None, None, False, str(exc))
        except Exception as exc:  # noqa: BLE001 - reported in the claim's row, not a traceback
            verdict = Verdict(None, None, None, False, f"the judge failed: {type(exc).__name__}: {exc}")
        out.append(ClaimResult(claim, verdict))
    return out
