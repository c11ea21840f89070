# parse.py - `ctl parse FILE [--json]`: show the syntax tree of a program
from __future__ import annotations

import sys

from .common import print_json, read_program, read_stdin

__all__ = ["register", "run"]


def register(subparsers) -> None:
    p = subparsers.add_parser("parse", help="parse a program and print its syntax tree",
                              description="Parse a program and print its syntax tree: an indented "
                              "outline with line:col of every node, or JSON with --json. "
                              "Exit 0 when the program parses, 2 on a syntax error.")
    p.add_argument("file", metavar="FILE", help="the program (.ctl), or - for standard input")
    p.add_argument("--json", action="store_true", help="print the tree as JSON")
    p.set_defaults(handler=run)


def read_source(path: str) -> str:
    """The program text of FILE, or of standard input for ``-``."""
    return read_stdin() if path == "-" else read_program(path)


def run(args) -> int:
    from ..syntax import parse
    from ..syntax.dump import dump_json, dump_text

    text = read_source(args.file)
    program = parse(text, "<stdin>" if args.file == "-" else args.file)
    if args.json:
        print_json(dump_json(program))
    else:
        sys.stdout.write(dump_text(program))
    return 0
