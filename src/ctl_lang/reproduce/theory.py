# theory.py - the paper's linear models of the external force loop, evaluated numerically
"""What the control theory of part II predicts, computed without the simulator.

Two models, both from the paper's one-dimensional scheme (Fig. 3):

* :func:`position_step_rise` — the 0-90 % rise time of the identified position loop
  ``h(s) = wp² / (s² + 2 zp wp s + wp²)`` (eq. 6), in closed form;
* :func:`force_loop` — the sampled external force loop: the force law in position form
  ``x_d = c (kp (b F_d − F) + ki ∫e)`` (eq. 11 with setpoint weight b, 0 as the runtime runs
  it; eq. 8 for I with kp = 0) evaluated at the control rate, each new position setpoint applied
  as a step at the tick and held over the period (what the robot's joint controllers receive),
  the position loop ``h(s)`` integrated exactly between samples, a rigid (optionally moving) wall
  behind a passive compliance ``c = 1/k0``: ``F = k0 max(0, x - x0)``, and an optional step
  force disturbance in the actuation, seen through a PD position servo of gain
  ``k_pp = m wp²`` (eq. 19).

The rise times, overshoots and steady errors of the report's "theory" column come from these
models; the simple closed forms (``K_vx F_d``, ``v0/K_vx``, ``v²/(r K_f K_tr)``) come from the
compiler's predictions in the TaskPlan.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

__all__ = ["position_step_response", "position_step_rise", "LoopResponse", "force_loop"]


def position_step_response(t: np.ndarray, omega: float, zeta: float) -> np.ndarray:
    """Unit step response of h(s) (eq. 6) for 0 < zeta < 1."""
    wd = omega * math.sqrt(1.0 - zeta * zeta)
    decay = np.exp(-zeta * omega * t)
    return 1.0 - decay * (np.cos(wd * t) + zeta / math.sqrt(1.0 - zeta * zeta) * np.sin(wd * t))


def position_step_rise(omega: float = 11.0, zeta: float = 0.75, level: float = 0.9) -> float:
    """Time for the position loop's step response to reach ``level`` of the step (s)."""
    lo, hi = 0.0, 10.0 / (zeta * omega)
    for _ in range(80):  # bisection on the first crossing (the response rises monotonically there)
        mid = 0.5 * (lo + hi)
        if position_step_response(np.array([mid]), omega, zeta)[0] < level:
            lo = mid
        else:
            hi = mid
    return 0.5 * (lo + hi)


@dataclass(frozen=True)
class LoopResponse:
    """Samples of the force-loop model at the control ticks."""

    t: np.ndarray  # s
    force: np.ndarray  # N, the contact force read at each tick
    position: np.ndarray  # mm, robot (tool) position
    velocity: np.ndarray  # mm/s, the commanded velocity of each tick


def _discretize(omega: float, zeta: float, period: float):
    """One period of [x, xdot, x_d] with the setpoint x_d held (it steps at the tick, not here).

    Returns (Phi, dis): the state after a period, and the response to a constant acceleration
    disturbance of the servo over the period.
    """
    from scipy.linalg import expm

    a = np.array([[0.0, 1.0, 0.0],
                  [-omega ** 2, -2 * zeta * omega, omega ** 2],
                  [0.0, 0.0, 0.0]])
    d = np.array([[0.0], [1.0], [0.0]])  # an acceleration disturbance on the servo
    h = period
    m = np.zeros((4, 4))
    m[:3, :3] = a * h
    m[:3, 3:4] = d * h
    e = expm(m)
    return e[:3, :3], e[:3, 3]


def force_loop(*, kp: float, ki: float, compliance: float, force: float, omega: float = 11.0,
               zeta: float = 0.75, rate: float = 50.0, gap: float = 0.0, duration: float = 2.0,
               wall_velocity: float = 0.0, disturbance: float = 0.0, disturbance_at: float = 0.0,
               servo_stiffness: float = 0.0, setpoint_weight: float = 0.0,
               delay: int = 0) -> LoopResponse:
    """The sampled external force loop of the paper against a wall (see the module docstring).

    ``gap`` is the free distance to the wall at t = 0 (0: touching with zero force);
    ``wall_velocity`` moves the wall away from the tool (eq. 16); ``disturbance`` (N) is a
    step force in the actuation from ``disturbance_at`` on, acting on a position servo of
    stiffness ``servo_stiffness`` (N/mm) — it deflects the robot by F/k_pp in steady state,
    filtered by h(s) (eq. 19). ``setpoint_weight`` b lets the proportional term act on
    ``b·F_d - F``: 0 (the default) is the law the runtime executes (docs/laws.md: the proportional
    part sees the measured force only), 1 eq. 11 in error form (a setpoint step kicks the
    position setpoint by ``c·kp·F_d`` at once).
    ``delay`` is the computation delay in ticks (the command of tick k acts from tick k+delay).
    """
    period = 1.0 / rate
    phi, dis = _discretize(omega, zeta, period)
    k0 = 1.0 / compliance
    n = int(round(duration * rate)) + 1
    t = np.arange(n) * period
    f_out, x_out, v_out = np.zeros(n), np.zeros(n), np.zeros(n)
    z = np.zeros(3)  # robot position, its rate, the position setpoint
    integral = 0.0
    queue = [0.0] * delay
    xd_prev = 0.0  # the robot rests at its setpoint before t = 0
    # an actuation force F on a PD servo of stiffness k_pp acts like an acceleration
    # F·wp²/k_pp: in steady state it shifts the robot by F/k_pp (eq. 19)
    accel = disturbance * omega ** 2 / servo_stiffness if servo_stiffness else 0.0
    for k in range(n):
        wall = gap + wall_velocity * t[k]
        f = k0 * max(0.0, z[0] - wall)
        e = force - f
        integral += e * period  # the integral includes the current sample (backward rectangle)
        xd = compliance * (kp * (setpoint_weight * force - f) + ki * integral)  # eq. 11, position form
        u = (xd - xd_prev) / period
        xd_prev = xd
        queue.append(u)
        v = queue.pop(0)  # the command that acts over this period
        f_out[k], x_out[k], v_out[k] = f, z[0], u
        # the new setpoint x_d + T·v steps at the tick and is held; between ticks the contact
        # does not act on the robot (assumption 1 of §4.1), so the whole period is one exact
        # step of the linear position loop
        z[2] += period * v
        z = phi @ z + dis * (accel if t[k] >= disturbance_at else 0.0)
    return LoopResponse(t, f_out, x_out, v_out)
