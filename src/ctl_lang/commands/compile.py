# compile.py - `ctl compile FILE`: the TaskPlan as a table per move, or as JSON
"""``ctl compile FILE [--json] [-p name=value] [--task T]``.

Shows, for every move in execution order, each direction's mode, setpoint, law and gains,
``K_vx`` and the predictions of part II, then the warnings with ``file:line:col``. With ``--json``
it prints the plan (DESIGN.md §7) instead.
"""

from __future__ import annotations

import sys

from ..compiler.plan import is_rotation

__all__ = ["register", "handle", "format_plan", "robot_text", "direction_rows", "prediction_text",
           "contour_text"]


def register(subparsers) -> None:
    p = subparsers.add_parser(
        "compile", help="show the controller plan of a program: laws, gains, predictions",
        description="Compile a program to its TaskPlan: per move and direction the control mode, "
                    "setpoint, law and gains, K_vx, and what the theory predicts (approach speed, "
                    "tracking errors, stability).")
    p.add_argument("file", help="the .ctl program")
    p.add_argument("--json", action="store_true", help="print the plan as JSON (canonical units)")
    p.add_argument("-p", dest="params", action="append", metavar="NAME=VALUE",
                   help="override a param or task argument, e.g. -p 'speed=20 mm/s' (repeatable)")
    p.add_argument("--task", metavar="T", help="compile only task T, with its default arguments")
    p.set_defaults(handler=handle)


def handle(args) -> int:
    from ..errors import CtlError
    try:
        return _handle(args)
    except CtlError as exc:  # a rejected program: with --json, a JSON answer too (as check's)
        if not args.json:
            raise
        from .check import error_records
        from .common import print_json
        print_json({"ok": False, "errors": error_records(exc)})
        return exc.exit_code


def _handle(args) -> int:
    from ..check import check
    from ..compiler import lower
    from ..errors import render
    from ..syntax import parse
    from .common import parse_overrides, print_json, read_program

    text = read_program(args.file)
    overrides = parse_overrides(args.params)
    program = parse(text, args.file)
    checked = check(program, text, args.file)
    plan = lower(checked, overrides, task=args.task)
    if args.json:
        print_json(plan.to_json())
    else:
        sys.stdout.write(format_plan(plan))
    checker_warnings = list(getattr(checked, "warnings", []))
    if checker_warnings:  # the compiler's own warnings are part of the plan (shown above)
        print(render(checker_warnings, text), file=sys.stderr)
    return 0


# ---- the readable table -------------------------------------------------------------------

def _g(x: float) -> str:
    return f"{x:.4g}"


def _law(d) -> str:
    return d.law.describe(origin=True) if d.law is not None else "-"


def _kvx(d) -> str:
    if d.K_vx is None:
        return "-"
    if d.mode == "track":
        return f"{_g(d.K_vx)} /s"
    unit = "rad/(s*N*mm)" if d.rotational else "mm/(s*N)"
    return f"{_g(d.K_vx)} {unit}"


def _setpoint(d) -> str:
    if d.mode == "track":
        return f"on {d.source}"
    if d.setpoint_expr is not None:  # a ramp, or a `let` (no number before the run: setpoint None)
        from ..syntax.printer import expr_text
        return expr_text(d.setpoint_expr)
    return f"{_g(d.setpoint)} {d.setpoint_unit}"


def _predictions(d) -> str:
    p = d.predictions
    speed_unit = "rad/s" if d.rotational else "mm/s"
    force_unit = "N*mm" if d.rotational else "N"
    parts = []
    if d.mode == "force":
        if d.approach_speed:
            parts.append(f"approach {_g(abs(d.approach_speed))} {speed_unit}")
        if p.get("contact_loss_speed"):
            parts.append(f"loses contact if the workpiece recedes faster than {_g(p['contact_loss_speed'])} {speed_unit}")
        if "moving_world_force_error" in p:
            parts.append(f"force error {_g(p['moving_world_force_error'])} {force_unit} against the moving workpiece")
        if p.get("arc_force_error_model") is not None:  # the best prediction; eq. 25 is on the contour line
            parts.append(f"arc force error {_g(p['arc_force_error_model'])} {force_unit}")
        elif "arc_force_error" in p:
            parts.append(f"arc force error {_g(p['arc_force_error'])} {force_unit}")
        if "limit_cycle_bound" in p:
            parts.append(f"static limit cycle <= {_g(p['limit_cycle_bound'])} {force_unit}")
        if "rise_time_90" in p:
            step = f"step: 90% rise {_g(p['rise_time_90'])} s"
            if p.get("overshoot") is not None:
                step += f", overshoot {p['overshoot'] * 100:.3g} %"
            if p.get("settling_time_2") is not None:
                step += f", 2% settling {_g(p['settling_time_2'])} s"
            parts.append(step)
    stab = p.get("stability")
    if stab:
        verdict = "stable" if stab["stable"] else "UNSTABLE"
        text = f"{verdict} (gain margin {_g(stab['gain_margin'])}"
        if "gain_margin_one_more_tick" in stab and d.mode == "force":
            text += f"; {_g(stab['gain_margin_one_more_tick'])} with one more tick of delay"
        parts.append(text + ")")
    return ", ".join(parts) or "-"


def _target_value(node, text: str) -> str:
    """A `move to` value as the program wrote its kind: an angle in deg (resolved, it is rad)."""
    from ..syntax import ast
    if isinstance(node, ast.Quantity) and node.unit == "rad":
        import math
        return f"{_g(math.degrees(node.value))} deg"
    return text


def _contour_line(contour: dict) -> str:
    """The contour prediction: the tick-by-tick model where there is one, else eq. (25)."""
    where = f"on arcs of r = {_g(contour['radius'])} mm at {_g(contour['tangential_speed'])} mm/s"
    eq25 = f"v²/(r·K_f·K_tr) = {_g(contour['arc_force_error'])} N"
    if "peak_force_error" not in contour:
        return (f"  contour: {where} the force error is {eq25} (eq. 25); contact is lost "
                f"above {_g(contour['arc_contact_loss_speed'])} mm/s")
    kinds = []
    if contour.get("force_error_convex") is not None:
        kinds.append(f"{_g(contour['force_error_convex'])} N convex")
    if contour.get("force_error_concave") is not None:
        kinds.append(f"{_g(contour['force_error_concave'])} N concave")
    verdict = "contact is LOST" if contour["contact_lost"] else "contact is kept"
    model = ("the ideal robot's loop, which the arm's joint servos follow" if contour.get("modelled_as")
             else "the world's loop")
    return (f"  contour: {where} the force error is {', '.join(kinds)}, peak {_g(contour['peak_force_error'])} N "
            f"(modelled with {model}; eq. 25: {eq25}); {verdict}")


def _coupled(matrix) -> bool:
    """Whether a 6x6 compliance has off-diagonal terms (a centre away from the frame origin,
    or a frame turned against the tool)."""
    return any(abs(matrix[i][j]) > 1e-12 * max(abs(matrix[i][i]), abs(matrix[j][j]))
               for i in range(6) for j in range(6) if i != j)


def _matrix_lines(matrix, at_world: bool = False) -> list[str]:
    """The task-frame compliance as a table (mm/N, rad/(N*mm), and 1/N between them);
    ``at_world``: a frame fixed in the world, whose matrix the compiler takes with the tool in
    its start pose (the runtime recomputes it where the tool is)."""
    from ..space import SPATIAL
    names = SPATIAL.directions
    when = "with the tool in its start pose" if at_world else "at the move's start"
    out = [f"  compliance in the task frame {when} (rows: deflection; columns: force, "
           "moment; mm/N, 1/N, rad/(N*mm)); the force block decouples the laws:"]
    out.append("      " + "".join(f"{n:>11}" for n in names))
    for n, row in zip(names, matrix):
        out.append(f"    {n:<2}" + "".join(f"{v:>11.4g}" for v in row))
    return out


_LIMIT_UNITS = {"force": "N", "torque": "N*mm", "velocity": "mm/s", "angular_velocity": "rad/s"}


def robot_text(robot) -> tuple[str, str, str]:
    """The robot as three phrases with units: position loop and rate, compliance, limits ('')."""
    head = f"position loop {_g(robot.omega)} rad/s, zeta {_g(robot.zeta)}, {_g(robot.rate)} Hz"
    for ticks, what in ((robot.delay, "delay"), (getattr(robot, "dead_time", 0), "the robot's dead time")):
        if ticks:
            head += f", {what} {ticks} tick{'s' if ticks != 1 else ''}"
    comp = ", ".join(f"{k} {_g(v)} {'rad/(N*mm)' if is_rotation(k) else 'mm/N'}"
                     for k, v in robot.compliance.items())
    limits = ", ".join(f"{k.replace('_', ' ')} {_g(v)} {_LIMIT_UNITS.get(k, '')}".rstrip()
                       for k, v in robot.limits.items() if v is not None)
    return head, f"compliance {comp}", f"limits {limits}" if limits else ""


def direction_rows(move) -> list[str]:
    """The table of a move's directions: mode, setpoint, law and gains, K_vx (with units)."""
    rows = [("dir", "mode", "setpoint", "law", "K_vx")]
    for d in move.directions.values():
        rows.append((d.name, d.mode, _setpoint(d), _law(d), _kvx(d)))
    widths = [max(len(row[c]) for row in rows) for c in range(5)]
    return [("  " + "  ".join(cell.ljust(w) for cell, w in zip(row, widths))).rstrip() for row in rows]


def prediction_text(direction) -> str:
    """What the compiler predicts for a direction, in one line with units (also the REPL's :plan)."""
    return _predictions(direction)


def contour_text(contour: dict) -> str:
    """The contour prediction of a move, in one line with units."""
    return _contour_line(contour)


def flow_text(plan) -> str:
    """The control flow in one line, moves by their number below: ``retry 3 times [run push
    [move 1]] on fail [move 2]; let seated = y position; if seated < 40 mm [move 3]``."""
    from ..compiler.plan import IfStep, LetStep, MoveStep, RetryStep, RunStep
    number = {id(m): i for i, m in enumerate(plan.sequence, 1)}

    def steps(items) -> str:
        return "; ".join(step(s) for s in items)

    def step(s) -> str:
        if isinstance(s, MoveStep):
            return f"move {number.get(id(s.move), '?')}"
        if isinstance(s, RunStep):
            return f"run {s.task} [{steps(s.body)}]"
        if isinstance(s, RetryStep):
            return f"retry {s.times} times [{steps(s.body)}]" + (f" on fail [{steps(s.on_fail)}]" if s.on_fail else "")
        if isinstance(s, IfStep):
            j = s.to_json({})
            return f"if {j['condition']} [{steps(s.then)}]" + (f" else [{steps(s.otherwise)}]" if s.otherwise else "")
        if isinstance(s, LetStep):
            return f"let {s.name} = {s.to_json({})['value']}"
        return type(s).__name__
    return steps(plan.flow)


def format_plan(plan) -> str:
    """The plan as a person reads it: a header, then one table per move in execution order."""
    r = plan.robot
    world = plan.world.name or plan.world.path or "-"
    head, compliance, limits = robot_text(r)
    lines = [f"{plan.source}: world {world}; robot {head}", f"  {compliance}"]
    if getattr(r, "compliance_centre", None):
        lines.append(f"  compliance centre at ({', '.join(_g(v) for v in r.compliance_centre)}) mm from the tool tip, "
                     f"tool axes; arm {r.arm}")
    elif getattr(plan.world, "space", "planar") == "spatial":
        lines.append(f"  arm {r.arm}")
    if limits:
        lines.append(f"  {limits}")
    if getattr(plan, "flow", None) is not None:
        lines.append(f"  flow: {flow_text(plan)}")
    shown_matrix = None
    for i, move in enumerate(plan.sequence, 1):
        lines.append("")
        lines.append(f"move {i}: task {move.task}, line {move.line} (frame {move.frame.name}, "
                     f"origin at {move.frame.origin}, orientation {move.frame.orientation})")
        target = getattr(move, "target", None)
        if target is not None:  # `move to`: the directions follow the speed profile (runtime/moveto.py)
            values = ", ".join(_target_value(v, text) for v, text in zip(target.values, target.to_json()["values"]))
            lines.append(f"  move to {target.frame} ({values}) at {_g(target.speed)} mm/s: every direction in "
                         "velocity mode along a smooth speed profile")
        else:
            lines.extend(direction_rows(move))
        matrix = getattr(move, "compliance_matrix", None)
        if matrix is not None and _coupled(matrix) and matrix != shown_matrix:
            lines.extend(_matrix_lines(matrix, "world" in (move.frame.origin, move.frame.orientation)))
            shown_matrix = matrix
        for d in move.directions.values():
            if d.predictions:
                lines.append(f"  {d.name}: {_predictions(d)}")
        contour = move.predictions.get("contour")
        if contour:
            lines.append(_contour_line(contour))
        for u in move.until:
            extra = f" \"{u.message}\"" if u.message else ""
            lines.append(f"  until {u.text} => {u.outcome}{extra}")
        if move.feedforward:
            lines.append("  feedforward " + ", ".join(f"{f.direction} {f.to_json()['value']}"
                                                      + (" in world" if f.in_world else "") for f in move.feedforward))
        if move.constraints:
            lines.append("  constrain " + ", ".join(f"{c} orientation fixed to world" for c in move.constraints))
    if not plan.sequence:
        lines.append("")
        lines.append("(nothing runs: no top-level `run` or move)")
    if plan.warnings:
        lines.append("")
        for w in plan.warnings:
            lines.append(f"{plan.source}:{w.line}:{w.col}: warning: {w.message}")
            if w.hint:
                lines.append(f"    hint: {w.hint}")
    return "\n".join(lines) + "\n"
