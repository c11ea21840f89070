# reproduce.py - `ctl reproduce`: run the paper's experiments and say how close we are
"""``ctl reproduce [--out DIR] [--quick] [--json] [--claims ID,...] [--workers N]``.

Runs the experiments of :mod:`ctl_lang.reproduce` (ctl_lang programs with overrides) over the
machine's cores, judges every claim of part II, prints the table (or with ``--json``
``{"claims": [...]}``) and writes ``DIR/report.md`` with the figures. Exit code 0 when every
claim holds, 1 when one fails.
"""

from __future__ import annotations

import sys

__all__ = ["register", "handle"]


def register(subparsers) -> None:
    p = subparsers.add_parser(
        "reproduce", help="hold the runtime against the results of the part II paper",
        description="Run the paper's experiments (position and force steps, approaches, moving "
                    "workpiece, disturbance, contour tracking, peg-in-hole) with ctl_lang's own "
                    "compiler and simulator, and compare each result with the paper and the theory.")
    p.add_argument("--out", metavar="DIR", default="reproduce-out",
                   help="folder for report.md and the PNG figures (default: reproduce-out)")
    p.add_argument("--quick", action="store_true",
                   help="smaller sweeps and shorter contours (every claim is still judged)")
    p.add_argument("--json", action="store_true", help='print {"claims": [...]} instead of the table')
    p.add_argument("--claims", metavar="ID,...", help="judge only these claims, e.g. 1,2,7")
    p.add_argument("--workers", type=int, metavar="N", help="worker processes (default: one per core)")
    p.add_argument("--no-figures", action="store_true", help="skip the PNG figures")
    p.set_defaults(handler=handle)


def handle(args) -> int:
    from ..errors import CtlError, Diagnostic
    from ..reproduce import reproduce, select_claims
    from ..reproduce.report import summary_line, terminal_table
    from .common import output_folder, print_json

    ids = [s.strip() for s in args.claims.split(",") if s.strip()] if args.claims else None
    if args.workers is not None and args.workers < 1:
        raise CtlError(Diagnostic("--workers must be at least 1", file="<command line>"))
    try:  # the claims asked for, before anything runs (a KeyError later is not a usage error)
        select_claims(ids)
    except KeyError as exc:
        from ..reproduce.claims import claim_ids
        raise CtlError(Diagnostic(f"--claims: no claim {exc.args[0]}", file="<command line>",
                                  hint="claims are " + ", ".join(claim_ids()))) from None
    if args.out is not None:  # before the runs: a bad folder found after them lost minutes of work
        output_folder(args.out, "--out", ("report.md",))
    result = reproduce(args.out, quick=args.quick, workers=args.workers, claim_ids=ids,
                       figures=not args.no_figures)
    if args.json:
        print_json({"claims": result.to_json()["claims"]})
    else:
        print(terminal_table(result.results))  # the whole Markdown table is in report.md
        print()
        where = f"; report: {result.report}" if result.report else ""
        if result.figures:
            where += f" (figures and their data as CSV beside it)"
        print(summary_line(result.results, result.wall_time) + where)
    failed = [r.claim.id for r in result.results if not r.verdict.passed]
    if failed and not args.json:
        print("failing: " + ", ".join(failed), file=sys.stderr)
    return 0 if not failed else 1
