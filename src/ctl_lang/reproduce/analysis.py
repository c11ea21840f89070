# analysis.py - measurements on run traces: rise time, overshoot, approach speed, steady errors
"""Numbers read off a trace (numpy arrays by column, canonical units).

Every function takes plain arrays so the same code measures the simulator's traces and the
linear models of :mod:`ctl_lang.reproduce.theory`.
"""

from __future__ import annotations

import math

import numpy as np

__all__ = ["rise_time", "overshoot", "window", "steady_mean", "peak_to_peak", "contact_time",
           "approach_speed", "path_length"]


def rise_time(t: np.ndarray, y: np.ndarray, final: float, start: float = 0.0,
              level: float = 0.9, t0: float = 0.0) -> float:
    """First time after ``t0`` at which ``y`` crosses ``start + level·(final-start)``, minus ``t0``.

    Interpolated linearly between samples; NaN if it never gets there.
    """
    target = start + level * (final - start)
    sign = 1.0 if final >= start else -1.0
    mask = t >= t0
    tt, yy = t[mask], sign * (y[mask] - target)
    above = np.nonzero(yy >= 0.0)[0]
    if len(above) == 0:
        return math.nan
    i = int(above[0])
    if i == 0:
        return float(tt[0] - t0)
    frac = -yy[i - 1] / (yy[i] - yy[i - 1])
    return float(tt[i - 1] + frac * (tt[i] - tt[i - 1]) - t0)


def overshoot(y: np.ndarray, target: float) -> float:
    """Peak above ``target`` as a fraction of it (0 when it never exceeds it)."""
    if len(y) == 0:
        return math.nan
    return max(0.0, float(np.max(y)) - target) / target


def window(t: np.ndarray, t_from: float, t_to: float = math.inf) -> np.ndarray:
    """Boolean mask of the samples with ``t_from <= t < t_to``."""
    return (t >= t_from) & (t < t_to)


def steady_mean(t: np.ndarray, y: np.ndarray, last: float) -> float:
    """Mean of ``y`` over the last ``last`` seconds of the trace."""
    return float(np.mean(y[window(t, t[-1] - last + 1e-9)]))


def peak_to_peak(y: np.ndarray) -> float:
    """Largest minus smallest value (0 for an empty selection)."""
    return float(np.ptp(y)) if len(y) else 0.0


def contact_time(t: np.ndarray, force: np.ndarray, threshold: float = 0.2) -> float:
    """The first sample time at which the force exceeds ``threshold`` (NaN: never)."""
    hit = np.nonzero(force > threshold)[0]
    return float(t[hit[0]]) if len(hit) else math.nan


def approach_speed(t: np.ndarray, x: np.ndarray, y: np.ndarray, t_contact: float,
                   span: float = 0.3, margin: float = 0.06) -> float:
    """Speed of the tool just before contact: a straight-line fit of the path over ``span`` s.

    The window ends ``margin`` s before the first force reading so that the collision itself
    (and the sensor's response to it) is not part of the fit.
    """
    mask = window(t, t_contact - margin - span, t_contact - margin)
    if mask.sum() < 3:
        return math.nan
    s = path_length(x[mask], y[mask])
    return float(np.polyfit(t[mask], s, 1)[0])


def path_length(x: np.ndarray, y: np.ndarray) -> np.ndarray:
    """Cumulative length of the polyline (x, y), starting at 0."""
    steps = np.hypot(np.diff(x), np.diff(y))
    return np.concatenate([[0.0], np.cumsum(steps)])
