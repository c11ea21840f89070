# compiler - checked AST -> TaskPlan: control design (§4), predictions, stability of the loops
"""The compiler stage: :func:`lower` turns a checked program into a :class:`TaskPlan`."""

from .lower import compile_warnings, lower
from .plan import TaskPlan

__all__ = ["lower", "compile_warnings", "TaskPlan"]
