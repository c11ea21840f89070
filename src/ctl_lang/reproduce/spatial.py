# spatial.py - the spatial rows of `ctl reproduce`: part II's results in six directions, on both robots
"""Part II's results measured in the MuJoCo worlds, on the ideal robot and on the arm.

The paper closes its loops around a real arm and *assumes* (§4, assumption 3) that the arm's
position loops are decoupled in task space. These claims run the same programs on ``arm
point`` (the assumption made true: six decoupled ``h(s)`` on the flange) and on ``arm ur5e``
(a six-joint arm in joint space, its dynamics real), so the assumption is measured:

* **13** approach speed on ``wall3d`` under force control, against ``K_vx·F_d`` (eq. 15);
* **14** the 90 % rise of a force step on ``wall3d``, against the compiler's loop model
  (``rise_time_90`` of ``ctl compile``);
* **15** the force error on the arcs of ``contour3d`` at 10 mm/s, against the compiler's
  tick-by-tick prediction (``predictions["contour"]["force_error_convex"/"_concave"]``);
* **16** an insertion map on ``insertion3d`` over start tilt (about x and y) × offset, the grid
  read by the sweep engine's parser as the planar map (claim 12) reads its own;
* **17** the coupling figure (:func:`ctl_lang.backends.ur5e.coupling_figure`): the largest
  response of the other five readings to a force step in one direction, for computed-torque
  and for independent joint servos.

Every program exists twice in ``experiments/`` (``NAME_point.ctl``, ``NAME_ur5e.ctl``), the
same text but for the ``arm`` line, so each run's command in the report runs as printed.
The coupling figure is no program: it is a *bench* run (``Run.bench``), executed by
:func:`run_bench` in the same worker pool. ``--quick`` keeps every claim with smaller sets:
the contour up to the end of the concave arc, four starts of the insertion map, the coupling
figure at its far pose only.

:mod:`.claims` registers these claims at its end (``CLAIMS`` = the planar ones +
:func:`spatial_claims`). This module imports :mod:`.claims` only inside its functions, so either
may be imported first (a worker process imports this one for a bench run).
"""

from __future__ import annotations

import math
import time

import numpy as np

from . import analysis as an
from .runner import Run, RunData

__all__ = ["spatial_claims", "ROBOTS", "INSERTION3D_VARY", "insertion3d_grid", "run_bench",
           "bench_command", "contour3d_arc_errors", "tilt_angle", "write_figure"]

ROBOTS = ("point", "ur5e")
PRESS = 20.0  # N: the force of the wall3d runs
APPROACH_GAP = 80.0  # mm: far enough for the position loop to settle before the contact
SETTLED = 6.0  # time constants 1/(ζ·ωp) after the start: h(s)'s velocity overshoot has died out (e⁻⁶)
APPROACH_TOLERANCE = 0.05  # of K_vx·F_d (issue 9)
RISE_TOLERANCE = 0.10  # of the compiler's rise_time_90
# the arc errors against the compiler's prediction: issue 9 holds the ideal robot to 10 %,
# issue 10 the arm to 15 %
CONTOUR_TOLERANCE = {"point": 0.10, "ur5e": 0.15}
CONTOUR_SPEED = 10  # mm/s
JOIN_MARGIN = 40.0  # mm: the arc errors are read this far from a join of the edge (settled)
COUPLING_BOUND = 0.05  # of the step: what issue 9 asks of the K⁻¹ decoupling
COUPLING_RATIO = 2.0  # the independent servos must couple at least this much more


def _program(kind: str, arm: str) -> str:
    return f"{kind}_{arm}.ctl"


def _run(key: str, program: str, cost: float, **overrides: str) -> Run:
    return Run(key, program, tuple(sorted(overrides.items())), seed=0, cost=cost)


# the arm costs about 2.5 times the ideal robot's wall time per simulated second
_ARM_COST = {"point": 1.0, "ur5e": 2.5}


def step_run(arm: str) -> Run:
    return _run(f"wall3d_step_{arm}", _program("wall3d", arm), 1.5 * _ARM_COST[arm],
                force=f"{PRESS:g} N", gap="0 mm", duration="1.5 s")


def approach_run(arm: str) -> Run:
    return _run(f"wall3d_approach_{arm}", _program("wall3d", arm), 2.0 * _ARM_COST[arm],
                force=f"{PRESS:g} N", gap=f"{APPROACH_GAP:g} mm", duration="2.5 s")


def contour_run(arm: str, quick: bool) -> Run:
    # --quick stops near the end of the concave arc (at 702 mm): the first convex arc and the
    # concave one are both measured, 40 mm clear of their joins
    length = 700 if quick else 1100
    return _run(f"contour3d_{arm}", _program("contour3d", arm), length / CONTOUR_SPEED * _ARM_COST[arm],
                speed=f"{CONTOUR_SPEED} mm/s", length=f"{length} mm")


# The insertion map as `ctl sweep experiments/insertion3d_point.ctl --vary ...` writes it
# (full, quick): tilt about x × tilt about y × offset along x. The claim is the paper's,
# orientation errors up to 3°: it counts the starts whose tilt, as one rotation, is at most
# 3° (about x or about y); the corners tilted 3° about both (4.2°) are the map's wider ring.
INSERTION3D_VARY = {False: ("tilt_x=-3deg..3deg:3", "tilt_y=-3deg..3deg:3", "offset_x=0mm..1mm:2"),
                    True: ("tilt_x=0deg,3deg", "tilt_y=-3deg,0deg", "offset_x=1mm")}
CLAIM_TILT = 3.0  # deg


def insertion3d_grid(quick: bool) -> list[tuple[float, float, float]]:
    """The (tilt_x deg, tilt_y deg, offset_x mm) points of the insertion map: the product of
    :data:`INSERTION3D_VARY`, read by the sweep engine's own parser."""
    from ..sweep.spec import grid_values

    axes = [grid_values(item.partition("=")[2])[0] for item in INSERTION3D_VARY[quick]]
    return [(a, b, o) for a in axes[0] for b in axes[1] for o in axes[2]]


def tilt_angle(tilt_x: float, tilt_y: float) -> float:
    """The angle (deg) of the start tilt as one rotation: Ry(tilt_y)·Rx(tilt_x), as insertion3d
    turns the peg against the hole."""
    a, b = math.radians(tilt_x), math.radians(tilt_y)
    trace = math.cos(b) + math.cos(a) + math.cos(a) * math.cos(b)  # trace of Ry(b)·Rx(a)
    return math.degrees(math.acos(max(-1.0, min(1.0, (trace - 1.0) / 2.0))))


def insertion_run(arm: str, tilt_x: float, tilt_y: float, offset: float) -> Run:
    key = f"insert3d_{arm}_x{tilt_x:+.1f}_y{tilt_y:+.1f}_o{offset:.1f}"
    return _run(key, _program("insertion3d", arm), 8.0 * _ARM_COST[arm], tilt_x=f"{tilt_x:g} deg",
                tilt_y=f"{tilt_y:g} deg", offset_x=f"{offset:g} mm")


def insertion_runs(arm: str, quick: bool) -> list[Run]:
    return [insertion_run(arm, *point) for point in insertion3d_grid(quick)]


# ---- the coupling figure: a bench run ----------------------------------------------------------

def coupling_run(quick: bool) -> Run:
    """The coupling figure over the arm's poses (all of ``ur5e.COUPLING_POSES``; --quick: the
    far one, where the independent servos couple most) and steps along x, y and z."""
    poses = "1" if quick else "0,1,2"
    return Run("coupling_figure", "", (("directions", "0,1,2"), ("poses", poses)),
               cost=2.0 if quick else 6.0, bench="coupling")


def _indices(run: Run, name: str) -> tuple[int, ...]:
    return tuple(int(v) for v in dict(run.overrides)[name].split(","))


def bench_command(run: Run) -> str:
    """A shell command that repeats a bench run, for the report."""
    poses = ", ".join(f"P[{i}]" for i in _indices(run, "poses"))
    code = (f"from ctl_lang.backends.ur5e import coupling_figure, COUPLING_POSES as P; "
            f"print(coupling_figure([{poses}], {_indices(run, 'directions')}))")
    return f"python -c '{code}'"


def run_bench(run: Run) -> RunData:
    """Run a bench (the coupling figure); the result goes into the run's ``moves`` (one entry
    per servo, pose and direction) and its ``trace`` (the couplings as one column)."""
    started = time.perf_counter()
    data = RunData(run)
    try:
        if run.bench != "coupling":
            raise ValueError(f"unknown bench {run.bench!r}")
        from ..backends import ur5e

        poses = [ur5e.COUPLING_POSES[i] for i in _indices(run, "poses")]
        figure = ur5e.coupling_figure(poses, _indices(run, "directions"))
        data.moves = [{"servo": servo, "pose": [float(v) for v in r["pose"]], "direction": r["direction"],
                       "coupling": float(r["coupling"]), "final": float(r["final"])}
                      for servo, result in figure.items() for r in result["runs"]]
        data.trace = {"coupling": np.array([m["coupling"] for m in data.moves])}
        data.outcome = "done"
    except Exception as exc:  # a bench that breaks fails its claims, not the report
        data.error = f"{type(exc).__name__}: {exc}"
    data.wall_time = time.perf_counter() - started
    return data


def _worst(data: RunData, servo: str) -> dict:
    from .claims import MissingRun

    runs = [m for m in data.moves if m["servo"] == servo]
    if not runs:
        raise MissingRun(f"run `{data.run.key}` has no steps with the {servo} servo")
    return max(runs, key=lambda m: m["coupling"])


def _where(m: dict) -> str:
    pose = ", ".join(f"{1000 * v:.0f}" for v in m["pose"])
    return f"{m['direction']} step at the flange ({pose}) mm"


# ---- judges ------------------------------------------------------------------------------------

def _first_move(data: RunData) -> np.ndarray:
    move = data.trace["move"]
    return move == move[0]


def _judge_approach(arm: str):
    def judge(results, quick):
        from .claims import Verdict, _force_direction, _need, _ok, _rel

        data = _need(results, approach_run(arm).key)
        tr = data.trace
        press = _force_direction(data, 0, "z")
        predicted = press["K_vx"] * press["setpoint"]
        # the speed setpoint steps at t = 0 and h(s) answers it with a 2.8 % overshoot of the
        # speed (at 0.43 s for 11 rad/s, ζ 0.75): read it once that has died out, before the contact
        robot = data.plan.get("robot", {})
        settled = SETTLED / (robot["zeta"] * robot["omega"])
        free = _first_move(data) & (tr["fz"] < 0.01) & (tr["t"] > settled)
        if free.sum() < 5:
            return Verdict(predicted, math.nan, None, False, "fewer than 5 ticks of free approach")
        speed = float(np.mean(tr["mvz"][free]))
        rel = _rel(speed, predicted)
        tc = an.contact_time(tr["t"], tr["fz"])
        over = an.overshoot(tr["fz"][tr["t"] >= tc], press["setpoint"]) if _ok(tc) else math.nan
        return Verdict(predicted, speed, rel, _ok(rel) and rel <= APPROACH_TOLERANCE,
                       f"mean measured z speed over {int(free.sum())} ticks from {settled:.2f} s to the contact, "
                       f"{APPROACH_GAP:g} mm from the table; K_vx = {press['K_vx']:.3f} mm/(s·N), "
                       f"F_d = {press['setpoint']:g} N; collision overshoot {100 * over:.1f} % (issue 9: "
                       f"at most 25 %)")
    return judge


def _judge_rise(arm: str):
    def judge(results, quick):
        from .claims import Verdict, _force_direction, _need, _ok, _rel

        data = _need(results, step_run(arm).key)
        tr = data.trace
        press = _force_direction(data, 0, "z")
        predictions = press.get("predictions", {})
        predicted = predictions.get("rise_time_90")
        if predicted is None:
            return Verdict(None, math.nan, None, False, "the plan has no rise_time_90 for z")
        rise = an.rise_time(tr["t"], tr["fz"], press["setpoint"], t0=float(tr["t"][0]))
        rel = _rel(rise, predicted)
        over = an.overshoot(tr["fz"], press["setpoint"])
        return Verdict(float(predicted), rise, rel, _ok(rel) and rel <= RISE_TOLERANCE,
                       f"a {press['setpoint']:g} N step from touching the table at zero force; overshoot "
                       f"{100 * over:.1f} % (compiler {100 * predictions.get('overshoot', math.nan):.1f} %)")
    return judge


def contour3d_arc_errors(data: RunData) -> dict[str, float]:
    """Mean force error (setpoint − force, N) on the convex and on the concave arcs of the
    contour3d run, read more than :data:`JOIN_MARGIN` from any join of the edge."""
    from ..backends.worlds import build_world
    from ..compiler.plan import WorldPlan

    edge = build_world(WorldPlan(name="contour"))  # contour3d's S-edge, in the tool's start frame
    tr = data.trace
    follow = tr["move"] == tr["move"][-1]
    x, y = tr["x"][follow], tr["y"][follow]
    s = np.array([edge.arc_length(p) for p in zip(x.tolist(), y.tolist())])
    joins = np.array([0.0] + [p.s0 for p in edge.pieces[1:]])
    away = np.min(np.abs(s[:, None] - joins[None, :]), axis=1) > JOIN_MARGIN
    kinds = np.array([edge.piece_at(v) for v in s.tolist()])
    error = tr["sp_y"][follow] - tr["fy"][follow]
    out = {}
    for kind in ("convex", "concave"):
        mask = (kinds == kind) & away
        out[kind] = float(np.mean(error[mask])) if mask.sum() >= 10 else math.nan
    return out


def _contour_prediction(plan: dict) -> dict:
    """``predictions["contour"]`` of the plan's last move (the following one), or {}."""
    moves = [m for task in plan.get("tasks", {}).values() for m in task.get("moves", [])]
    return ((moves[-1].get("predictions") or {}).get("contour") or {}) if moves else {}


def _ideal_prediction(run: Run) -> dict:
    """The compiler's contour prediction for the same run on the ideal robot.

    The compiler models the loop tick by tick for ``arm point`` only (an arm's own dynamics are
    not in its model): for the arm, the prediction is the ideal robot's, which the arm's joint
    servos set out to realise; how far the arm lands from it is what the claim measures.
    """
    from .. import compile_program
    from .runner import experiment_path, experiment_text

    ideal = _program("contour3d", "point")
    plan = compile_program(experiment_text(ideal), experiment_path(ideal), dict(run.overrides))
    return _contour_prediction(plan.to_json())


def _judge_contour(arm: str):
    def judge(results, quick):
        from .claims import Verdict, _need, _ok, _rel

        run = contour_run(arm, quick)
        data = _need(results, run.key)
        contour, source = _contour_prediction(data.plan), "the run's plan"
        if contour.get("force_error_convex") is None:
            contour, source = _ideal_prediction(run), "ctl compile's for the same program on arm point"
        if contour.get("force_error_convex") is None or contour.get("force_error_concave") is None:
            return Verdict(None, math.nan, None, False, "the compiler gives no tick-by-tick contour prediction")
        predicted = [contour["force_error_convex"], contour["force_error_concave"]]
        errors = contour3d_arc_errors(data)
        simulated = [errors["convex"], errors["concave"]]
        rels = [_rel(s, p) for s, p in zip(simulated, predicted)]
        rel = max(rels) if all(_ok(r) for r in rels) else math.nan
        tolerance = CONTOUR_TOLERANCE[arm]
        passed = _ok(rel) and rel <= tolerance and data.outcome == "done"
        return Verdict(predicted, simulated, rel, passed,
                       f"convex / concave, mean setpoint − force over each kind of arc, {JOIN_MARGIN:g} mm "
                       f"clear of the joins; outcome {data.outcome}. Theory: the compiler's tick-by-tick "
                       f"model of the loop (position loop lag, stylus radius), {source}; eq. 25 alone "
                       f"gives {contour.get('arc_force_error', math.nan):.3f} N")
    return judge


def _inserted(data) -> bool:
    return data is not None and data.ok and data.outcome == "done"


def _judge_insertion(arm: str):
    def judge(results, quick):
        from .claims import Verdict

        outcomes = []  # (tilt angle, run, inserted)
        for point in insertion3d_grid(quick):
            run = insertion_run(arm, *point)
            outcomes.append((tilt_angle(point[0], point[1]), run, _inserted(results.get(run.key))))
        inside = [o for o in outcomes if o[0] <= CLAIM_TILT + 1e-9]
        failed_inside = [o for o in inside if not o[2]]
        failed = sorted(o[0] for o in outcomes if not o[2])
        # the largest tilt of the map up to which every start inserts
        reach = max((o[0] for o in outcomes if not failed or o[0] < failed[0]), default=math.nan)
        wider = [o for o in outcomes if o[0] > CLAIM_TILT + 1e-9]

        def why(run):
            data = results.get(run.key)
            what = "missing" if data is None else (data.error or f"{data.outcome}: {data.message}")
            return f"{run.key} ({what.splitlines()[0]})"
        beyond = (f"; tilted {max(o[0] for o in wider):.1f}° (3° about both axes): "
                  f"{sum(o[2] for o in wider)}/{len(wider)} insert") if wider else ""
        not_in = [why(o[1]) for o in outcomes if not o[2]]
        return Verdict(None, reach, None, bool(inside) and not failed_inside,
                       f"{len(inside) - len(failed_inside)}/{len(inside)} starts tilted at most "
                       f"{CLAIM_TILT:g}° reach 38 mm below the mouth{beyond}; map "
                       f"{' × '.join(INSERTION3D_VARY[quick])}; simulated = largest tilt of the map "
                       f"with every start inserting up to it"
                       + (f"; not inserted: {'; '.join(not_in)}" if not_in else ""))
    return judge


def _judge_coupling_decoupled(results, quick):
    from .claims import Verdict, _need

    data = _need(results, coupling_run(quick).key)
    worst = _worst(data, "computed_torque")
    value = 100 * worst["coupling"]
    return Verdict(0.0, value, None, value < 100 * COUPLING_BOUND,
                   f"{len(data.moves) // 2} steps of 10 N (flange frame, tool held through the wrist, "
                   f"moments against 10 N × 0.1 m); worst: {_where(worst)}")


def _judge_coupling_independent(results, quick):
    from .claims import Verdict, _need

    data = _need(results, coupling_run(quick).key)
    worst = _worst(data, "independent")
    decoupled = _worst(data, "computed_torque")
    ratio = worst["coupling"] / decoupled["coupling"] if decoupled["coupling"] > 0 else math.inf
    return Verdict(None, 100 * worst["coupling"], None, ratio >= COUPLING_RATIO,
                   f"per-joint PD with gains from the start pose's mass matrix; worst: {_where(worst)}; "
                   f"{ratio:.1f} × the computed-torque servos' {100 * decoupled['coupling']:.1f} %")


# ---- the registry ------------------------------------------------------------------------------

_LABEL = {"point": "arm point", "ur5e": "arm ur5e"}
_SUFFIX = {"point": "a", "ur5e": "b"}


def spatial_claims() -> tuple:
    """The spatial claims, 13a-17b (``a``: ``arm point``, ``b``: ``arm ur5e`` for 13-16)."""
    from .claims import Claim

    out = []
    for arm in ROBOTS:
        sub, label = _SUFFIX[arm], _LABEL[arm]
        out.append(Claim(f"13{sub}", f"wall3d, {label}: approach speed under force control, "
                         f"{PRESS:g} N (eq. 15)", "K_vx·F_d", "§3.1", "±5 % of theory", "mm/s",
                         lambda q, arm=arm: [approach_run(arm)], _judge_approach(arm)))
    for arm in ROBOTS:
        sub, label = _SUFFIX[arm], _LABEL[arm]
        out.append(Claim(f"14{sub}", f"wall3d, {label}: force step, designed PI: 90 % rise time",
                         0.24, "§5.1, Fig. 10A", "±10 % of theory (ctl compile's rise_time_90)", "s",
                         lambda q, arm=arm: [step_run(arm)], _judge_rise(arm)))
    for arm in ROBOTS:
        sub, label = _SUFFIX[arm], _LABEL[arm]
        out.append(Claim(f"15{sub}", f"contour3d at {CONTOUR_SPEED} mm/s, {label}: force error on "
                         f"the 80 mm arcs, convex / concave", 0.47, "§5.2, Fig. 12A",
                         f"±{100 * CONTOUR_TOLERANCE[arm]:g} % of theory, each kind of arc", "N",
                         lambda q, arm=arm: [contour_run(arm, q)], _judge_contour(arm)))
    for arm in ROBOTS:
        sub, label = _SUFFIX[arm], _LABEL[arm]
        out.append(Claim(f"16{sub}", f"insertion3d, {label}: square 30 mm peg, 0.1 mm clearance, "
                         f"inserts for tilts up to 3° about x or y, offsets up to 1 mm",
                         3.0, "§5.3", "every start tilted <= 3° inserts", "deg",
                         lambda q, arm=arm: insertion_runs(arm, q), _judge_insertion(arm)))
    return tuple(out) + (
        Claim("17a", "arm ur5e, computed-torque joint servos: largest response of the other five "
              "readings to a 10 N force step in x, y or z", "decoupled", "§4, assumption 3",
              "< 5 % of the step", "%", lambda q: [coupling_run(q)], _judge_coupling_decoupled),
        Claim("17b", "arm ur5e, independent joint servos (no decoupling in joint space): the same "
              "response", "coupled", "§4", "> 2 × computed torque's", "%",
              lambda q: [coupling_run(q)], _judge_coupling_independent),
    )


# ---- the figure --------------------------------------------------------------------------------

_COLOURS = {"point": "#1f4e9c", "ur5e": "#d1731c", "computed_torque": "#1f4e9c", "independent": "#b22"}


def write_figure(runs: dict, folder, quick: bool):
    """``arm.png``: the spatial rows on both robots (force step, contour error, insertion map,
    coupling figure), with the data as ``arm.csv`` beside it; None when no spatial run is there."""
    from . import figures

    def get(key):
        d = runs.get(key)
        return d if d is not None and d.ok and d.trace else None

    steps = {arm: get(step_run(arm).key) for arm in ROBOTS}
    contours = {arm: get(contour_run(arm, quick).key) for arm in ROBOTS}
    coupling = get(coupling_run(quick).key)
    inserts = {arm: [(p, get(insertion_run(arm, *p).key)) for p in insertion3d_grid(quick)] for arm in ROBOTS}
    if not any(steps.values()) and not any(contours.values()) and coupling is None \
            and not any(d for v in inserts.values() for _, d in v):
        return None
    plt = figures._plt()
    fig, ((a, b), (c, d)) = plt.subplots(2, 2, figsize=(11, 7.4))
    _draw_steps(a, steps)
    _draw_contours(b, contours)
    _draw_insertions(c, inserts)
    _draw_coupling(d, coupling)
    fig.tight_layout()
    return figures._save(fig, folder, "arm.png")


def _draw_steps(ax, steps) -> None:
    predicted = None
    for arm, data in steps.items():
        if data is None:
            continue
        tr = data.trace
        press = _first_direction(data)
        predicted = press.get("predictions", {}).get("rise_time_90")
        rise = an.rise_time(tr["t"], tr["fz"], press["setpoint"], t0=float(tr["t"][0]))
        ax.plot(tr["t"] - tr["t"][0], tr["fz"], color=_COLOURS[arm], lw=1.6,
                label=f"arm {arm}: 90 % at {rise:.3f} s")
        ax.axhline(0.9 * press["setpoint"], color="0.7", lw=0.6, ls=":")
    if predicted is not None:
        ax.axvline(predicted, color="0.3", lw=0.8, ls="--", label=f"ctl compile: 90 % at {predicted:.3f} s")
    ax.set_xlim(0, 1.5)
    ax.set_xlabel("time (s)")
    ax.set_ylabel("z force on the table (N)")
    ax.set_title(f"A. wall3d: force step of {PRESS:g} N, designed PI", loc="left", fontsize=9)
    _legend(ax, loc="lower right", fontsize=7.5)


def _first_direction(data: RunData) -> dict:
    from .claims import _force_direction

    return _force_direction(data, 0, "z")


def _draw_contours(ax, contours) -> None:
    from ..backends.worlds import build_world
    from ..compiler.plan import WorldPlan

    edge = build_world(WorldPlan(name="contour"))
    drawn = None
    for arm, data in contours.items():
        if data is None:
            continue
        tr = data.trace
        follow = tr["move"] == tr["move"][-1]
        s = np.array([edge.arc_length(p) for p in zip(tr["x"][follow].tolist(), tr["y"][follow].tolist())])
        ax.plot(s, tr["sp_y"][follow] - tr["fy"][follow], color=_COLOURS[arm], lw=1.0, alpha=0.85,
                label=f"arm {arm}")
        drawn = data
    if drawn is not None:
        contour = _contour_prediction(drawn.plan)
        if contour.get("force_error_convex") is None:
            contour = _ideal_prediction(drawn.run)
        convex, concave = contour.get("force_error_convex"), contour.get("force_error_concave")
        arcs = [p for p in edge.pieces if p.kind == "arc"]
        first = True
        for piece in arcs:
            level = convex if edge.piece_at(piece.s0 + piece.length / 2) == "convex" else concave
            if level is None:
                continue
            ax.hlines(level, piece.s0, piece.s0 + piece.length, colors="0.2", linestyles="--", lw=0.9,
                      label="ctl compile (tick by tick)" if first else None)
            first = False
    ax.set_xlabel("arc length along the edge (mm)")
    ax.set_ylabel("setpoint − y force (N)")
    ax.set_title(f"B. contour3d at {CONTOUR_SPEED} mm/s: force error on the edge", loc="left", fontsize=9)
    _legend(ax, loc="lower left", fontsize=7.5)


def _draw_insertions(ax, inserts) -> None:
    shift = {"point": -0.35, "ur5e": 0.35}
    for arm, points in inserts.items():
        done = [(p, d) for p, d in points if _inserted(d)]
        failed = [(p, d) for p, d in points if d is not None and not _inserted(d)]
        offsets = sorted({p[2] for p, _ in points})
        lift = {o: 0.5 * (k - (len(offsets) - 1) / 2) for k, o in enumerate(offsets)}
        for group, marker, label in ((done, "o", "inserted"), (failed, "X", "not inserted")):
            if not group:
                continue
            xs = [p[0] + shift[arm] for p, _ in group]
            ys = [p[1] + lift[p[2]] for p, _ in group]
            ax.scatter(xs, ys, marker=marker, s=46 if marker == "o" else 70, color=_COLOURS[arm],
                       facecolors=_COLOURS[arm] if marker == "X" else "none", label=f"arm {arm}: {label}")
    offsets = sorted({p[2] for points in inserts.values() for p, _ in points})
    ax.set_xlabel("start tilt about x (deg); left: arm point, right: arm ur5e")
    if len(offsets) > 1:
        where = f"; offset {offsets[0]:g} mm lower, {offsets[-1]:g} mm higher"
    else:
        where = f"; offset {offsets[0]:g} mm" if offsets else ""
    ax.set_ylabel("start tilt about y (deg)" + where)
    ax.set_title("C. insertion3d: the map (38 mm deep = inserted)", loc="left", fontsize=9)
    ax.set_xlim(-4.2, 4.2)
    ax.set_ylim(-4.2, 5.6)
    _legend(ax, loc="upper center", fontsize=7, ncol=2)


def _draw_coupling(ax, coupling) -> None:
    if coupling is None:
        ax.set_title("D. coupling figure: not run", loc="left", fontsize=9)
        return
    for servo in ("computed_torque", "independent"):
        steps = [m for m in coupling.moves if m["servo"] == servo]
        ax.plot(range(len(steps)), [100 * m["coupling"] for m in steps], "o-", color=_COLOURS[servo], lw=1.0,
                label=servo.replace("_", " "))
        ticks = [f"{m['direction']} @ {1000 * m['pose'][0]:.0f},{1000 * m['pose'][1]:.0f}" for m in steps]
    ax.axhline(100 * COUPLING_BOUND, color="0.4", lw=0.8, ls=":")
    ax.set_xticks(range(len(ticks)))
    ax.set_xticklabels(ticks, rotation=40, ha="right", fontsize=7)
    ax.set_xlabel("10 N step: direction @ flange x,y (mm, base frame)")
    ax.set_ylabel("largest response of the other five (% of step)")
    ax.set_title("D. arm ur5e: coupling between task directions (dotted: 5 %)", loc="left", fontsize=9)
    _legend(ax, loc="upper left", fontsize=7.5)


def _legend(ax, **options) -> None:
    if ax.get_legend_handles_labels()[0]:
        ax.legend(**options)
