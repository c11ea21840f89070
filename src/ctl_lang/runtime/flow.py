# flow.py - runs a TaskPlan's control flow (retry, if, let) over the tick loop's moves (DESIGN.md §9)
"""The executor's walk over ``TaskPlan.flow``.

A flow is plain data made by the compiler (:mod:`ctl_lang.compiler.plan`: MoveStep, RunStep,
RetryStep, IfStep, LetStep); nothing is parsed here. The moves themselves run in the runner's
tick loop (planar or spatial) exactly as in a program without control flow.

Outcomes, as DESIGN.md §9 gives them:

* ``fail`` of a move ends the innermost ``retry`` try it is in (the ``on fail`` block runs, then
  the next try); after the last try the retry fails with the last message; outside any retry
  the program fails.
* ``done`` ends the innermost task run (``run T``) and the program goes on after it; at the top
  level (task ``main``) it ends the program, done.
* ``if`` decides once, when reached, on the latest reading; ``let`` evaluates its expression
  once, when reached, and is a constant from there on (bound into later moves, conditions and
  lets by name). The reading is one read of the backend when the statement is reached: the
  tool's pose, twist and wrench in world axes at the tool (``time``, ``distance`` and
  ``displacement`` are 0: they count from a move's start). So a program run whole and the same
  statements entered one by one in the REPL read the same values.
"""

from __future__ import annotations

from dataclasses import replace

from ..compiler.plan import IfStep, LetStep, MoveStep, RetryStep, RunStep
from ..expr import compile_expr
from ..syntax import ast
from . import conditions as C

__all__ = ["run_flow"]


class _Fail(Exception):
    """A `fail` outcome on its way to the innermost retry (or the end of the program)."""

    def __init__(self, message: str):
        super().__init__(message)
        self.message = message


class _Done(Exception):
    """A `done` outcome on its way to the innermost task run."""


def run_flow(runner, steps) -> tuple[str, str]:
    """Run ``steps`` with ``runner`` (executor._Runner or its spatial subclass); returns
    (``done`` | ``fail``, message). Faults propagate to the runner (safe stop)."""
    walk = _Walk(runner)
    runner.executed = []
    try:
        walk.steps(steps, runner.lets, top=True)
    except _Done:
        pass
    except _Fail as fail:
        return "fail", fail.message
    return "done", ""


class _Walk:
    def __init__(self, runner):
        self.runner = runner
        self.space = runner.SPACE

    def steps(self, steps, env: dict, top: bool = False) -> None:
        if not top:
            env = dict(env)  # a block's `let`s end with it (the top level's are the run's)
        for step in steps:
            self.step(step, env)

    def step(self, step, env: dict) -> None:
        if isinstance(step, MoveStep):
            self.move(step.move, env)
        elif isinstance(step, RunStep):
            try:
                self.steps(step.body, {})  # a task sees no `let` of its caller
            except _Done:
                pass
        elif isinstance(step, RetryStep):
            self.retry(step, env)
        elif isinstance(step, IfStep):
            branch = step.then if self.decide(step.cond, env) else step.otherwise
            self.steps(branch, env)
        elif isinstance(step, LetStep):
            value = compile_expr(_bind(step.expr, env))(self.reading()[C.SLOT_TIME], self.measure)
            env[step.name] = (float(value), step.unit or None)
        else:  # pragma: no cover - a step the compiler does not make
            raise TypeError(f"unknown step {type(step).__name__}")

    def retry(self, step: RetryStep, env: dict) -> None:
        last = None
        for k in range(step.times):
            try:
                self.steps(step.body, env)
                return
            except _Fail as fail:
                last = fail
            if k + 1 < step.times:
                self.steps(step.on_fail, env)
        raise _Fail(last.message if last is not None else "retry failed")

    def move(self, move, env: dict) -> None:
        runner = self.runner
        bound = _bind_move(move, env) if env else move
        # numbered in the order they run: a retried move has a trace block (and a plot column)
        # per try; RunResult.executed maps the number back to its plan
        runner.executed.append(bound)
        result = runner._run_move(len(runner.moves), bound)
        runner.moves.append(result)
        if result.outcome == "fail":
            raise _Fail(result.message or f"move at line {result.line} failed")
        if result.outcome == "done":
            raise _Done()

    # ---- the latest reading -------------------------------------------------------------------
    def reading(self) -> list:
        """The slot list with the robot as it is now: one reading of the backend, in world axes
        (the same whether the program runs whole or entry by entry in the REPL)."""
        from .executor import malformed_reading
        runner = self.runner
        state = runner.read_now()
        S = runner.S
        try:
            pose, twist, wrench = state[1], state[2], state[3]
            for i, d in enumerate(self.space.directions):
                S[self.space.slot(d, "force")] = wrench[i] + 0.0
                S[self.space.slot(d, "velocity")] = twist[i] + 0.0
                S[self.space.slot(d, "position")] = pose[i] + 0.0
                S[self.space.slot(d, "displacement")] = 0.0
        except Exception:
            raise malformed_reading(state) from None
        S[C.SLOT_TIME] = S[C.SLOT_DISTANCE] = 0.0
        return S

    def measure(self, direction, quantity) -> float:
        return self.runner.S[self.space.slot(direction, quantity)]

    def decide(self, cond: ast.Node, env: dict) -> bool:
        S = self.reading()
        return bool(C.compile_cond(_bind(cond, env), S, self.space)())


# ---- binding `let` values into a move's expressions ------------------------------------------------

def _bind(node, env: dict):
    """``node`` with each `let` name replaced by its value (canonical units)."""
    if node is None or not env:
        return node
    if isinstance(node, ast.Name):
        if node.id in env:
            value, unit = env[node.id]
            return ast.Quantity(value, unit, f"{value:.6g}", node.span)  # text: what a person reads
        return node
    if isinstance(node, ast.BinOp):
        return ast.BinOp(node.op, _bind(node.left, env), _bind(node.right, env), node.span)
    if isinstance(node, ast.Neg):
        return ast.Neg(_bind(node.operand, env), node.span)
    if isinstance(node, ast.Call):
        return ast.Call(node.func, tuple(_bind(a, env) for a in node.args), node.span)
    if isinstance(node, ast.Compare):
        return ast.Compare(node.op, _bind(node.left, env), _bind(node.right, env), node.span)
    if isinstance(node, ast.BoolOp):
        return ast.BoolOp(node.op, _bind(node.left, env), _bind(node.right, env), node.span)
    if isinstance(node, ast.Not):
        return ast.Not(_bind(node.operand, env), node.span)
    if isinstance(node, ast.Held):
        return ast.Held(_bind(node.cond, env), node.duration, node.span)
    return node


def _uses_names(node) -> bool:
    return node is not None and any(isinstance(n, ast.Name) for n in ast.walk(node))


def _bind_move(move, env: dict):
    """A copy of ``move`` whose setpoints, feedforward, target and `until` lines use the values
    of the `let`s in ``env`` (the plan itself is not changed: a retry runs it again)."""
    exprs = [d.setpoint_expr for d in move.directions.values()] + [f.value for f in move.feedforward]
    target = getattr(move, "target", None)
    exprs += [u.cond for u in move.until] + list(target.values if target is not None else ())
    if not any(_uses_names(e) for e in exprs):
        return move
    directions = {k: replace(d, setpoint_expr=_bind(d.setpoint_expr, env)) if _uses_names(d.setpoint_expr) else d
                  for k, d in move.directions.items()}
    changes = dict(directions=directions,
                   feedforward=[replace(f, value=_bind(f.value, env)) for f in move.feedforward],
                   until=[replace(u, cond=_bind(u.cond, env)) for u in move.until])
    if target is not None:
        changes["target"] = replace(target, values=tuple(_bind(v, env) for v in target.values))
    return replace(move, **changes)
