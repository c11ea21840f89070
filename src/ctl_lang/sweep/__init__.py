# sweep - `ctl sweep`: many runs of one program over its tolerances, as a success map
"""Many runs of one program: a grid or Monte-Carlo sample over world, robot and program
parameters, each run seeded and independent, summarised as a success map (DESIGN.md §10).

The parts, in the order a sweep uses them::

    build.build_sweep(path, vary, sample, ...)   # check names, units, ranges -> Sweep
    engine.open_executor(workers, scheduler)     # local processes, or a Dask cluster
    session.run_sweep(sweep, engine, out)        # rows into sweep.csv as they finish,
                                                 # then sweep.json and sweep.png (figure.py)

:mod:`.targets` says what may vary and puts one run's values into the syntax tree;
:mod:`.spec` parses ``--vary`` / ``--sample``; :mod:`.results` names the columns of a row,
reads and writes the CSV and sums up; :mod:`.interrupt` turns Ctrl-C / SIGTERM into an orderly
stop; :mod:`.progress` draws the status line on a terminal.
"""

from .build import build_sweep
from .engine import Sweep, open_executor
from .session import run_sweep

__all__ = ["build_sweep", "open_executor", "run_sweep", "Sweep"]
