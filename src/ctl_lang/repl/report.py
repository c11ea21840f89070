# report.py - what the REPL prints: outcomes of moves, the world state, plans, help
"""Text (and JSON lines) the REPL shows a person; canonical units throughout (mm, N, N*mm, s, rad;
angles are also shown in degrees where a person reads them)."""

from __future__ import annotations

import math
import re
from typing import Optional

from ..space import PLANAR, SPATIAL
from ..syntax import ast

__all__ = ["execution_text", "execution_json", "fired_until", "definition_text", "pose_text",
           "state_text", "plan_text", "plan_warnings", "help_text", "outcome_phrase"]


def _num(value, width: int = 8, digits: int = 2) -> str:
    if value is None:
        return "—".rjust(width)
    try:
        value = float(value)
    except (TypeError, ValueError):
        return str(value).rjust(width)
    text = f"{value:{width}.{digits}f}"
    return text.replace("-0." + "0" * digits, " 0." + "0" * digits)  # no "-0.00"


def _f(value: float, digits: int = 2) -> str:
    """A number for a person: fixed digits, and never ``-0.00``."""
    text = f"{value:.{digits}f}"
    return text[1:] if text.startswith("-") and not text.strip("-0.") else text


def pose_text(pose) -> str:
    """``x 0.00 mm, y 12.30 mm, az 0.00°`` for a Pose (or any object with x, y, az); a spatial
    pose (with z, ax, ay) in six values."""
    if hasattr(pose, "z"):
        return (f"x {_f(pose.x)} mm, y {_f(pose.y)} mm, z {_f(pose.z)} mm, ax {_f(math.degrees(pose.ax))}°, "
                f"ay {_f(math.degrees(pose.ay))}°, az {_f(math.degrees(pose.az))}°")
    return f"x {_f(pose.x)} mm, y {_f(pose.y)} mm, az {_f(math.degrees(pose.az))}°"


def _force_line(final: dict) -> str:
    if "fz" in final:  # a spatial move
        return (f"force  fx {_num(final.get('fx'))} N    fy {_num(final.get('fy'))} N    fz {_num(final.get('fz'))} N"
                f"    mx {_num(final.get('mx'))}    my {_num(final.get('my'))}    mz {_num(final.get('mz'))} N*mm")
    return (f"force  fx {_num(final.get('fx'))} N    fy {_num(final.get('fy'))} N    "
            f"mz {_num(final.get('mz'))} N*mm")


def _deg(value):
    return math.degrees(value) if value is not None else None


def _pose_line(final: dict) -> str:
    if "z" in final:  # a spatial move
        return (f"pose   x  {_num(final.get('x'))} mm   y  {_num(final.get('y'))} mm   z  {_num(final.get('z'))} mm   "
                f"ax {_num(_deg(final.get('ax')))}   ay {_num(_deg(final.get('ay')))}   "
                f"az {_num(_deg(final.get('az')))} deg")
    return (f"pose   x  {_num(final.get('x'))} mm   y  {_num(final.get('y'))} mm   "
            f"az {_num(_deg(final.get('az')))} deg")


def _where(combined, line: int) -> tuple[str, int]:
    """A line of the session program as ``(file, line)`` of the text it was typed in."""
    found = combined.locate(line) if line else None
    if not found:
        return "<session>", line
    entry, first = found
    return entry.file, entry.line + line - first


def _move_node(program: ast.Program, line: int) -> Optional[ast.MoveStmt]:
    for node in ast.walk(program):
        if isinstance(node, ast.MoveStmt) and node.span.line == line:
            return node
    return None


def fired_until(rec, m) -> Optional[tuple[int, str, str, int]]:
    """Which until line of the move fired: ``(index, source text, file, line)`` or None.

    The text is the line as the person typed it (``y force > 0.9 * f for 0.2 s``), not the
    resolved condition of the plan.
    """
    if not m.fired_line:
        return None
    file, line = _where(rec.combined, m.fired_line)
    move = _move_node(rec.program, m.line) if rec.program is not None else None
    index = m.fired_index
    if move is not None and move.until is not None:
        lines = move.until.lines
        if index is None:
            index = next((i for i, u in enumerate(lines) if u.span.line == m.fired_line), None)
        if index is not None and 0 <= index < len(lines):
            node = lines[index]
            sp, end = node.span, node.span.end_pos
            if node.outcome.span.start_pos > node.cond.span.end_pos:
                end = node.outcome.span.start_pos  # the condition, not its `=> outcome`
            text = re.sub(r"\s+", " ", rec.combined.text[sp.start_pos:end]).strip()
            text = text[:-2].rstrip() if text.endswith("=>") else text
            if not move.until.block and text.startswith("until "):
                text = text[len("until "):]  # a one-line until: its span starts at the keyword
            return index, text, file, line
    return (index if index is not None else -1), (m.fired_text or ""), file, line


def _outcome_text(outcome: str, message: str) -> str:
    if outcome == "fail":
        return f'fail "{message}"' if message else "fail"
    if outcome == "stopped":
        if message.startswith("safe stop"):
            return message
        return f"safe stop: {message}" if message else "safe stop"
    return outcome


def statement_word(node) -> str:
    """How the report names an executed statement: ``move``, ``run t``, ``retry``, ``let p``, …"""
    if isinstance(node, ast.MoveStmt):
        return "move"
    if isinstance(node, ast.MoveToStmt):
        return "move to"
    if isinstance(node, ast.RunStmt):
        return f"run {node.task}"
    if isinstance(node, ast.LetStmt):
        return f"let {node.name}"
    return {ast.RetryStmt: "retry", ast.IfStmt: "if"}.get(type(node), type(node).__name__)


def execution_text(rec) -> str:
    """The outcome of an executed move or run: what fired, when, final force and pose."""
    entry = rec.entry
    what = statement_word(entry.node)
    if rec.interrupted and not rec.moves:
        return f"[{entry.number}] {what} → safe stop: interrupted (Ctrl-C), zero velocity commanded"
    moves = rec.moves
    if not moves:
        lets = getattr(rec.result, "lets", None) or {}
        if isinstance(entry.node, ast.LetStmt) and entry.node.name in lets:
            value, unit = lets[entry.node.name]
            return f"[{entry.number}] {what} = {value:.6g}{' ' + unit if unit else ''}"
        return f"[{entry.number}] {what}: no move ran"
    overall = getattr(rec.result, "outcome", None) or moves[-1].outcome
    message = getattr(rec.result, "message", "") or moves[-1].message

    lines = []
    t0, t1 = moves[0].t_start, moves[-1].t_end
    if len(moves) == 1 and isinstance(entry.node, ast.MoveStmt):
        m = moves[0]
        lines.append(f"[{entry.number}] {what} → {_outcome_text(m.outcome, m.message)} after "
                     f"{m.t_end - m.t_start:.2f} s (t = {m.t_end:.2f} s)")
        lines += _move_details(rec, m)
        return "\n".join(lines)
    lines.append(f"[{entry.number}] {what} → {_outcome_text(overall, message)} "
                 f"({len(moves)} move{'s' if len(moves) != 1 else ''}, t = {t0:.2f} → {t1:.2f} s)")
    for i, m in enumerate(moves, 1):
        file, line = _where(rec.combined, m.line)
        lines.append(f"  move {i} ({m.task}, {file}:{line}) → {_outcome_text(m.outcome, m.message)} "
                     f"after {m.t_end - m.t_start:.2f} s")
        lines += _move_details(rec, m)
    return "\n".join(lines)


def _move_details(rec, m) -> list[str]:
    out = []
    fired = fired_until(rec, m)
    if fired:
        _, text, file, line = fired
        out.append(f"      fired  {text or '(line ' + str(line) + ')'}    ({file}:{line})")
    elif m.outcome != "stopped":
        out.append("      fired  (none)")
    out.append("      " + _force_line(m.final))
    out.append("      " + _pose_line(m.final))
    return out


def execution_json(rec) -> dict:
    """One JSON line per execution (``ctl repl --json``); keys as ``ctl run --json`` moves."""
    entry = rec.entry
    moves = []
    for m in rec.moves:
        file, line = _where(rec.combined, m.line)
        fired = fired_until(rec, m)
        moves.append({
            "task": m.task, "file": file, "line": line,
            "fired_line": fired[3] if fired else None,
            "fired_index": fired[0] if fired else None,
            "fired_text": fired[1] if fired else None,
            "outcome": m.outcome, "message": m.message,
            "t_start": m.t_start, "t_end": m.t_end, "final": dict(m.final)})
    overall = getattr(rec.result, "outcome", None) or (rec.moves[-1].outcome if rec.moves else "stopped")
    if rec.interrupted:
        overall = "stopped"
    return {"input": entry.number,
            "statement": statement_word(entry.node).split(" ")[0] if not isinstance(entry.node, ast.MoveToStmt)
            else "move to",
            "outcome": overall, "message": str(getattr(rec.result, "message", "") or ""),
            "interrupted": rec.interrupted, "moves": moves}


def definition_text(node, redefined: bool) -> str:
    """A one-line confirmation of an accepted definition."""
    verb = "redefined" if redefined else "defined"
    if isinstance(node, ast.ParamStmt):
        from ..syntax.printer import expr_text
        return f"param {node.name} = {expr_text(node.value)} ({verb})"
    if isinstance(node, ast.FrameStmt):
        return f"frame {node.name} {verb}"
    if isinstance(node, ast.TaskStmt):
        n = sum(1 for b in node.body if isinstance(b, ast.MoveStmt))
        args = f"({', '.join(p.name for p in node.params)})" if node.params else ""
        return f"task {node.name}{args} {verb}: {n} move{'s' if n != 1 else ''}"
    return f"{type(node).__name__} {verb}"


def outcome_phrase(result) -> str:
    """What an execution did, in its own terms: a single move's outcome, the `until` line that
    fired and when (``next after 0.72 s: y force > 9 N for 0.2 s``), or a run's moves."""
    moves = list(getattr(result, "moves", []) or [])
    if result.outcome == "stopped" or not moves:
        return f"{result.outcome}: {result.message}"
    last = moves[-1]
    said = f' "{last.message}"' if last.outcome == "fail" and last.message else ""
    fired = f": {last.fired_text}" if last.fired_text else ""
    if len(moves) == 1:
        return f"{last.outcome}{said} after {last.t_end - last.t_start:.2f} s{fired}"
    return (f"{len(moves)} moves, the last {last.outcome}{said} at t = {last.t_end:.2f} s{fired}")


def state_text(session, state) -> str:
    """``:state``: where the tool is, how fast, what it feels; what is defined.

    The pose is read now; when the robot has moved on since the last move's final reading (the
    command of that move's last tick is carried out over one more period), that reading is
    shown too, as the move summary printed it, so the two are not mistaken for a disagreement.
    """
    defs = session.defs()
    world = defs[("world",)].text.strip()
    lines = [f"{world}" + (f"    t = {state.t:.2f} s" if state else "")]
    if state is not None:
        p, tw, w = state.pose, state.twist, state.wrench
        lines.append(f"  tool pose    {pose_text(p)}")
        final = _last_final(session)
        spatial = hasattr(p, "z")
        if final is not None and abs(final[0] - state.t) > 1e-9:
            t_end, f = final
            lines.append(f"               (at the end of the last move, t = {t_end:.2f} s: "
                         f"{pose_text(_Final(f) if spatial else _Final(f, planar=True))})")
        if spatial:
            lines.append(f"  tool twist   vx {_f(tw.vx)} mm/s, vy {_f(tw.vy)} mm/s, vz {_f(tw.vz)} mm/s, "
                         f"wx {_f(tw.wx, 4)}, wy {_f(tw.wy, 4)}, wz {_f(tw.wz, 4)} rad/s")
            lines.append(f"  wrench       fx {_f(w.fx)} N, fy {_f(w.fy)} N, fz {_f(w.fz)} N, mx {_f(w.mx)}, "
                         f"my {_f(w.my)}, mz {_f(w.mz)} N*mm  (world axes)")
        else:
            lines.append(f"  tool twist   vx {_f(tw.vx)} mm/s, vy {_f(tw.vy)} mm/s, wz {_f(tw.wz, 4)} rad/s")
            lines.append(f"  wrench       fx {_f(w.fx)} N, fy {_f(w.fy)} N, mz {_f(w.mz)} N*mm  (world axes)")
    else:
        lines.append("  (no world built yet)")
    episode = session.episode()
    lines.append(f"  since the start state: {len(episode)} execution{'s' if len(episode) != 1 else ''}"
                 + (f" ({', '.join('[' + str(r.entry.number) + ']' for r in episode)})" if episode else ""))
    robot = defs.get(("robot",))
    lines.append(f"  robot        {'[' + str(robot.number) + '] robot { … }' if robot else 'default (the paper’s set-up)'}")
    for kind in ("param", "frame", "task"):
        names = [k[1] for k in defs if k[0] == kind]
        if names:
            lines.append(f"  {kind + 's':<12} {', '.join(names)}")
    return "\n".join(lines)


class _Final:
    """A move's final values read as a pose (for :func:`pose_text`)."""

    def __init__(self, final: dict, planar: bool = False):
        keys = (PLANAR if planar else SPATIAL).directions
        for k in keys:
            setattr(self, k, final[k])


def _last_final(session):
    """(t_end, final) of the session's last executed move since the start state, or None."""
    last = getattr(session, "last", None)
    result = getattr(last, "result", None)
    moves = getattr(result, "moves", None) if result is not None else None
    if not moves or not session.episode():
        return None
    m = moves[-1]
    if any(m.final.get(k) is None for k in PLANAR.directions):
        return None
    return m.t_end, m.final


def plan_warnings(plan) -> list:
    """Every warning of a TaskPlan (program-wide and per move)."""
    out = list(getattr(plan, "warnings", []) or [])
    seen = {id(w) for w in out}
    for moves in (getattr(plan, "tasks", {}) or {}).values():
        for m in moves:
            for w in getattr(m, "warnings", []) or []:
                if id(w) not in seen:
                    seen.add(id(w))
                    out.append(w)
    return out


def plan_text(rec) -> str:
    """``:plan``: the last execution's moves as the compiler planned them — the same table and
    prediction lines as ``ctl compile`` (units everywhere), with lines of the text you typed."""
    from ..commands.compile import contour_text, direction_rows, prediction_text, robot_text

    plan = rec.plan
    head, compliance, limits = robot_text(plan.robot)
    out = [f"robot: {head}; {compliance}" + (f"; {limits}" if limits else "")]
    for i, m in enumerate(plan.sequence, 1):
        file, line = _where(rec.combined, m.line)
        f = m.frame
        out.append(f"move {i} ({m.task}, {file}:{line}) in frame {f.name}: origin at {f.origin}, "
                   f"orientation {f.orientation}")
        out.extend(direction_rows(m))
        for name, d in m.directions.items():
            if d.predictions:
                out.append(f"  {name}: {prediction_text(d)}")
        contour = (m.predictions or {}).get("contour")
        if contour:
            out.append(contour_text(contour))
        for u in m.until:
            _, uline = _where(rec.combined, u.line)
            outcome = u.outcome + (f' "{u.message}"' if u.message else "")
            out.append(f"  until {u.text} => {outcome}   (line {uline})")
        for w in m.warnings:
            out.append(f"  warning: {w.message}")
    return "\n".join(out)


def help_text(commands) -> str:
    """``:help``."""
    rows = [f"  :{c.name + ' ' + c.args:<26} {c.help}" for c in commands]
    return "\n".join([
        "Type ctl_lang statements: definitions (world, robot, param, frame, task) are kept and may",
        "be redefined; a move or run executes at once from where the last one left the tool.",
        "A statement may span lines (the prompt shows ... until it is complete); a move with no",
        "`until` waits for one more line — an empty line runs it as it is.",
        "Tab completes; Ctrl-C stops a running move safely or clears the line; Ctrl-D leaves.",
        "",
        "Commands:",
        *rows,
    ])
