# cli.py - the `ctl` command: argument parsing, dispatch, exit codes, error display
"""Entry point of the ``ctl`` command.

Each subcommand lives in its own module of :mod:`ctl_lang.commands` with two functions:
``register(subparsers)`` adds its parser (and sets ``handler``), and the handler returns the
exit code. Command modules import heavy libraries (pymunk, matplotlib, scipy) inside their
handlers only, so ``ctl check`` starts fast.

Exit codes (the same for every command): 0 ok; 1 a task ended in ``fail``; 2 the program was
rejected or the command misused; 3 a safe stop; 4 an internal error (a bug of ours).
"""

from __future__ import annotations

import argparse
import importlib
import os
import sys

from .errors import CtlError, internal_error_message

__all__ = ["main", "EXIT_OK", "EXIT_FAIL", "EXIT_REJECTED", "EXIT_SAFE_STOP", "EXIT_INTERNAL"]

EXIT_OK, EXIT_FAIL, EXIT_REJECTED, EXIT_SAFE_STOP, EXIT_INTERNAL = 0, 1, 2, 3, 4

COMMANDS = ("parse", "check", "fmt", "compile", "run", "reproduce", "sweep", "repl", "identify")


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="ctl",
        description="ctl_lang: write and run compliant-motion (force-controlled) robot tasks.",
        epilog="exit codes: 0 ok, 1 a task failed, 2 program rejected or bad usage, 3 safe stop, "
               "4 internal error",
    )
    from . import __version__
    parser.add_argument("--version", action="version", version=f"ctl_lang {__version__}")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")
    for name in COMMANDS:
        try:
            module = importlib.import_module(f".commands.{name}", __package__)
        except ModuleNotFoundError as exc:
            if exc.name and exc.name.endswith(f"commands.{name}"):
                continue  # a command not built yet
            raise
        module.register(sub)
    return parser


def main(argv: list[str] | None = None) -> int:
    """Run ``ctl`` with ``argv``; returns the exit code (also used by the console script)."""
    try:
        parser = build_parser()
        args = parser.parse_args(argv)
        if not getattr(args, "handler", None):
            parser.print_help(sys.stderr)
            return EXIT_REJECTED
        return int(args.handler(args) or 0)
    except SystemExit as exc:  # argparse: --help (0) or misuse (2)
        code = exc.code if isinstance(exc.code, int) else (0 if exc.code is None else EXIT_REJECTED)
        return code
    except CtlError as exc:
        print(exc.render(), file=sys.stderr)
        return exc.exit_code
    except KeyboardInterrupt:
        print("interrupted", file=sys.stderr)
        return EXIT_SAFE_STOP
    except BrokenPipeError:
        return EXIT_OK
    except Exception as exc:  # a bug of ours: say so, never a bare traceback
        if os.environ.get("CTL_DEBUG"):
            raise
        print(internal_error_message(exc), file=sys.stderr)
        return EXIT_INTERNAL


def entry() -> None:
    sys.exit(main())


if __name__ == "__main__":
    entry()
