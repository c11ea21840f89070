# check.py - `ctl check FILE [--json]`: parse and check a program, report every problem
from __future__ import annotations

import sys

from ..errors import CtlError, render
from .common import print_json
from .parse import read_source

__all__ = ["register", "run", "error_records"]


def register(subparsers) -> None:
    p = subparsers.add_parser("check", help="check a program: syntax, names, directions, units",
                              description="Parse and check a program and report every problem "
                              "(errors and warnings) with its place. Exit 0 when the program is "
                              "accepted (warnings allowed), 2 when it is rejected.")
    p.add_argument("file", metavar="FILE", help="the program (.ctl), or - for standard input")
    p.add_argument("--json", action="store_true",
                   help='print {"ok", "errors", "warnings"} with one record (file, line, col, '
                        "message, hint, code) per problem")
    p.set_defaults(handler=run)


def run(args) -> int:
    from ..check import check
    from ..compiler import compile_warnings
    from ..syntax import parse

    path = "<stdin>" if args.file == "-" else args.file
    try:
        text = read_source(args.file)  # inside: an unreadable file gets its JSON answer too
        checked = check(parse(text, path), text, path)
        # the compiler's verdicts too (unstable laws are errors; approach speed over the
        # velocity limit, contact that will be lost, ... are warnings), without running anything
        warnings = sorted(checked.warnings + compile_warnings(checked), key=lambda d: (d.line, d.col))
        _check_world_file(checked.program, path)  # a broken TOML world: its file, line and problem
    except CtlError as exc:
        if not args.json:
            raise
        _print_json(False, error_records(exc), [])
        return exc.exit_code
    if args.json:
        _print_json(True, [], [_record(w.as_record(), "warning") for w in warnings])
        return 0
    if warnings:
        print(render(warnings, text), file=sys.stderr)
    n = len(warnings)
    print(f"{path}: ok" + (f" ({n} warning{'s' if n != 1 else ''})" if n else ""))
    return 0


def _check_world_file(program, path: str) -> None:
    """Read the program's planar world file as `ctl run` will, so that a mistake in it (a TOML
    syntax error, an unknown key, a bad value) is found by `ctl check` too; raises its WorldError,
    which names the world file, line and column."""
    import os

    from ..backends.worlds import load_world_file
    from ..syntax import ast
    world = next((s for s in program.statements if isinstance(s, ast.WorldStmt)), None)
    if world is None or world.path is None or not world.path.lower().endswith(".toml"):
        return
    file = world.path
    if not os.path.isabs(file) and path not in ("<input>", "<stdin>", "-"):
        file = os.path.join(os.path.dirname(path), file)
    if os.path.isfile(file):  # a missing file is the compiler's error, at the `world` statement
        load_world_file(file)


#: the keys of every JSON record (README, Commands of the front end); null where unknown
_KEYS = ("file", "line", "col", "end_col", "message", "hint", "severity", "code")


def error_records(exc: CtlError) -> list[dict]:
    """The records of a rejected program, as `--json` outputs give them (check, compile, run)."""
    return [_record(r, _default_code(exc)) for r in exc.records()]


def _record(record: dict, code: str) -> dict:
    """``record`` with every documented key, and a ``code`` for the kinds that carry none."""
    out = {key: record.get(key) for key in _KEYS}
    out.update({k: v for k, v in record.items() if k not in out})
    out["severity"] = out["severity"] or "error"
    out["code"] = out["code"] or code
    return out


def _default_code(exc: CtlError) -> str:
    from ..errors import CtlRuntimeError, CtlSemanticError, CtlSyntaxError
    if isinstance(exc, CtlSyntaxError):
        return "syntax"
    if isinstance(exc, CtlRuntimeError):  # a world file that cannot be read, or is wrong
        return "world-file"
    if isinstance(exc, CtlSemanticError):
        return "semantic"
    return "input"  # the program file itself: missing, unreadable, not text


def _print_json(ok: bool, errors: list[dict], warnings: list[dict]) -> None:
    print_json({"ok": ok, "errors": errors, "warnings": warnings})
