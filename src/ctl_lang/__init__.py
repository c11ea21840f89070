# ctl_lang - a task language for compliant robot motion
"""ctl_lang: write force-controlled robot tasks in the task-frame formalism and run them.

The pipeline, one module per stage::

    program = syntax.parse(text, path)        # text -> AST            (ctl_lang.syntax)
    check(program, text, path)                 # names, units, dirs    (ctl_lang.check)
    plan = compiler.lower(program, ...)        # AST -> TaskPlan       (ctl_lang.compiler)
    result = runtime.execute(plan, backend)    # tick loop             (ctl_lang.runtime)
"""

__version__ = "0.1.0"

__all__ = ["parse", "compile_program", "execute", "__version__"]


def parse(text: str, path: str = "<input>"):
    """Parse program text into its syntax tree (raises CtlSyntaxError)."""
    from .syntax import parse as _parse
    return _parse(text, path)


def compile_program(text: str, path: str = "<input>", overrides: dict | None = None):
    """The front half of the pipeline: parse, check, lower. Returns a TaskPlan."""
    from .check import check
    from .compiler import lower
    from .syntax import parse as _parse

    program = _parse(text, path)
    checked = check(program, text, path)
    return lower(checked, overrides or {})


def execute(plan, backend, **options):
    """The back half: run a TaskPlan against a backend tick by tick. Returns a RunResult."""
    from .runtime import execute as _execute
    return _execute(plan, backend, **options)
