# stability.py - the external loop in discrete time: closed-loop poles, gain margin, step response
"""Stability of one external force or tracking loop at the control rate.

The model (the runtime and the pymunk world implement exactly this, see ``notes/laws.md``):

* the law runs every ``T = 1/rate`` seconds on the measurement taken at ``t_k`` and its output
  ``v_k`` (a velocity) is sent in the same tick (``delay`` ticks of computation delay, 0 by
  default: the paper's robot has negligible dead time, §5);
* the robot integrates it into a position setpoint, ``x_d,k+1 = x_d,k + T·v_k``, applied as a
  **step** at ``t_k`` and held over the period (zero-order hold on the position, as the paper's
  controller sends position setpoints to the joint controllers);
* the position loop ``h(s) = ω²/(s² + 2ζω s + ω²)`` follows the held setpoint: sampled with a
  zero-order hold on its input, ``Z_zoh{h(s)}``. From ``v`` to the position the plant is
  ``Z_zoh{h(s)}·T·z/(z − 1)`` (the accumulator includes this tick's command) ``= T·Z{h(s)/s}``;
* contact stiffness ``k0`` times the law's compliance ``c = 1/k0`` is 1 (the laws are normalised,
  paper eq. 8, 11), so the loop depends on the gains and the robot only.

Laws in velocity form (``e_k = F_d − F_k``):

* I:  ``u_k = ki·e_k``
* PI: ``u_k = −kp·(F_k − F_{k−1})/T + ki·e_k`` (position form ``−kp·F + ki·∫e``: eq. 11 with the
  proportional term on the measured force, setpoint weight 0 — same characteristic polynomial
  as the error form, so the same verdicts; only the response to a setpoint step differs)
* state feedback: ``u_k = g1·e_k − g2·(F_k − F_{k−1})/T − g3·(F_k − 2F_{k−1} + F_{k−2})/T²``

A tracking loop is checked with the same structure and gain 1: the measured direction of motion
follows the commanded one through the position loop.

Verdict: stable when every closed-loop pole has ``|z| < 1``. The *gain margin* is the factor by
which all gains of the law could grow before a pole leaves the unit circle (found by bisection);
below :data:`NEARLY_UNSTABLE_MARGIN` the design is called nearly unstable. The spectral radius
is reported but not used for that verdict: at 50 Hz any slow integrating loop has ``|z|`` close
to 1 (the paper's own designs give 0.95–0.98) because it is slow, not because it is fragile.

Only numpy is used (``ctl check`` must not import scipy); the matrix exponential is computed by
scaling and squaring.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

__all__ = ["LoopModel", "StabilityResult", "analyse", "closed_loop_matrix", "spectral_radius",
           "gain_margin", "step_response", "rise_time", "NEARLY_UNSTABLE_MARGIN", "zoh_plant"]

NEARLY_UNSTABLE_MARGIN = 1.5  # gains within 2/3 of the stability limit (≈ 3.5 dB) → warning
_MAX_MARGIN = 1000.0  # margins above this are reported as this value (practically unbounded)


@dataclass(frozen=True)
class LoopModel:
    """The robot side of the loop: position loop (omega rad/s, zeta), period T (s), delay (ticks)."""

    omega: float
    zeta: float
    period: float
    delay: int = 0


@dataclass(frozen=True)
class StabilityResult:
    """Closed-loop poles (z-plane), their largest modulus, and the gain margin of the law."""

    stable: bool
    spectral_radius: float
    gain_margin: float  # factor on all gains; < 1 means unstable as written
    poles: tuple[complex, ...] = field(default=())

    @property
    def nearly_unstable(self) -> bool:
        return self.stable and self.gain_margin < NEARLY_UNSTABLE_MARGIN

    def to_json(self) -> dict:
        return {"stable": self.stable, "spectral_radius": round(self.spectral_radius, 6),
                "gain_margin": round(self.gain_margin, 4)}


def _expm(M: np.ndarray) -> np.ndarray:
    """Matrix exponential by scaling and squaring a Taylor series (small matrices only)."""
    norm = np.linalg.norm(M, 1)
    squarings = max(0, int(math.ceil(math.log2(norm))) + 1) if norm > 0.5 else 0
    A = M / (2 ** squarings)
    result, term = np.eye(len(M)), np.eye(len(M))
    for n in range(1, 20):
        term = term @ A / n
        result = result + term
    for _ in range(squarings):
        result = result @ result
    return result


def zoh_plant(model: LoopModel):
    """The plant from the commanded velocity to the (normalised) force, states (x_d, p, ṗ).

    Per tick: ``x_d ← x_d + T·u_k`` (a step at ``t_k``), then ``(p, ṗ)`` follow the held ``x_d``
    through ``h(s)`` for one period (exact: ``Ad, Bd`` are the ZOH discretisation of ``h(s)``).
    Returns (Phi, Gamma, C): ``s_{k+1} = Phi s_k + Gamma u_k``, ``F_k = C s_k``.
    """
    w, z, T = model.omega, model.zeta, model.period
    M = np.zeros((3, 3))
    M[:2, :2] = [[0.0, 1.0], [-w * w, -2.0 * z * w]]
    M[1, 2] = w * w
    E = _expm(M * T)
    Ad, Bd = E[:2, :2], E[:2, 2:]
    Phi = np.zeros((3, 3))
    Phi[0, 0] = 1.0
    Phi[1:, :1] = Bd
    Phi[1:, 1:] = Ad
    Gamma = np.vstack([[[T]], Bd * T])  # this tick's command is in the setpoint held over the period
    return Phi, Gamma, np.array([[0.0, 1.0, 0.0]])


def _controller(law_type: str, gains: tuple[float, ...], T: float):
    """Discrete controller (Ac, Bc, Cc, Dc) from the measured force F to u (with F_d = 0)."""
    if law_type == "I":
        (ki,) = gains
        return np.zeros((0, 0)), np.zeros((0, 1)), np.zeros((1, 0)), np.array([[-ki]])
    if law_type == "PI":
        kp, ki = gains
        # state m_k = F_{k-1};  u = -kp (F_k - m_k)/T + ki e_k  (e_k = -F_k)
        return (np.array([[0.0]]), np.array([[1.0]]), np.array([[kp / T]]),
                np.array([[-(kp / T + ki)]]))
    if law_type == "state_feedback":
        g1, g2, g3 = gains
        # states (F_{k-1}, F_{k-2})
        Ac = np.array([[0.0, 0.0], [1.0, 0.0]])
        Bc = np.array([[1.0], [0.0]])
        Cc = np.array([[g2 / T + 2.0 * g3 / T ** 2, -g3 / T ** 2]])
        Dc = np.array([[-g1 - g2 / T - g3 / T ** 2]])
        return Ac, Bc, Cc, Dc
    raise ValueError(f"unknown law {law_type!r}")


def law_gains(law) -> tuple[str, tuple[float, ...]]:
    """The (type, gains) of a LawPlan in the order :func:`_controller` expects."""
    if law.type == "I":
        return "I", (law.ki,)
    if law.type == "PI":
        return "PI", (law.kp, law.ki)
    return "state_feedback", tuple(law.gains)


def closed_loop_matrix(law_type: str, gains, model: LoopModel) -> np.ndarray:
    """The closed-loop state matrix of plant, delay line and controller."""
    Phi, Gam, C = zoh_plant(model)
    Ac, Bc, Cc, Dc = _controller(law_type, tuple(gains), model.period)
    n_p, n_c, d = 3, Ac.shape[0], model.delay
    n = n_p + d + n_c
    M = np.zeros((n, n))
    M[:n_p, :n_p] = Phi
    ctrl_row = np.zeros((1, n))  # u_k as a function of the state
    ctrl_row[:, :n_p] = Dc @ C
    ctrl_row[:, n_p + d:] = Cc
    if d == 0:
        M[:n_p, :] += Gam @ ctrl_row
    else:
        M[:n_p, n_p + d - 1:n_p + d] += Gam  # the oldest command in the delay line acts
        M[n_p, :] = ctrl_row  # newest command enters the line
        for i in range(1, d):
            M[n_p + i, n_p + i - 1] = 1.0
    if n_c:
        M[n_p + d:, :n_p] = Bc @ C
        M[n_p + d:, n_p + d:] = Ac
    return M


def spectral_radius(law_type: str, gains, model: LoopModel) -> float:
    """Largest modulus of the closed-loop poles."""
    return float(max(abs(np.linalg.eigvals(closed_loop_matrix(law_type, gains, model)))))


def _stable(law_type, gains, model) -> bool:
    return spectral_radius(law_type, gains, model) < 1.0 - 1e-12


def gain_margin(law_type: str, gains, model: LoopModel, iterations: int = 50) -> float:
    """The factor λ on all gains at which the loop becomes unstable (bisection from below)."""
    gains = tuple(gains)

    def ok(scale):
        return _stable(law_type, tuple(g * scale for g in gains), model)

    if ok(1.0):
        lo, hi = 1.0, 2.0
        while ok(hi):
            lo, hi = hi, hi * 2.0
            if hi > _MAX_MARGIN:
                return _MAX_MARGIN
    else:
        lo, hi = 0.0, 1.0
        # a vanishing gain leaves the integrator pole on the unit circle; search from a small one
        probe = 1e-3
        while probe < 1.0 and not ok(probe):
            probe *= 2.0
        if probe >= 1.0:
            return 0.0
        lo = probe
    for _ in range(iterations):
        mid = 0.5 * (lo + hi)
        if ok(mid):
            lo = mid
        else:
            hi = mid
    return lo


def analyse(law_type: str, gains, model: LoopModel) -> StabilityResult:
    """Poles, spectral radius and gain margin of one loop."""
    M = closed_loop_matrix(law_type, gains, model)
    poles = np.linalg.eigvals(M)
    radius = float(max(abs(poles)))
    margin = gain_margin(law_type, gains, model)
    ordered = tuple(sorted((complex(p) for p in poles), key=lambda p: (-abs(p), p.imag)))
    return StabilityResult(radius < 1.0 - 1e-12, radius, margin, ordered)


def step_response(law_type: str, gains, model: LoopModel, seconds: float = 3.0) -> np.ndarray:
    """Normalised force after a unit step of F_d from contact at rest, one value per tick."""
    Phi, Gam, C = zoh_plant(model)
    T = model.period
    p = np.zeros((3, 1))
    queue = [0.0] * model.delay
    F_hist = [0.0, 0.0]  # at rest in contact: F_{-1} = F_{-2} = F_0 = 0 (laws.md)
    out = []
    for _ in range(int(round(seconds / T)) + 1):
        F = float((C @ p)[0, 0])
        out.append(F)
        e = 1.0 - F
        if law_type == "I":
            u = gains[0] * e
        elif law_type == "PI":
            u = -gains[0] * (F - F_hist[0]) / T + gains[1] * e  # P on the measured force
        else:
            g1, g2, g3 = gains
            u = g1 * e - g2 * (F - F_hist[0]) / T - g3 * (F - 2 * F_hist[0] + F_hist[1]) / T ** 2
        F_hist = [F, F_hist[0]]
        queue.append(u)
        applied = queue.pop(0)
        p = Phi @ p + Gam * applied
    return np.array(out)


def rise_time(law_type: str, gains, model: LoopModel, level: float = 0.9) -> float | None:
    """Time (s) for the force to first reach ``level`` of a step, linearly interpolated."""
    y = step_response(law_type, gains, model)
    T = model.period
    for k in range(1, len(y)):
        if y[k] >= level:
            frac = (level - y[k - 1]) / (y[k] - y[k - 1]) if y[k] != y[k - 1] else 0.0
            return (k - 1 + frac) * T
    return None
