# loops.py - frequency response and margins of the designed external loops (Bode, Nyquist)
"""The open loop ``L(z)`` of a designed force or tracking loop, on the unit circle.

The loop is the compiler's own discrete model (``compiler/stability.py``: the plant from the
commanded velocity to the normalised reading, exactly as the world executes it, with the
compliance's damper, the hold and the delay), closed by the law written in error form::

    I      C(z) = ki
    PI     C(z) = kp·(1 − z⁻¹)/T + ki
    state  C(z) = g1 + g2·(1 − z⁻¹)/T + g3·(1 − z⁻¹)²/T²

The PI's proportional term acts on the measured force in the runtime (setpoint weight 0); the
loop gain, and so every margin, is the same either way. ``L(z) = C(z)·z^(−d)·P(z)`` with ``d`` the
delay in ticks. The gain margin found here is the factor on all gains that reaches −1, the same
quantity the compiler reports (the tests hold the two together).
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass

import numpy as np

__all__ = ["LoopResponse", "loop_response", "margins"]


@dataclass(frozen=True)
class LoopResponse:
    """``L`` at the frequencies ``w`` (rad/s, up to Nyquist) and its margins.

    ``gain_margin``: 1/|L| where the phase crosses −180° (inf when it never does);
    ``phase_margin``: 180° + phase where |L| crosses 1 (deg; nan when it never does);
    ``crossover``: that frequency (rad/s).
    """

    label: str
    w: np.ndarray
    L: np.ndarray
    gain_margin: float
    phase_margin: float
    crossover: float
    phase_crossover: float


def _model(robot: dict, kind: str):
    from ..compiler import stability

    fields = {f.name for f in dataclasses.fields(stability.LoopModel)}
    values = {"omega": robot.get("omega", 11.0), "zeta": robot.get("zeta", 0.75),
              "period": 1.0 / robot.get("rate", 50.0), "delay": int(robot.get("delay", 0) or 0),
              "damping": float(robot.get("damping", 0.0) or 0.0), "kind": kind,
              "hold": "ramp" if (robot.get("resolution") or 0) > 0 else "step"}
    return stability.LoopModel(**{k: v for k, v in values.items() if k in fields})


def _controller(law: dict, z: np.ndarray, T: float) -> np.ndarray:
    back = 1.0 - 1.0 / z
    if law["type"] == "I":
        return np.full_like(z, law["ki"])
    if law["type"] == "PI":
        return law["kp"] * back / T + law["ki"]
    g1, g2, g3 = law["gains"]
    return g1 + g2 * back / T + g3 * back ** 2 / T ** 2


def loop_response(law: dict, robot: dict, kind: str = "force", label: str = "",
                  points: int = 800) -> LoopResponse:
    """Frequency response of the open loop of ``law`` (plan JSON) on ``robot`` (plan JSON)."""
    from ..compiler import stability

    model = _model(robot, kind)
    Phi, Gamma, C = stability.zoh_plant(model)
    T = model.period
    w = np.logspace(math.log10(0.05), math.log10(math.pi / T * 0.999), points)
    z = np.exp(1j * w * T)
    n = Phi.shape[0]
    P = np.array([(C @ np.linalg.solve(zk * np.eye(n) - Phi, Gamma))[0, 0] for zk in z])
    delay = 0 if kind == "track" else model.delay
    L = _controller(law, z, T) * z ** (-delay) * P
    gm, pm, wc, wp = margins(w, L)
    return LoopResponse(label, w, L, gm, pm, wc, wp)


def margins(w: np.ndarray, L: np.ndarray) -> tuple[float, float, float, float]:
    """(gain margin, phase margin in deg, gain-crossover and phase-crossover frequency)."""
    phase = np.unwrap(np.angle(L))
    gm, wp = math.inf, math.nan
    for i in range(len(w) - 1):  # first crossing of −180° (mod 360°)
        a, b = (phase[i] + math.pi) % (2 * math.pi), (phase[i + 1] + math.pi) % (2 * math.pi)
        if abs(a - b) > math.pi:  # wrapped: a crossing lies between i and i+1
            f = _crossing(phase[i], phase[i + 1])
            mag = abs(L[i]) + f * (abs(L[i + 1]) - abs(L[i]))
            gm, wp = 1.0 / mag, w[i] + f * (w[i + 1] - w[i])
            break
    pm, wc = math.nan, math.nan
    mag = np.abs(L)
    for i in range(len(w) - 1):
        if (mag[i] - 1.0) * (mag[i + 1] - 1.0) <= 0 and mag[i] != mag[i + 1]:
            f = (1.0 - mag[i]) / (mag[i + 1] - mag[i])
            ph = phase[i] + f * (phase[i + 1] - phase[i])
            pm = (math.degrees(ph) + 180.0) % 360.0
            pm = pm - 360.0 if pm > 180.0 else pm
            wc = w[i] + f * (w[i + 1] - w[i])
            break
    return gm, pm, wc, wp


def _crossing(p0: float, p1: float) -> float:
    """Where between two unwrapped phases the line crosses an odd multiple of π (0..1)."""
    target = math.pi * (2 * math.floor((max(p0, p1) + math.pi) / (2 * math.pi)) - 1)
    if p1 == p0:
        return 0.0
    return min(1.0, max(0.0, (target - p0) / (p1 - p0)))
