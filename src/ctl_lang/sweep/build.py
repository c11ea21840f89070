# build.py - from a program and the command line's options to a checked Sweep
"""Building a :class:`~ctl_lang.sweep.engine.Sweep`.

:func:`build_sweep` reads the program, checks and compiles it as written (its own errors are
shown as ``ctl check`` shows them), lists what it lets vary (:mod:`.targets`), parses every
``--vary`` and ``--sample`` against that (:mod:`.spec`): names, units, ranges. All problems
are :class:`CtlError` (exit 2) before any run. A value that makes one run's program invalid
(an unstable design at the edge of a grid) is not one of them: that run's row says so.
"""

from __future__ import annotations

from typing import Optional, Sequence

from ..errors import CtlError, Diagnostic
from .engine import ProgramSpec, Sweep
from .spec import parse_sample, parse_vary
from .targets import USAGE_FILE, variables_of

__all__ = ["build_sweep", "build_from_text"]


def build_sweep(path: str, vary: Sequence[str] = (), sample: Sequence[str] = (), *, runs: Optional[int] = None,
                seeds: int = 1, seed: int = 0, task: Optional[str] = None, backend: Optional[str] = None,
                max_time: Optional[float] = None) -> Sweep:
    """The sweep ``ctl sweep PATH --vary ... --sample ...`` describes, checked."""
    from ..commands.common import read_program

    return build_from_text(read_program(path), path, vary, sample, runs=runs, seeds=seeds, seed=seed,
                           task=task, backend=backend, max_time=max_time)


def build_from_text(text: str, path: str, vary: Sequence[str] = (), sample: Sequence[str] = (), *,
                    runs: Optional[int] = None, seeds: int = 1, seed: int = 0, task: Optional[str] = None,
                    backend: Optional[str] = None, max_time: Optional[float] = None) -> Sweep:
    from ..check import check
    from ..compiler import lower
    from ..syntax import parse

    _counts(vary, sample, runs, seeds, seed, max_time)
    checked = check(parse(text, path), text, path)
    nominal = lower(checked, {}, task=task)
    variables = variables_of(checked)
    axes = tuple(parse_vary(item, variables) for item in vary)
    samples = tuple(parse_sample(item, variables) for item in sample)
    seen: dict[str, str] = {}
    for given in [*axes, *samples]:
        target = given.target
        key = f"{target.kind}:{target.key}"
        if key in seen:
            raise CtlError(Diagnostic(f"`{given.text}` varies what `{seen[key]}` varies already",
                                      file=USAGE_FILE, hint="give each parameter once"))
        seen[key] = given.text
    targets = {g.target.name: (g.target, g.unit) for g in [*axes, *samples]}
    for axis in axes:  # a param's grid values, in every place the param reaches (a world's gap ...)
        if axis.target.kind == "param":
            _param_values_in_range(checked, axis)
    if backend is None:  # the built-in simulator of the program's space, as ctl run picks it
        from ..backends.base import simulator_for
        backend = simulator_for(getattr(checked, "space", None))
    _known_backend(backend)
    program = ProgramSpec(text, path, targets, tuple(checked.directions), task, backend, max_time,
                          moves=len(nominal.sequence))
    return Sweep(program, axes, samples, runs or 1, seeds, seed)


def _param_values_in_range(checked, axis) -> None:
    """A usage error when one of the grid values of a param is out of the checker's range
    where the program uses it, as for a world or robot parameter (a drawn value is a row)."""
    from ..check import check

    for value in axis.values:
        given = f"{value:.12g} {axis.unit}" if axis.unit else f"{value:.12g}"
        try:
            check(checked.program, checked.text, checked.path, overrides={axis.target.key: given})
        except CtlError as exc:
            first = exc.diagnostics[0]
            where = f"{first.file}:{first.line}:{first.col}: " if first.line else ""
            raise CtlError(Diagnostic(f"--vary {axis.text}: {where}{first.message}", file=USAGE_FILE,
                                      hint=first.hint)) from None


def _known_backend(name: str) -> None:
    """An installed backend name (``module:factory`` is looked up by each worker)."""
    from ..backends.base import available_backends

    if ":" in name:
        return
    installed = available_backends()
    if name not in installed:
        raise CtlError(Diagnostic(f"--backend {name}: no installed backend of that name", file=USAGE_FILE,
                                  hint="installed: " + (", ".join(installed) or "none") +
                                       "; or give module:factory"))


def _counts(vary, sample, runs, seeds, seed, max_time) -> None:
    def usage(message, hint=None):
        return CtlError(Diagnostic(message, file=USAGE_FILE, hint=hint))

    if runs is not None and runs < 1:
        raise usage("--runs must be at least 1")
    if runs is not None and not sample:
        raise usage("--runs is the number of Monte-Carlo draws: give a --sample too",
                    "for a grid, the number of values goes in --vary NAME=A..B:N")
    if sample and runs is None:
        raise usage("--sample needs --runs N (how many draws)", "e.g. --sample friction=normal(0.1,0.02) --runs 200")
    if seeds < 1:
        raise usage("--seeds must be at least 1")
    if seed < 0:
        raise usage("--seed must be >= 0")
    if max_time is not None and not max_time > 0:
        raise usage("--max-time must be positive")
