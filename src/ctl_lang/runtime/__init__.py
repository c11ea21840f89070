# runtime - executes a TaskPlan against a backend: tick loop, laws, estimators, conditions, trace
"""The back half of the pipeline: :func:`execute` runs a TaskPlan tick by tick (DESIGN.md §5)."""

from .executor import Carry, MoveResult, RunResult, execute
from .trace import COLUMNS, Trace, read_csv

__all__ = ["execute", "RunResult", "MoveResult", "Carry", "Trace", "COLUMNS", "read_csv"]
