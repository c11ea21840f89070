# repl.py - `ctl repl [--world NAME] [FILE]`: the interactive session (see ctl_lang.repl)
from __future__ import annotations

from .common import seconds_value, seed_value

__all__ = ["register"]

DESCRIPTION = """\
Author compliant tasks interactively. Definitions (world, robot, param, frame, task) are kept
and may be redefined; a move or run executes at once from where the last one left the tool,
and prints which until line fired, when, and the final force and pose. :help lists the
commands (:save FILE writes the session as a program that `ctl run` replays).

When stdin is not a terminal, statements and commands are read from it (scripted sessions)."""


def register(subparsers) -> None:
    p = subparsers.add_parser("repl", help="interactive session against a persistent world",
                              description=DESCRIPTION,
                              formatter_class=__import__("argparse").RawDescriptionHelpFormatter)
    p.add_argument("file", nargs="?", metavar="FILE",
                   help="a program whose statements are entered first (its moves run)")
    p.add_argument("--world", metavar="NAME",
                   help="the world to start in (default: wall; a `world` statement changes it)")
    p.add_argument("--seed", type=seed_value, default=0, help="seed of the sensor noise, 0 to 2**32-1 (default 0)")
    p.add_argument("--backend", default=None, metavar="NAME",
                   help="robot backend (default: pymunk for a planar world, mujoco for a spatial one)")
    p.add_argument("--max-time", type=seconds_value, metavar="S",
                   help="safe stop when one entry runs beyond S seconds of simulated time (useful "
                        "in scripts, where no Ctrl-C can stop a move that never ends)")
    p.add_argument("--json", action="store_true",
                   help="scripted mode: one JSON line per executed move/run or error on stdout "
                        "(other messages go to stderr)")
    p.add_argument("--strict", action="store_true",
                   help="scripted mode: stop at the first rejected entry with exit code 2")
    p.add_argument("--echo", action="store_true",
                   help="scripted mode: print each entry with its prompt, like a transcript")
    p.set_defaults(handler=_run)


def _run(args) -> int:
    from ..repl import main
    from ..runtime.supervise import install_stop_signals

    install_stop_signals()  # SIGTERM / SIGHUP: a running move stops safely, then the session ends (exit 3)
    return main(args.file, world=args.world, seed=args.seed, backend=args.backend,
                json_lines=args.json, strict=args.strict, echo=args.echo,
                max_time=args.max_time)
