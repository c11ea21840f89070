# fmt.py - `ctl fmt FILE [--check | --write]`: print a program in canonical style
from __future__ import annotations

import difflib
import sys

from .common import replace_file
from .parse import read_source

__all__ = ["register", "run"]


def register(subparsers) -> None:
    p = subparsers.add_parser("fmt", help="print a program in canonical style (comments kept)",
                              description="Print a program in canonical style: 4-space indent, one "
                              "item per line, blank lines between statements, comments kept. "
                              "With --check, print a diff and exit 1 when the file is not canonical.")
    p.add_argument("file", metavar="FILE", help="the program (.ctl), or - for standard input")
    mode = p.add_mutually_exclusive_group()
    mode.add_argument("--check", action="store_true",
                      help="do not print the program; exit 1 (with a diff) when it is not canonical")
    mode.add_argument("-w", "--write", action="store_true", help="rewrite FILE in place")
    p.set_defaults(handler=run)


def run(args) -> int:
    from ..syntax.fmt import format_source

    path = "<stdin>" if args.file == "-" else args.file
    text = read_source(args.file)
    canonical = format_source(text, path)
    if args.check:
        if canonical == text:
            return 0
        sys.stdout.writelines(difflib.unified_diff(text.splitlines(True), canonical.splitlines(True),
                                                   f"{path} (as written)", f"{path} (canonical)"))
        print(f"{path}: not in canonical style; `ctl fmt --write {path}` rewrites it", file=sys.stderr)
        return 1
    if args.write and args.file != "-":
        if canonical != text:
            replace_file(args.file, canonical)
        return 0
    sys.stdout.write(canonical)
    return 0
