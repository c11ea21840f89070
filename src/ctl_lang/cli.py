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

import errno
import os
import sys

from .stopsignals import ignore_stop_signals, install_stop_signals  # first and light: see main()

__all__ = ["main", "EXIT_OK", "EXIT_FAIL", "EXIT_REJECTED", "EXIT_SAFE_STOP", "EXIT_INTERNAL"]

EXIT_OK, EXIT_FAIL, EXIT_REJECTED, EXIT_SAFE_STOP, EXIT_INTERNAL = 0, 1, 2, 3, 4

COMMANDS = ("parse", "check", "fmt", "compile", "run", "reproduce", "sweep", "repl", "identify")


def build_parser() -> "argparse.ArgumentParser":
    import argparse
    import importlib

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


#: What a write to a full, failing or read-only disk raises: the output could not be written
#: (a clean error, exit 2), not a bug of ours.
_OUTPUT_ERRNOS = frozenset(getattr(errno, name) for name in ("ENOSPC", "EDQUOT", "EFBIG", "EIO", "EROFS")
                           if hasattr(errno, name))


def main(argv: list[str] | None = None) -> int:
    """Run ``ctl`` with ``argv``; returns the exit code (also used by the console script)."""
    # SIGTERM and SIGHUP end any command as Ctrl-C does (exit 3, no traceback, never killed by
    # the signal), from before the command's modules load (this module imports nothing heavy);
    # a command that runs a robot takes them over (commands/run.py).
    install_stop_signals(over_ignored=False)
    try:
        return _main(argv)
    except KeyboardInterrupt as exc:  # while the modules of the command were still loading
        return _interrupted(exc)


def _interrupted(exc: KeyboardInterrupt) -> int:
    label = exc.args[0] if exc.args and isinstance(exc.args[0], str) else ""
    _print_error(f"interrupted ({label})" if label and label != "Ctrl-C" else "interrupted")
    return EXIT_SAFE_STOP


def _main(argv: list[str] | None) -> int:
    from .errors import CtlError

    try:
        parser = build_parser()
        args = parser.parse_args(argv)
        if not getattr(args, "handler", None):
            parser.print_help(sys.stderr)
            return EXIT_REJECTED
        code = int(args.handler(args) or 0)
        sys.stdout.flush()  # here, where a full disk is reported, not at the interpreter's exit
        return code
    except SystemExit as exc:  # argparse: --help (0) or misuse (2)
        code = exc.code if isinstance(exc.code, int) else (0 if exc.code is None else EXIT_REJECTED)
        return code
    except CtlError as exc:
        _print_error(exc.render())
        return exc.exit_code
    except KeyboardInterrupt as exc:
        return _interrupted(exc)
    except BrokenPipeError:
        _drop_stdout()
        return EXIT_OK
    except OSError as exc:
        if exc.errno not in _OUTPUT_ERRNOS or os.environ.get("CTL_DEBUG"):
            return _internal(exc)
        _drop_stdout()
        where = f" {exc.filename}" if exc.filename else ""
        _print_error(f"ctl: cannot write the output{where}: {exc.strerror or exc}")
        return EXIT_REJECTED
    except Exception as exc:  # a bug of ours: say so, never a bare traceback
        return _internal(exc)


def _internal(exc: BaseException) -> int:
    if os.environ.get("CTL_DEBUG"):
        raise exc
    from .errors import internal_error_message
    _print_error(internal_error_message(exc))
    return EXIT_INTERNAL


def _print_error(text: str) -> None:
    """``text`` on stderr; a stderr that cannot be written (a full disk) is let go."""
    try:
        print(text, file=sys.stderr)
    except (OSError, ValueError):
        pass


def _drop_stdout() -> None:
    """Point stdout at the null device: what is still buffered for a closed pipe or a full
    disk must not fail again (with a traceback) when the interpreter exits."""
    try:
        devnull = os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, sys.stdout.fileno())
        os.close(devnull)
    except (OSError, ValueError, AttributeError):
        pass


def entry() -> None:
    code = main()
    # The exit code is decided: the interpreter's shutdown (which puts the default action back
    # for the signals Python handled, and takes a while to unload numpy, matplotlib, MuJoCo)
    # must not turn a late SIGTERM into death by the signal.
    ignore_stop_signals()
    sys.exit(code)


if __name__ == "__main__":
    entry()
