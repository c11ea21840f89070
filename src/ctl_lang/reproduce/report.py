# report.py - the reproduction report: one table row per claim, as markdown
"""``DIR/report.md`` and the table ``ctl reproduce`` prints.

One row per claim: id, claim, the paper's figure (and where it is), our theory, our
simulation, the relative error, the tolerance, pass or fail. Numbers carry the claim's unit;
claims about an order (5a, 5b) list their three values.
"""

from __future__ import annotations

import math
from typing import Any, Iterable

from .claims import ClaimResult

__all__ = ["format_value", "table", "report_markdown", "summary_line"]


def format_value(value: Any, unit: str = "") -> str:
    """A value for the table: 3 significant digits, its unit, lists joined by ' / '."""
    if value is None:
        return "—"
    if isinstance(value, (list, tuple)):
        body = " / ".join(format_value(v) for v in value)
        return f"{body} {unit}".strip()
    if isinstance(value, bool):
        return "yes" if value else "no"
    if isinstance(value, (int, float)):
        if math.isnan(value):
            return "—"
        text = f"{value:.3g}" if abs(value) >= 1e-3 or value == 0 else f"{value:.2e}"
        return f"{text} {unit}".strip()
    return str(value)


def _rel(value) -> str:
    if value is None or (isinstance(value, float) and math.isnan(value)):
        return "—"
    return f"{100 * value:.1f} %"


def _escape(text: str) -> str:
    return str(text).replace("|", "\\|")


def table(results: Iterable[ClaimResult]) -> str:
    """The claims table in GitHub markdown."""
    lines = ["| id | claim | paper | theory | simulated | rel. error | tolerance | result |",
             "|---|---|---|---|---|---|---|---|"]
    for r in results:
        c, v = r.claim, r.verdict
        paper = f"{format_value(c.paper, c.unit)} ({c.figure})"
        cells = [c.id, c.claim, paper, format_value(v.theory, c.unit),
                 format_value(v.simulated, c.unit), _rel(v.rel_error), c.tolerance,
                 "**pass**" if v.passed else "**FAIL**"]
        lines.append("| " + " | ".join(_escape(x) for x in cells) + " |")
    return "\n".join(lines)


def summary_line(results: list[ClaimResult], wall_time: float | None = None) -> str:
    passed = sum(1 for r in results if r.verdict.passed)
    text = f"{passed} of {len(results)} claims hold"
    if wall_time is not None:
        text += f" ({wall_time:.1f} s wall time)"
    return text


def report_markdown(results: list[ClaimResult], *, quick: bool, wall_time: float,
                    workers: int, runs: dict, figures: list[str]) -> str:
    """The whole ``report.md``: summary, table, notes per claim, figures, how each run ran."""
    out = ["# ctl_lang against part II of De Schutter & Van Brussel (1988)", "",
           summary_line(results, wall_time) + f" — {len(runs)} runs on {workers} worker"
           f"{'s' if workers != 1 else ''}{', quick subset' if quick else ''}.", "",
           table(results), "", "## Notes", ""]
    for r in results:
        mark = "pass" if r.verdict.passed else "FAIL"
        out.append(f"- **{r.claim.id}** ({mark}): {r.verdict.note}")
    out += ["", "Theory: the closed forms are the compiler's predictions (`ctl compile`); rise "
            "times and overshoots come from the sampled linear loop of the paper's Fig. 3 (the "
            "compiler's stability model) at the plan's rate and the computation delay the runs "
            "use (0 ticks, as `ctl run`).", ""]
    if figures:
        out += ["## Figures", ""]
        out += [f"![{name}]({name})" for name in figures]
        out.append("")
    out += ["## Runs", "", "| run | command | outcome | wall time |", "|---|---|---|---|"]
    for key in sorted(runs):
        d = runs[key]
        outcome = d.outcome if d.ok else "error: " + d.error.splitlines()[0]
        out.append(f"| {key} | `{d.run.command_line()}` | {_escape(outcome)} | {d.wall_time:.2f} s |")
    out.append("")
    return "\n".join(out)
