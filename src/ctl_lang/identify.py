# identify.py - identify the closed position loop h(s) from a logged position step
"""Fit ``h(s) = wp² / (s² + 2·zp·wp·s + wp²)``, delayed by a dead time, to a logged step.

Part II (§5) identifies the robot's closed position loop from its step response before any force
loop is designed; the designs and predictions of ctl_lang stand on ``omega`` and ``zeta``. This
module does the same for a user's robot: it reads a trace with the commanded and the measured
position of one direction (a ctl_lang CSV or MCAP trace, or any CSV with named columns), fits
``wp``, ``zp``, a dead time ``d`` and an offset by least squares (scipy), and returns the fit
with its quality, so ``ctl identify`` can print the ``robot { … }`` block to paste.

The model is exact for a commanded position that is held between samples (the position
setpoints a robot controller receives): the input is a sum of steps ``Δu_k`` at the times
``t_k`` it changed, and the response is ``u_0 + Σ Δu_k·s(t − t_k − d)`` with ``s`` the unit step
response of ``h``. A pulse of a few samples (how a velocity-commanding language makes a position
step, ``programs/identify_step.ctl``) is therefore fitted as exactly as a single jump.

Timing of a ctl_lang trace: the ``cmd_*`` column of the row read at ``t_k`` is the setpoint held
over the period that *ended* at ``t_k`` (it was applied at ``t_{k−1}``), so its changes are placed
one period earlier. A foreign CSV is taken to stamp each command when it was applied.
"""

from __future__ import annotations

import csv
import math
from dataclasses import dataclass
from typing import Optional

import numpy as np

__all__ = ["StepData", "StepFit", "IdentifyError", "load_step", "fit_step", "step_response",
           "simulate", "robot_block"]

# A step: one change of the commanded position between two samples of at least this share of
# the commanded range (a pulse over two samples, as identify_step.ctl makes, has 1/2 each).
STEP_SHARE = 0.3
MIN_SAMPLES_AFTER = 20  # samples after the step the fit needs to see the response


class IdentifyError(ValueError):
    """The trace cannot be identified from (no step, no such column, unreadable file)."""


@dataclass(frozen=True)
class StepData:
    """One direction's commanded and measured position (mm or rad) against time (s)."""

    t: np.ndarray
    commanded: np.ndarray
    measured: np.ndarray
    direction: str  # trace direction (``y``) or the measured column's name
    unit: str  # "mm" or "rad"
    applied_shift: float  # s subtracted from the commanded column's times (one period for ctl)
    source: str


@dataclass(frozen=True)
class StepFit:
    """The fitted loop and how well it fits.

    ``omega`` (rad/s), ``zeta``, ``dead_time`` (s) and ``offset`` (measured − commanded at rest,
    in the data's unit), each with its standard error (``*_se``, from the Jacobian at the
    optimum); ``rms`` is the residual's root mean square, ``step`` the size of the commanded
    step, ``r2`` the share of the measured variance the model explains; ``fitted`` the model's
    response at ``data.t``.
    """

    data: StepData
    omega: float
    zeta: float
    dead_time: float
    offset: float
    omega_se: float
    zeta_se: float
    dead_time_se: float
    rms: float
    step: float
    step_time: float
    r2: float
    fitted: np.ndarray

    @property
    def rms_share(self) -> float:
        """The residual's RMS as a share of the step."""
        return self.rms / abs(self.step) if self.step else math.inf


# ---- reading ----------------------------------------------------------------------------------

def _regular_file(path: str) -> None:
    """A trace is a regular file: a FIFO would block the read, a device never end."""
    import os
    import stat
    try:
        mode = os.stat(path).st_mode
    except OSError as exc:
        raise IdentifyError(f"{path}: cannot read the file: {exc.strerror or exc}") from None
    if stat.S_ISDIR(mode):
        raise IdentifyError(f"{path}: is a folder, not a trace")
    if not stat.S_ISREG(mode):
        raise IdentifyError(f"{path}: not a regular file (a device, pipe or socket); a trace is a "
                            f".csv or .mcap file")


def _columns_from_csv(path: str) -> dict[str, np.ndarray]:
    try:
        with open(path, encoding="utf-8", newline="") as f:
            reader = csv.reader(f)
            header = next(reader, None)
            if not header:
                raise IdentifyError(f"{path}: empty file")
            header = [h.strip() for h in header]
            rows = [r for r in reader if r]
    except OSError as exc:
        raise IdentifyError(f"{path}: cannot read the file: {exc.strerror}") from None
    except UnicodeDecodeError:
        raise IdentifyError(f"{path}: not a text (CSV) file; a trace is .csv or .mcap") from None
    out = {}
    for i, name in enumerate(header):
        values = []
        for r in rows:
            try:
                values.append(float(r[i]) if i < len(r) and r[i].strip() else math.nan)
            except ValueError:
                values = None
                break
        if values is not None:
            out[name] = np.asarray(values, dtype=float)
    return out


def _columns_from_mcap(path: str) -> dict[str, np.ndarray]:
    from .runtime.mcap_trace import read_mcap_columns
    try:
        columns, _events = read_mcap_columns(path)
    except ValueError as exc:
        raise IdentifyError(str(exc)) from None
    return {k: np.asarray([math.nan if v is None else v for v in vals], dtype=float)
            for k, vals in columns.items()}


def load_step(path: str, direction: Optional[str] = None, *, time: str = "t",
              commanded: Optional[str] = None, measured: Optional[str] = None) -> StepData:
    """Read the commanded and measured position of one direction from a trace.

    A ctl_lang trace (CSV or MCAP) has ``cmd_<dir>`` and ``<dir>``; ``direction`` picks one, by
    default the one whose commanded position moved most. Any other CSV names its columns with
    ``commanded`` and ``measured`` (and ``time``, default ``t``).
    """
    _regular_file(path)
    columns = _columns_from_mcap(path) if path.lower().endswith(".mcap") else _columns_from_csv(path)
    if time not in columns:
        raise IdentifyError(f"{path}: no time column `{time}` (columns: {', '.join(columns) or 'none'})")
    ctl_trace = commanded is None and measured is None
    if ctl_trace:
        dirs = [c[4:] for c in columns if c.startswith("cmd_") and c[4:] in columns]
        if not dirs:
            raise IdentifyError(f"{path}: no commanded position (cmd_x, …) beside a measured one; "
                                f"for another CSV name them with --commanded and --measured")
        if direction is None:
            direction = max(dirs, key=lambda d: np.nanmax(columns["cmd_" + d]) - np.nanmin(columns["cmd_" + d]))
        elif direction not in dirs:
            raise IdentifyError(f"{path}: no direction `{direction}` in this trace "
                                f"(it has {', '.join(dirs)})")
        commanded, measured = "cmd_" + direction, direction
    else:
        for name, what in ((commanded, "commanded"), (measured, "measured")):
            if name is None:
                raise IdentifyError(f"name both columns: --commanded and --measured (the {what} one is missing)")
            if name not in columns:
                raise IdentifyError(f"{path}: no column `{name}` (columns: {', '.join(columns)})")
        direction = measured
    t, u, y = columns[time], columns[commanded], columns[measured]
    keep = np.isfinite(t) & np.isfinite(u) & np.isfinite(y)
    t, u, y = t[keep], u[keep], y[keep]
    if len(t) < MIN_SAMPLES_AFTER + 2:
        raise IdentifyError(f"{path}: only {len(t)} samples; a step needs at least {MIN_SAMPLES_AFTER + 2}")
    if np.any(np.diff(t) <= 0):
        raise IdentifyError(f"{path}: the time column `{time}` is not strictly increasing")
    shift = float(np.median(np.diff(t))) if ctl_trace else 0.0
    from .space import Space
    unit = "rad" if Space.is_rotation(direction) else "mm"
    return StepData(t, u, y, direction, unit, shift, path)


# ---- the model --------------------------------------------------------------------------------

def step_response(tau: np.ndarray, omega: float, zeta: float) -> np.ndarray:
    """Unit step response of h(s) at times ``tau`` (0 for tau <= 0), any zeta > 0."""
    tau = np.asarray(tau, dtype=float)
    out = np.zeros_like(tau)
    pos = tau > 0
    x = tau[pos]
    if abs(zeta - 1.0) < 1e-6:
        out[pos] = 1.0 - (1.0 + omega * x) * np.exp(-omega * x)
        return out
    root = np.sqrt(complex(zeta * zeta - 1.0))
    p1, p2 = omega * (-zeta + root), omega * (-zeta - root)
    out[pos] = (1.0 + (p2 * np.exp(p1 * x) - p1 * np.exp(p2 * x)) / (p1 - p2)).real
    return out


def _changes(t: np.ndarray, u: np.ndarray, shift: float) -> tuple[np.ndarray, np.ndarray]:
    """The times (shifted to when applied) and sizes of the commanded input's changes."""
    du = np.diff(u)
    idx = np.nonzero(du != 0.0)[0]
    return t[idx + 1] - shift, du[idx]


def simulate(t, u0, times, sizes, omega, zeta, dead_time) -> np.ndarray:
    """Response of h(s) with a dead time to a held input: ``u0`` plus steps ``sizes`` at ``times``."""
    t = np.asarray(t, dtype=float)
    y = np.full_like(t, float(u0))
    for tk, dk in zip(times, sizes):
        y += dk * step_response(t - tk - dead_time, omega, zeta)
    return y


def _find_step(data: StepData) -> tuple[float, float, int]:
    """(size, time, index) of the commanded step; IdentifyError when the input has none."""
    u = data.commanded
    span = float(np.max(u) - np.min(u))
    du = np.diff(u)
    if span <= 1e-9 or not np.any(du):
        raise IdentifyError(f"{data.source}: no step in the commanded position `{data.direction}`: "
                            f"it stays at {u[0]:.6g} {data.unit}; log a step (programs/identify_step.ctl)")
    big = np.nonzero(np.abs(du) >= STEP_SHARE * span)[0]
    if len(big) == 0:
        raise IdentifyError(
            f"{data.source}: no step in the commanded position `{data.direction}`: its largest "
            f"change between two samples is {np.max(np.abs(du)):.4g} {data.unit} of a "
            f"{span:.4g} {data.unit} range (a ramp or noise, not a step); a step changes by at "
            f"least {STEP_SHARE:.0%} of the range at once (programs/identify_step.ctl)")
    first = int(big[0])
    after = len(u) - 1 - int(big[-1])
    if after < MIN_SAMPLES_AFTER:
        raise IdentifyError(f"{data.source}: the step comes {after} samples before the end of the "
                            f"trace; the fit needs at least {MIN_SAMPLES_AFTER} samples of the response")
    # the first step: its big changes a few samples apart (a pulse of a few ticks); a later
    # step (back down, say) is fitted too, but the size reported is the first one's
    last = first
    for i in big[1:]:
        if i - last > 3:
            break
        last = int(i)
    size = float(u[last + 1] - u[first])
    return size, float(data.t[first + 1] - data.applied_shift), first


# ---- the fit ----------------------------------------------------------------------------------

def fit_step(data: StepData) -> StepFit:
    """Least-squares fit of omega, zeta, dead time and offset to ``data`` (scipy)."""
    step, step_time, first = _find_step(data)
    t, y = data.t, data.measured
    times, sizes = _changes(t, data.commanded, data.applied_shift)
    u0 = float(data.commanded[0])

    def model(p):  # p = (log omega, zeta, dead time, offset)
        return simulate(t, u0 + p[3], times, sizes, math.exp(p[0]), p[1], p[2])

    max_delay = min(0.5, 0.25 * float(t[-1] - step_time))
    best = _solve(lambda p: model(p) - y, _starts(data, step, step_time, first, u0, max_delay),
                  max_delay)
    return _result(data, best, model(best.x), step, step_time)


def _starts(data: StepData, step: float, step_time: float, first: int, u0: float,
            max_delay: float) -> list[list[float]]:
    """Starting points: omega from the measured 10-90 % rise (about 2.6/wp for a second-order
    loop near zeta 0.75), three zetas, no dead time or half the time to 10 %."""
    t, y = data.t, data.measured
    dt = float(np.median(np.diff(t)))
    rel = (y - y[first]) / step
    after = t > step_time
    t10 = t[after][np.argmax(rel[after] >= 0.1)] if np.any(rel[after] >= 0.1) else step_time + dt
    t90 = t[after][np.argmax(rel[after] >= 0.9)] if np.any(rel[after] >= 0.9) else t10 + 10 * dt
    omega0 = 2.6 / max(t90 - t10, dt)
    offset0 = float(np.median(y[:first + 1]) - u0)
    delays = (0.0, min(max_delay, max(0.0, t10 - step_time) * 0.5))
    return [[math.log(omega0), zeta0, delay0, offset0] for zeta0 in (0.4, 0.8, 1.3) for delay0 in delays]


def _solve(residual, starts, max_delay: float):
    """The best of the bounded least-squares solutions from ``starts``."""
    from scipy.optimize import least_squares

    lower = [math.log(1e-2), 0.02, 0.0, -np.inf]
    upper = [math.log(1e5), 10.0, max_delay, np.inf]
    best = None
    for start in starts:
        sol = least_squares(residual, np.clip(start, lower, upper), bounds=(lower, upper),
                            x_scale="jac", xtol=1e-12, ftol=1e-12, gtol=1e-12, max_nfev=2000)
        if best is None or sol.cost < best.cost:
            best = sol
    return best


def _result(data: StepData, sol, fitted: np.ndarray, step: float, step_time: float) -> StepFit:
    """The StepFit of a solution: parameters, standard errors (Jacobian at the optimum), rms, R²."""
    y = data.measured
    res = fitted - y
    n, k = len(y), len(sol.x)
    rms = float(np.sqrt(np.mean(res ** 2)))
    var = float(np.sum(res ** 2) / max(n - k, 1))
    try:
        se = np.sqrt(np.clip(np.diag(np.linalg.pinv(sol.jac.T @ sol.jac) * var), 0, None))
    except np.linalg.LinAlgError:
        se = np.full(k, math.nan)
    omega = math.exp(sol.x[0])
    total = float(np.sum((y - np.mean(y)) ** 2))
    r2 = 1.0 - float(np.sum(res ** 2)) / total if total > 0 else math.nan
    return StepFit(data, omega, float(sol.x[1]), float(sol.x[2]), float(sol.x[3]), omega * float(se[0]),
                   float(se[1]), float(se[2]), rms, step, step_time, r2, fitted)


# ---- the robot block ------------------------------------------------------------------------

def robot_block(fit: StepFit) -> str:
    """The ``robot { … }`` lines that carry the fitted loop into a program.

    A dead time the data shows is written as a comment, not as ``delay``: the robot block's
    ``delay`` is a computation delay that ``ctl run`` adds to the commands it sends, while the
    dead time measured here is already in the robot (its controller's interpolation and
    communication); written as ``delay`` it would be counted twice.
    """
    lines = ["robot {", f"    position_loop omega = {fit.omega:.4g} rad/s, zeta = {fit.zeta:.3g}"
             f"   # identified from {fit.data.source}"]
    period = float(np.median(np.diff(fit.data.t)))
    if fit.dead_time > max(2.0 * fit.dead_time_se, 0.05 * period):  # a dead time the data shows
        lines.append(f"    # and a dead time of {fit.dead_time * 1000.0:.3g} ms "
                     f"({fit.dead_time / period:.2g} of the {period * 1000.0:.3g} ms period) in the robot's loop")
    lines.append("}")
    return "\n".join(lines) + "\n"
