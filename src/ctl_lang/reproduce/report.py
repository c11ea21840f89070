# report.py - the reproduction report: one table row per claim, as markdown
"""``DIR/report.md`` and the table ``ctl reproduce`` prints.

One row per claim: id, claim, the paper's figure (and where it is), our theory, our
simulation, the relative error, the tolerance, pass or fail. Numbers carry the claim's unit;
claims about an order (5a, 5b) list their three values. The terminal gets a compact form of it
(:func:`terminal_table`, fitted to the terminal's width); ``report.md`` the whole Markdown table,
stamped with the ctl_lang version, the git commit (when run from a checkout), the seeds and
the date, and the list of runs with a command that repeats each one as printed.
"""

from __future__ import annotations

import math
from typing import Any, Iterable

from .claims import ClaimResult

__all__ = ["format_value", "table", "terminal_table", "report_markdown", "summary_line", "stamp",
           "what_happened"]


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


def terminal_table(results: Iterable[ClaimResult], width: int | None = None) -> str:
    """The claims as an aligned plain-text table that fits ``width`` columns (default: the
    terminal's): id, result, simulated, paper, and the claim cut to the space left."""
    import shutil

    width = width or shutil.get_terminal_size((100, 24)).columns
    rows = []
    for r in results:
        c, v = r.claim, r.verdict
        rows.append((c.id, "pass" if v.passed else "FAIL", format_value(v.simulated, c.unit),
                     format_value(c.paper, c.unit), c.claim))
    header = ("id", "result", "simulated", "paper", "claim")
    widths = [max(len(h), *(len(row[i]) for row in rows)) if rows else len(h)
              for i, h in enumerate(header)]
    fixed = sum(widths[:4]) + 2 * 4
    room = max(20, width - fixed - 1)

    def cut(text: str) -> str:
        return text if len(text) <= room else text[:room - 1] + "…"

    def line(cells) -> str:
        head = "  ".join(cell.ljust(w) for cell, w in zip(cells[:4], widths[:4]))
        return (head + "  " + cut(cells[4])).rstrip()
    out = [line(header), line(tuple("-" * w for w in widths[:4]) + ("-" * min(room, widths[4]),))]
    out += [line(row) for row in rows]
    return "\n".join(out)


def stamp(runs: dict) -> str:
    """One line saying what produced the report: version, commit, seeds, date (UTC)."""
    import datetime

    from .. import __version__

    seeds = sorted({d.run.seed for d in runs.values()}) if runs else []
    commit = _git_commit()
    parts = [f"ctl_lang {__version__}"]
    if commit:
        parts.append(f"commit {commit}")
    parts.append("seed " + ", ".join(str(s) for s in seeds) if seeds else "no runs")
    parts.append(datetime.datetime.now(datetime.timezone.utc).strftime("%Y-%m-%d %H:%M UTC"))
    return " · ".join(parts)


def _git_commit() -> str | None:
    """The commit of the checkout ctl_lang runs from (with ``+ local changes``), or None."""
    import subprocess
    from pathlib import Path

    here = Path(__file__).resolve().parent
    try:
        head = subprocess.run(["git", "rev-parse", "--short=12", "HEAD"], cwd=here,
                              capture_output=True, text=True, timeout=5)
        if head.returncode != 0:
            return None
        dirty = subprocess.run(["git", "status", "--porcelain", "--untracked-files=no"], cwd=here,
                               capture_output=True, text=True, timeout=5)
    except (OSError, subprocess.SubprocessError):
        return None
    return head.stdout.strip() + (" + local changes" if dirty.stdout.strip() else "")


def what_happened(data) -> str:
    """A run's outcome for the runs table. A run that ended `done` while its last move asked for
    a force it no longer had (the contact lost, or never made) says so: `done` alone hides it."""
    if not data.ok:
        return "error: " + data.error.splitlines()[0]
    text = data.outcome + (f": {data.message}" if data.outcome != "done" and data.message else "")
    trace = data.trace or {}
    if data.outcome == "done" and "fy" in trace and "sp_y" in trace and len(trace["t"]):
        setpoint = _force_setpoints(data, trace, "y")
        note = _contact_at_end(trace["t"], trace["fy"], setpoint)
        if note:
            text += " — " + note
    return text


def _force_setpoints(data, trace, direction: str):
    """The trace's setpoint of ``direction`` where the move controls its force, else nan (a
    velocity direction's setpoint is a speed, not a force)."""
    import numpy as np

    from .claims import _force_direction

    move = np.asarray(trace["move"], dtype=int)
    out = np.full(len(move), np.nan)
    for k in np.unique(move):
        try:
            mode = _force_direction(data, int(k), direction).get("mode")
        except (IndexError, KeyError, TypeError):
            continue
        if mode == "force":
            rows = move == k
            out[rows] = np.asarray(trace[f"sp_{direction}"], dtype=float)[rows]
    return out


LOST_SHARE = 0.05  # a force below this share of its setpoint is no contact


def _contact_at_end(t, force, setpoint) -> str | None:
    """What the contact was at the end, when the last tick asked for a force it did not have:
    when it was lost (the force at half the setpoint before), or that it was never made."""
    import numpy as np

    t, force, setpoint = (np.asarray(a, dtype=float) for a in (t, force, setpoint))
    sp = setpoint[-1]
    if not (np.isfinite(sp) and sp > 0.5 and force[-1] < LOST_SHARE * sp):
        return None
    asked = np.isfinite(setpoint) & (setpoint > 0.5)
    touching = asked & (force >= 0.5 * np.where(asked, setpoint, 0.0))
    at_end = f"y force {round(float(force[-1]), 2) + 0.0:.2f} N at the end, {sp:g} N asked"
    if not np.any(touching):
        return f"never in contact ({at_end})"
    last_touch = int(np.nonzero(touching)[0][-1])
    lost = next((i for i in range(last_touch, len(t)) if force[i] < LOST_SHARE * sp), last_touch)
    return f"contact lost at t = {t[lost]:.2f} s ({at_end})"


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
           f"Produced by {stamp(runs)}.", "",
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
    if figures:
        out += ["The data drawn in each figure is beside it as CSV (`NAME.csv`: panel, series, "
                "axis labels, x, y).", ""]
    out += ["## Runs", "", "Each command repeats its run as printed, from the folder `ctl "
            "reproduce` ran in.", "", "| run | command | outcome | wall time |", "|---|---|---|---|"]
    for key in sorted(runs):
        d = runs[key]
        out.append(f"| {key} | `{d.run.command_line()}` | {_escape(what_happened(d))} | {d.wall_time:.2f} s |")
    out.append("")
    return "\n".join(out)
