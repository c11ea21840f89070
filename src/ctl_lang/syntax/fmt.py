# fmt.py - the canonical source form of a program (`ctl fmt`), comments kept
"""Print a program in canonical ctl_lang style.

The style:

* 4 spaces of indentation per block; one statement or block item per line; ``{`` ends the
  line that opens a block and ``}`` stands on a line of its own (``} until …`` continues a move);
  an empty block is written ``{}``.
* One blank line between top-level statements (consecutive ``param`` lines, and consecutive
  ``run`` lines, stay together) and between the moves and runs of a task; no other blank lines,
  except that a blank line written after a top-level comment is kept.
* Within a move the direction labels are padded so that the kinds line up (``x:  velocity``,
  ``az: track``); within an ``until { … }`` block the ``=>`` arrows line up, one line each.
  A one-line ``until`` leaves out ``=> next`` (it is the default).
* Lists inside a line are separated by ``, `` (world parameters, position loop, per-direction
  compliance, gains, task parameters and run arguments); operators have a space on each side;
  expressions keep the numbers as written and the fewest parentheses (see ``printer.py``).
* Comments are kept when the source text is given: a comment on a line of its own stays on a
  line of its own before the code that followed it, indented like that code; a comment after
  code stays at the end of the line that its code is printed on; the trailing comments of
  consecutive lines start in one column, two spaces after the longest code of the run.

``parse(format_program(p)) == p`` (positions aside) and formatting is idempotent; both are
property-tested.
"""

from __future__ import annotations

import re
from typing import NamedTuple, Optional

from ..errors import source_lines
from . import ast
from .printer import cond_text, expr_text

__all__ = ["format_program", "format_source", "comments_of", "INDENT"]

INDENT = "    "


class _Line(NamedTuple):
    """One output line: indentation level, text, the source line it came from, its comment."""

    level: int
    text: str
    anchor: Optional[int]  # None for a blank separator line
    comment: str = ""  # a trailing comment (aligned with its neighbours' when printed)


class Comment(NamedTuple):
    """A comment of the source: its line, its text (with ``#``) and whether code precedes it."""

    line: int
    text: str
    trailing: bool


_COMMENT_OR_STRING = re.compile(r'"[^"\n]*"?|#[^\n]*')


def comments_of(text: str) -> list[Comment]:
    """Every ``#`` comment of ``text`` (a ``#`` inside a string is not one)."""
    out = []
    for number, line in enumerate(source_lines(text), 1):  # the parser's lines
        if "#" not in line:
            continue
        for m in _COMMENT_OR_STRING.finditer(line):
            if m.group().startswith("#"):
                out.append(Comment(number, m.group().rstrip(), bool(line[: m.start()].strip())))
                break
    return out


# ---- statements to lines -----------------------------------------------------------------------

def _kwargs(items) -> str:
    return ", ".join(f"{k.name} = {expr_text(k.value)}" for k in items)


def _block(level: int, head: str, node: ast.Node, body: list[_Line], tail: str = "}") -> list[_Line]:
    if not body:
        return [_Line(level, f"{head} {{}}" + (tail[1:] if tail != "}" else ""), node.span.line)]
    return [_Line(level, f"{head} {{", node.span.line), *body, _Line(level, tail, node.span.end_line)]


def _world(s: ast.WorldStmt, level: int) -> list[_Line]:
    target = s.name if s.path is None else f'"{s.path}"'
    text = f"world {target}"
    if s.params:
        text += f" {{ {_kwargs(s.params)} }}"
    return [_Line(level, text, s.span.line)]


def _robot_item(item) -> str:
    if isinstance(item, ast.PositionLoop):
        return f"position_loop {_kwargs(item.params)}"
    if isinstance(item, ast.Compliance):
        if item.value is not None:
            return f"compliance {expr_text(item.value)}"
        parts = [f"{d.direction}: {expr_text(d.value)}" for d in item.per_direction]
        if item.centre is not None:
            parts.append(f"centre at {expr_text(item.centre)}")
        return f"compliance {{ {', '.join(parts)} }}"
    if isinstance(item, ast.Setting):
        return f"{item.key} {expr_text(item.value)}"
    if isinstance(item, ast.Limit):
        return f"limit {item.kind} {expr_text(item.value)}"
    if isinstance(item, ast.RobotChoice):
        return f"{item.key} {item.value}"
    raise TypeError(f"not a robot item: {type(item).__name__}")


def _robot(s: ast.RobotStmt, level: int) -> list[_Line]:
    body = []
    for item in s.items:
        if isinstance(item, ast.Compliance) and (len(item.per_direction) > 3 or item.centre is not None):
            body.extend(_spatial_compliance(item, level + 1))
        else:
            body.append(_Line(level + 1, _robot_item(item), item.span.line))
    return _block(level, "robot", s, body)


def _spatial_compliance(item: ast.Compliance, level: int) -> list[_Line]:
    """Six compliances (and a centre) as DESIGN.md writes them: translations on the first line,
    rotations on the next, the centre last, aligned after the brace."""
    groups = [[d for d in item.per_direction if not d.direction.startswith("a")],
              [d for d in item.per_direction if d.direction.startswith("a")]]
    texts = [("  ".join(f"{d.direction}: {expr_text(d.value)}" for d in g), g[0].span.line) for g in groups if g]
    if item.centre is not None:
        texts.append((f"centre at {expr_text(item.centre)}", item.centre.span.line))
    head, pad = "compliance { ", " " * len("compliance { ")
    lines = [_Line(level, (head if k == 0 else pad) + text + (" }" if k == len(texts) - 1 else ""), line)
             for k, (text, line) in enumerate(texts)]
    return lines


def _param(s: ast.ParamStmt, level: int) -> list[_Line]:
    return [_Line(level, f"param {s.name} = {expr_text(s.value)}", s.span.line)]


def _frame_item(item) -> str:
    if isinstance(item, ast.OriginTool):
        return "origin at tool"
    if isinstance(item, ast.OriginWorld):
        point = [item.x, item.y] + ([item.z] if item.z is not None else [])
        return f"origin at world ({', '.join(expr_text(c) for c in point)})"
    if isinstance(item, ast.Orientation):
        if item.kind == "tracked":
            return "orientation tracked"
        if item.kind == "tool":
            return "orientation fixed to tool"
        return "orientation fixed to world" + (f" {expr_text(item.angle)}" if item.angle is not None else "")
    if isinstance(item, ast.Constraint):
        return f"constrain {item.subject} orientation fixed to world"
    if isinstance(item, ast.Feedforward):
        return f"feedforward {item.direction} {expr_text(item.value)}" + (" in world" if item.in_world else "")
    raise TypeError(f"not a frame item: {type(item).__name__}")


def _frame(s: ast.FrameStmt, level: int) -> list[_Line]:
    body = [_Line(level + 1, _frame_item(i), i.span.line) for i in s.items]
    return _block(level, f"frame {s.name}", s, body)


def _law(law: Optional[ast.Law]) -> str:
    if law is None:
        return ""
    return f" using {law.name}" + (f"({_kwargs(law.args)})" if law.args else "")


def _outcome(o: ast.Outcome) -> str:
    if o.kind == "fail" and o.message is not None:
        return f'fail "{o.message}"'
    return o.kind


def _until_line(line: ast.UntilLine) -> str:
    text = cond_text(line.cond, tail=True)
    if line.duration is not None:
        if isinstance(line.cond, (ast.BoolOp, ast.Not)):  # the `for` holds the whole line: say so
            text = f"({text})"
        text += f" for {expr_text(line.duration)}"
    return text


def _move(s: ast.MoveStmt, level: int) -> list[_Line]:
    directions = [i for i in s.items if isinstance(i, (ast.VelocityDir, ast.ForceDir, ast.TrackDir))]
    width = max((len(d.direction) + 1 for d in directions), default=0)
    body = []
    for item in s.items:
        if isinstance(item, (ast.VelocityDir, ast.ForceDir, ast.TrackDir)):
            label = f"{item.direction}:".ljust(width)
            if isinstance(item, ast.VelocityDir):
                rest = f"velocity {expr_text(item.value)}"
            elif isinstance(item, ast.ForceDir):
                rest = f"force {expr_text(item.value)}{_law(item.law)}"
                if item.limit is not None:
                    rest += f" limit {expr_text(item.limit)}"
            else:
                rest = f"track on {item.source}{_law(item.law)}"
            text = f"{label} {rest}"
        else:
            text = _frame_item(item)
        body.append(_Line(level + 1, text, item.span.line))
    head = f"move compliantly in {s.frame}"
    u = s.until
    if u is None:
        return _block(level, head, s, body)
    if not u.block:
        line = u.lines[0]
        tail = f"until {_until_line(line)}"
        if line.outcome.kind != "next":
            tail += f" => {_outcome(line.outcome)}"
        if not body:
            return [_Line(level, f"{head} {{}} {tail}", s.span.line)]
        return [_Line(level, f"{head} {{", s.span.line), *body, _Line(level, f"}} {tail}", u.span.line)]
    opening = [_Line(level, f"{head} {{", s.span.line), *body] if body else []
    conds = [_until_line(line) for line in u.lines]
    arrow = max((len(c) for c in conds), default=0)
    lines = [_Line(level + 1, f"{c.ljust(arrow)} => {_outcome(line.outcome)}", line.span.line)
             for c, line in zip(conds, u.lines)]
    if not body:
        first = f"{head} {{}} until {{" if lines else f"{head} {{}} until {{}}"
        out = [_Line(level, first, s.span.line)]
    else:
        out = opening + [_Line(level, "} until {" if lines else "} until {}", u.span.line)]
    if lines:
        out += lines + [_Line(level, "}", u.span.end_line)]
    return out


def _move_to(s: ast.MoveToStmt, level: int) -> list[_Line]:
    head = f"move to {s.frame} ({', '.join(expr_text(v) for v in s.target)}) at {expr_text(s.speed)}"
    u = s.until
    if u is None:
        return [_Line(level, head, s.span.line)]
    if not u.block:
        line = u.lines[0]
        tail = f"until {_until_line(line)}"
        if line.outcome.kind != "next":
            tail += f" => {_outcome(line.outcome)}"
        return [_Line(level, f"{head} {tail}", s.span.line)]
    if not u.lines:
        return [_Line(level, f"{head} until {{}}", s.span.line)]
    conds = [_until_line(line) for line in u.lines]
    arrow = max(len(c) for c in conds)
    return [_Line(level, f"{head} until {{", s.span.line),
            *(_Line(level + 1, f"{c.ljust(arrow)} => {_outcome(line.outcome)}", line.span.line)
              for c, line in zip(conds, u.lines)),
            _Line(level, "}", u.span.end_line)]


def _run(s: ast.RunStmt, level: int) -> list[_Line]:
    text = f"run {s.task}"
    if s.args:
        text += "(" + ", ".join((f"{a.name} = " if a.name else "") + expr_text(a.value) for a in s.args) + ")"
    return [_Line(level, text, s.span.line)]


def _task(s: ast.TaskStmt, level: int) -> list[_Line]:
    head = f"task {s.name}"
    if s.params:
        head += "(" + ", ".join(p.name + (f" = {expr_text(p.default)}" if p.default is not None else "")
                                for p in s.params) + ")"
    body: list[_Line] = []
    for i, item in enumerate(s.body):
        if i:
            body.append(_Line(0, "", None))
        body += _statement(item, level + 1)
    return _block(level, head, s, body)


def _items(items, level: int) -> list[_Line]:
    """The statements of a ``retry``/``if`` block, one after the other (no blank lines)."""
    out: list[_Line] = []
    for item in items:
        out += _statement(item, level)
    return out


def _branches(level: int, node: ast.Node, parts) -> list[_Line]:
    """``head {`` items ``} keyword {`` items … ``}``: a statement of one or more blocks."""
    out: list[_Line] = []
    for k, (opening, items) in enumerate(parts):
        body = _items(items, level + 1)
        anchor = items[0].span.line if (k and items) else node.span.line
        if k == 0:
            out.append(_Line(level, f"{opening} {{", node.span.line))
        else:
            out.append(_Line(level, f"}} {opening} {{", anchor))
        out += body
    out.append(_Line(level, "}", node.span.end_line))
    return out


def _retry(s: ast.RetryStmt, level: int) -> list[_Line]:
    parts = [(f"retry {expr_text(s.times)} times", s.body)]
    if s.on_fail is not None:
        parts.append(("on fail", s.on_fail))
    return _branches(level, s, parts)


def _if(s: ast.IfStmt, level: int) -> list[_Line]:
    head = f"if {cond_text(s.cond)}"
    if s.orelse is not None and len(s.orelse) == 1 and isinstance(s.orelse[0], ast.IfStmt):
        # `else if`: the nested statement's lines follow `} else `
        lines = _branches(level, s, [(head, s.body)])[:-1]
        nested = _if(s.orelse[0], level)
        return lines + [nested[0]._replace(text="} else " + nested[0].text)] + nested[1:]
    parts = [(head, s.body)]
    if s.orelse is not None:
        parts.append(("else", s.orelse))
    return _branches(level, s, parts)


def _let(s: ast.LetStmt, level: int) -> list[_Line]:
    return [_Line(level, f"let {s.name} = {expr_text(s.value)}", s.span.line)]


_GROUPED = (ast.ParamStmt, ast.RunStmt, ast.LetStmt)

_PRINTERS = {
    ast.WorldStmt: _world, ast.RobotStmt: _robot, ast.ParamStmt: _param, ast.FrameStmt: _frame,
    ast.TaskStmt: _task, ast.RunStmt: _run, ast.MoveStmt: _move, ast.MoveToStmt: _move_to,
    ast.RetryStmt: _retry, ast.IfStmt: _if, ast.LetStmt: _let,
}


def _statement(s, level: int) -> list[_Line]:
    printer = _PRINTERS.get(type(s))
    if printer is None:
        raise TypeError(f"the formatter has no rule for {type(s).__name__}")
    return printer(s, level)


# ---- putting lines and comments together -------------------------------------------------------

def format_program(program: ast.Program, source: str | None = None) -> str:
    """Canonical source of ``program``; with ``source`` (the text it was parsed from), its
    comments are kept."""
    lines: list[_Line] = []
    previous = None
    for stmt in program.statements:
        if previous is not None and not (type(stmt) is type(previous) and type(stmt) in _GROUPED):
            lines.append(_Line(0, "", None))
        lines += _statement(stmt, 0)
        previous = stmt
    comments = comments_of(source) if source else []
    if comments:
        lines = _with_comments(lines, comments, source_lines(source))
    return "".join(line + "\n" for line in _print_lines(lines))


def _print_lines(lines: list[_Line]) -> list[str]:
    """Indent the lines; trailing comments of consecutive lines start in one column, two spaces
    after the longest code of the run (as gofmt does); a line without one ends the run."""
    out: list[str] = []
    run: list[tuple[str, str]] = []

    def flush():
        width = max(len(code) for code, _ in run)
        out.extend((code.ljust(width) + "  " + comment).rstrip() for code, comment in run)
        run.clear()

    for line in lines:
        code = (INDENT * line.level + line.text).rstrip() if line.text else ""
        if line.comment:
            run.append((code, line.comment))
            continue
        if run:
            flush()
        out.append(code)
    if run:
        flush()
    return out


def format_source(text: str, path: str = "<input>") -> str:
    """Parse ``text`` and print it canonically, comments kept (raises CtlSyntaxError)."""
    from ..errors import CtlSyntaxError
    from .parser import parse, too_deep
    program = parse(text, path)
    try:
        return format_program(program, text)
    except RecursionError:
        raise CtlSyntaxError(too_deep(path), text) from None


def _with_comments(lines: list[_Line], comments: list[Comment], source_lines: list[str]) -> list[_Line]:
    code = [i for i, l in enumerate(lines) if l.anchor is not None]
    trailing: dict[int, list[str]] = {}
    own = [c for c in comments if not c.trailing]
    for c in comments:
        if c.trailing:
            target = code[0]
            for i in code:
                if lines[i].anchor <= c.line:
                    target = i
            trailing.setdefault(target, []).append(c.text)
    out: list[_Line] = []
    k = 0
    for i, line in enumerate(lines):
        if line.anchor is not None:
            level = line.level + (1 if line.text.startswith("}") else 0)
            while k < len(own) and own[k].line < line.anchor:
                out.append(_Line(level, own[k].text, own[k].line))
                if level == 0 and _blank_after(source_lines, own[k].line) and not (
                        k + 1 < len(own) and own[k + 1].line == own[k].line + 1):
                    out.append(_Line(0, "", None))
                k += 1
        if i in trailing:
            line = line._replace(comment="  ".join(trailing[i]))
        out.append(line)
    while k < len(own):
        if out and out[-1].text:
            out.append(_Line(0, "", None))
        out.append(_Line(0, own[k].text, own[k].line))
        k += 1
    # a comment put between a separator and its statement must not leave two blank lines
    cleaned: list[_Line] = []
    for line in out:
        if line.anchor is None and (not cleaned or cleaned[-1].anchor is None):
            continue
        cleaned.append(line)
    while cleaned and cleaned[-1].anchor is None:
        cleaned.pop()
    return cleaned


def _blank_after(source_lines: list[str], line: int) -> bool:
    return line < len(source_lines) and not source_lines[line].strip()
