# reproduce - `ctl reproduce`: our runtime held against the results of part II
"""Reproduce the part II paper's results with ctl_lang's own compiler and runtime.

The claims (:mod:`.claims`) say what the paper found; each needs runs of the experiment
programs shipped in ``experiments/`` (ctl_lang programs plus ``-p`` overrides); :mod:`.runner`
executes them in parallel; :mod:`.report` and :mod:`.figures` write ``report.md`` and the PNGs.
:func:`reproduce` does all of it.
"""

from __future__ import annotations

import time
from dataclasses import dataclass
from pathlib import Path
from typing import Optional

__all__ = ["Reproduction", "reproduce", "select_claims"]


@dataclass
class Reproduction:
    """The outcome of :func:`reproduce`: judged claims, the run data, where the report went."""

    results: list  # list[ClaimResult]
    runs: dict  # key -> RunData
    wall_time: float  # s
    workers: int
    report: Optional[str] = None  # path of report.md
    figures: tuple[str, ...] = ()

    @property
    def passed(self) -> bool:
        return all(r.verdict.passed for r in self.results)

    def to_json(self) -> dict:
        return {"claims": [r.to_json() for r in self.results], "passed": self.passed,
                "wall_time": round(self.wall_time, 2), "workers": self.workers,
                "report": self.report}


def select_claims(ids=None):
    """The registered claims, or those whose id is in ``ids`` (``"5"`` selects 5a and 5b)."""
    from .claims import CLAIMS

    if not ids:
        return list(CLAIMS)
    wanted = [str(i) for i in ids]
    chosen = [c for c in CLAIMS if c.id in wanted or c.id.rstrip("abc") in wanted]
    unknown = [i for i in wanted if not any(c.id == i or c.id.rstrip("abc") == i for c in CLAIMS)]
    if unknown:
        raise KeyError(", ".join(unknown))
    return chosen


def reproduce(out: Optional[str] = None, *, quick: bool = False, workers: Optional[int] = None,
              claim_ids=None, figures: bool = True) -> Reproduction:
    """Run the claims' experiments, judge the claims; with ``out``, write report and figures."""
    from . import claims as cl
    from ..sweep.engine import default_workers
    from .runner import run_all

    started = time.perf_counter()
    chosen = select_claims(claim_ids)
    runs = cl.runs_for(chosen, quick)
    workers = default_workers() if workers is None else workers
    data = run_all(runs, workers)
    results = cl.judge(chosen, data, quick)
    written: list[str] = []
    report_path = None
    if out is not None:
        folder = Path(out)
        folder.mkdir(parents=True, exist_ok=True)
        if figures:
            from .figures import write_figures
            written = write_figures(folder, data, quick)
        from .report import report_markdown
        wall = time.perf_counter() - started
        text = report_markdown(results, quick=quick, wall_time=wall, workers=workers, runs=data,
                               figures=written)
        report_path = str(folder / "report.md")
        Path(report_path).write_text(text, encoding="utf-8")
    wall = time.perf_counter() - started
    return Reproduction(results, data, wall, workers, report_path, tuple(written))
