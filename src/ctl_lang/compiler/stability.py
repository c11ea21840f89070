# stability.py - the external loop in discrete time: closed-loop poles, gain margin, step response
"""Stability of one external force or tracking loop at the control rate, and its force step.

The model is the loop the runtime and the pymunk world execute (``docs/laws.md``, "One model"):

* the law runs every ``T = 1/rate`` seconds on the measurement taken at ``t_k``; its output
  ``v_k`` (a velocity) is sent ``delay`` ticks later (0 by default: the paper's robot has
  negligible dead time, §5; ``robot { delay … }`` for a real controller);
* the robot integrates it into a position setpoint, ``x_d,k+1 = x_d,k + T·v_k``, applied as a
  **step** at ``t_k`` and held over the period (``hold = "step"``), or — when the joint servos
  work in encoder counts (a position resolution) — interpolated linearly from the last
  setpoint to the new one over the period (``hold = "ramp"``);
* the position loop ``h(s) = ω²/(s² + 2ζω s + ω²)`` follows that setpoint exactly (the matrix
  exponential of h(s) with the held or ramping input over one period);
* the sensor reads the compliance's spring **and damper**, ``F = k0·(δ + τ·dδ/dt)`` with ``τ``
  the robot's ``damping`` (5.6 ms by default), ``δ`` the flange's travel into the contact: in
  contact the tool rests on the workpiece, so its mass does not enter (measured: the world's
  force steps agree with this model to 1e-4 of the step while contact holds);
* contact stiffness ``k0`` times the law's compliance ``c = 1/k0`` is 1 (the laws are normalised,
  paper eq. 8, 11), so the loop depends on the gains and the robot only.

Laws in velocity form (``e_k = F_d − F_k``):

* I:  ``u_k = ki·e_k``
* PI: ``u_k = −kp·(F_k − F_{k−1})/T + ki·e_k`` (position form ``−kp·F + ki·∫e``: eq. 11 with the
  proportional term on the measured force, setpoint weight 0 — same characteristic polynomial
  as the error form, so the same verdicts; only the response to a setpoint step differs)
* state feedback: ``u_k = g1·e_k − g2·(F_k − F_{k−1})/T − g3·(F_k − 2F_{k−1} + F_{k−2})/T²``

A **tracking** loop (``kind = "track"``) is the task frame's orientation against the contact:
the estimate θ is the angle between the frame and the direction the tool moves along the
workpiece (or the contact force's), which the contact sets, not h(s); the executor turns the
frame by ``T·ω_k`` at once (only the twist it sends is delayed). So ``φ_{k+1} = φ_k + T·ω_k``,
``θ_k = ψ − φ_k``: I is stable below ``ki = 2/T`` (100 /s at 50 Hz; measured in the contour
world: stable at 95 /s, contact lost at 105 /s).

Verdict: stable when every closed-loop pole has ``|z| < 1``. The *gain margin* is the factor by
which all gains of the law could grow before a pole leaves the unit circle (found by bisection);
at or below :data:`NEARLY_UNSTABLE_MARGIN` the design is called nearly unstable. Every loop is
also analysed with one more tick of delay than configured (a real controller's worst case):
:attr:`StabilityResult.margin_one_more_tick`. The spectral radius is reported but not used for
that verdict: at 50 Hz any slow integrating loop has ``|z|`` close to 1 (the paper's own designs
give 0.95–0.98) because it is slow, not because it is fragile.

Plain Python only: ``ctl check`` runs this for every force and tracking direction and must start
fast, so no numpy (nor scipy) is imported here. The matrices are at most 6×6: the matrix
exponential is a scaled and squared Taylor series, the poles are the roots of the characteristic
polynomial (Faddeev–LeVerrier, then Aberth's iteration polished by Newton), and the gain margin's
bisection asks only the Schur–Cohn test of that polynomial. The public functions
that hand out matrices or series (:func:`zoh_plant`, :func:`closed_loop_matrix`,
:func:`step_response`) return numpy arrays, importing numpy only when called.
"""

from __future__ import annotations

import cmath
import functools
import math
from dataclasses import dataclass, field, replace
from typing import Optional

__all__ = ["LoopModel", "StabilityResult", "StepMetrics", "analyse", "closed_loop_matrix",
           "spectral_radius", "gain_margin", "step_response", "step_metrics", "rise_time",
           "NEARLY_UNSTABLE_MARGIN", "MAX_STEP_TICKS", "zoh_plant", "closed_loop_poles"]

NEARLY_UNSTABLE_MARGIN = 1.5  # gains within 2/3 of the stability limit (≈ 3.5 dB) → warning
_MAX_MARGIN = 1000.0  # margins above this are reported as this value (practically unbounded)
MAX_STEP_TICKS = 20000  # the step response is followed at most this long (400 s at 50 Hz)

Matrix = list[list[float]]


@dataclass(frozen=True)
class LoopModel:
    """The robot side of one loop.

    ``omega`` (rad/s) and ``zeta``: the position loop h(s); ``period``: T (s); ``delay``: ticks
    between a reading and the command computed from it; ``damping``: the compliance's damping as
    a time constant τ (s), so that the sensor reads ``k0·(δ + τ·dδ/dt)`` (0: a pure spring);
    ``kind``: ``force`` (the loop of a force direction) or ``track`` (the frame's orientation
    loop of a tracking direction, which neither h(s) nor the delay enters: see the module
    docstring); ``hold``: ``step`` (the position setpoint steps at ``t_k`` and is held) or
    ``ramp`` (the joint servos interpolate it linearly from the last setpoint to the new one over
    the period, as the pymunk world's do when a position resolution is set).
    """

    omega: float
    zeta: float
    period: float
    delay: int = 0
    damping: float = 0.0
    kind: str = "force"
    hold: str = "step"  # step: the setpoint steps at t_k; ramp: it is interpolated over the period


@dataclass(frozen=True)
class StabilityResult:
    """Closed-loop poles (z-plane), their largest modulus, and the gain margin of the law.

    ``margin_one_more_tick`` is the gain margin of the same law with one more tick of delay
    than configured (a real controller's worst case); None when not asked for.
    """

    stable: bool
    spectral_radius: float
    gain_margin: float  # factor on all gains; < 1 means unstable as written
    poles: tuple[complex, ...] = field(default=())
    margin_one_more_tick: Optional[float] = None

    @property
    def nearly_unstable(self) -> bool:
        # the boundary itself belongs to "nearly": a margin of exactly 1.5 is warned about
        return self.stable and self.gain_margin <= NEARLY_UNSTABLE_MARGIN * (1.0 + 1e-9)

    @property
    def stable_with_one_more_tick(self) -> Optional[bool]:
        """Whether the loop survives one more tick of delay (None: not analysed)."""
        if self.margin_one_more_tick is None:
            return None
        return self.margin_one_more_tick > 1.0

    def to_json(self) -> dict:
        out = {"stable": self.stable, "spectral_radius": round(self.spectral_radius, 6),
               "gain_margin": round(self.gain_margin, 4),
               "poles": [[round(p.real, 6) + 0.0, round(p.imag, 6) + 0.0] for p in self.poles]}
        if self.margin_one_more_tick is not None:
            out["gain_margin_one_more_tick"] = round(self.margin_one_more_tick, 4)
            out["stable_with_one_more_tick"] = self.stable_with_one_more_tick
        return out


@dataclass(frozen=True)
class StepMetrics:
    """A unit force step from contact at rest, as the model predicts it (times in s).

    ``rise_time_90``: first time the force reaches 90 % of the step (interpolated between
    ticks); ``overshoot``: the peak above the step, as a fraction of it (0 when none);
    ``settling_time_2``: the time after which the force stays within 2 % of the step. A value
    is None when the response does not get there within :data:`MAX_STEP_TICKS` ticks.
    """

    rise_time_90: Optional[float]
    overshoot: Optional[float]
    settling_time_2: Optional[float]

    def to_json(self) -> dict:
        def r(x):
            return None if x is None else round(x, 4)
        return {"rise_time_90": r(self.rise_time_90), "overshoot": r(self.overshoot),
                "settling_time_2": r(self.settling_time_2)}


# ---- small dense matrices as lists of rows --------------------------------------------------

def _zeros(rows: int, cols: int) -> Matrix:
    return [[0.0] * cols for _ in range(rows)]


def _eye(n: int) -> Matrix:
    return [[1.0 if i == j else 0.0 for j in range(n)] for i in range(n)]


def _matmul(A: Matrix, B: Matrix) -> Matrix:
    cols = list(zip(*B))
    return [[sum(a * b for a, b in zip(row, col)) for col in cols] for row in A]


def _expm(M: Matrix) -> Matrix:
    """Matrix exponential by scaling and squaring a Taylor series (small matrices only)."""
    n = len(M)
    norm = max(sum(abs(M[i][j]) for i in range(n)) for j in range(n))
    squarings = max(0, int(math.ceil(math.log2(norm))) + 1) if norm > 0.5 else 0
    A = [[x / (2 ** squarings) for x in row] for row in M]
    result, term = _eye(n), _eye(n)
    for k in range(1, 20):
        term = [[x / k for x in row] for row in _matmul(term, A)]
        result = [[r + t for r, t in zip(rr, tr)] for rr, tr in zip(result, term)]
    for _ in range(squarings):
        result = _matmul(result, result)
    return result


def _charpoly(A: Matrix) -> list[float]:
    """Coefficients of det(zI − A), highest power first (Faddeev–LeVerrier)."""
    n = len(A)
    coeffs = [1.0]
    Mk = _zeros(n, n)
    for k in range(1, n + 1):
        Mk = _matmul(A, Mk)
        for i in range(n):
            Mk[i][i] += coeffs[-1]
        AM = _matmul(A, Mk)
        coeffs.append(-sum(AM[i][i] for i in range(n)) / k)
    return coeffs


def _polyval(coeffs, z):
    value = 0j
    for c in coeffs:
        value = value * z + c
    return value


def _roots(coeffs: list[float]) -> list[complex]:
    """Roots of a monic polynomial (highest power first): Aberth's iteration, Newton polish."""
    n = len(coeffs) - 1
    if n <= 0:
        return []
    deriv = [c * (n - i) for i, c in enumerate(coeffs[:-1])]
    radius = 1.0 + max(abs(c) for c in coeffs[1:])
    roots = [0.5 * radius * cmath.exp(1j * (2 * math.pi * k / n + 0.4)) for k in range(n)]
    for _ in range(500):
        moved = 0.0
        for i in range(n):
            z = roots[i]
            p, dp = _polyval(coeffs, z), _polyval(deriv, z)
            if p == 0:
                continue
            ratio = p / dp if dp != 0 else p
            repulsion = sum(1.0 / (z - roots[j]) for j in range(n) if j != i and z != roots[j])
            step = ratio / (1.0 - ratio * repulsion)
            roots[i] = z - step
            moved = max(moved, abs(step))
        if moved < 1e-15:
            break
    for i in range(n):  # a few Newton steps on the polynomial itself
        for _ in range(3):
            dp = _polyval(deriv, roots[i])
            if dp == 0:
                break
            roots[i] -= _polyval(coeffs, roots[i]) / dp
    return roots


# ---- the loop ----------------------------------------------------------------------------------

@functools.lru_cache(maxsize=64)
def _plant(model: LoopModel) -> tuple[Matrix, Matrix, list[float]]:
    """(Phi, Gamma, C) of the plant from the commanded velocity to the normalised reading.

    A force loop has the states ``(x_d, p, ṗ)`` and reads ``F/k0 = p + τ·ṗ`` (spring and
    damper of the compliance, the tool resting on the workpiece); a tracking loop has the one
    state φ (the frame's angle against the contact), ``φ ← φ + T·ω``, read directly.
    Cached: the gain margin's bisection asks for the same plant many times. Callers copy it.
    """
    T = model.period
    if model.kind == "track":
        return [[1.0]], [[T]], [1.0]
    w, z = model.omega, model.zeta
    if model.hold == "ramp":
        # states (p, ṗ, u, r): h(s) driven by the setpoint u ramping at r = the commanded velocity
        # from the last setpoint, which it reaches T later
        M = [[0.0, 1.0, 0.0, 0.0], [-w * w, -2.0 * z * w, w * w, 0.0], [0.0, 0.0, 0.0, 1.0], [0.0] * 4]
        E = _expm([[x * T for x in row] for row in M])
        Phi = [[1.0, 0.0, 0.0],
               [E[0][2], E[0][0], E[0][1]],
               [E[1][2], E[1][0], E[1][1]]]
        Gamma = [[T], [E[0][3]], [E[1][3]]]
        return Phi, Gamma, [0.0, 1.0, model.damping]
    M = [[0.0, 1.0, 0.0], [-w * w, -2.0 * z * w, w * w], [0.0, 0.0, 0.0]]
    E = _expm([[x * T for x in row] for row in M])
    Phi = [[1.0, 0.0, 0.0],
           [E[0][2], E[0][0], E[0][1]],
           [E[1][2], E[1][0], E[1][1]]]
    Gamma = [[T], [E[0][2] * T], [E[1][2] * T]]  # this tick's command is in the held setpoint
    return Phi, Gamma, [0.0, 1.0, model.damping]


def zoh_plant(model: LoopModel):
    """The plant from the commanded velocity to the (normalised) reading, as numpy arrays.

    Force loop, states ``(x_d, p, ṗ)``: per tick ``x_d ← x_d + T·u_k`` (a step at ``t_k``),
    then ``(p, ṗ)`` follow the held ``x_d`` through ``h(s)`` for one period (exact: the ZOH
    discretisation of ``h(s)``); the reading is ``p + τ·ṗ``. Returns (Phi, Gamma, C):
    ``s_{k+1} = Phi s_k + Gamma u_k``, ``F_k = C s_k``.
    """
    import numpy as np

    Phi, Gamma, C = _plant(model)
    return np.array(Phi), np.array(Gamma), np.array([C])


def _controller(law_type: str, gains: tuple[float, ...], T: float):
    """Discrete controller (Ac, Bc, Cc, Dc) from the measured force F to u (with F_d = 0)."""
    if law_type == "I":
        (ki,) = gains
        return [], [], [], -ki
    if law_type == "PI":
        kp, ki = gains
        # state m_k = F_{k-1};  u = -kp (F_k - m_k)/T + ki e_k  (e_k = -F_k)
        return [[0.0]], [1.0], [kp / T], -(kp / T + ki)
    if law_type == "state_feedback":
        g1, g2, g3 = gains
        # states (F_{k-1}, F_{k-2})
        return ([[0.0, 0.0], [1.0, 0.0]], [1.0, 0.0], [g2 / T + 2.0 * g3 / T ** 2, -g3 / T ** 2],
                -g1 - g2 / T - g3 / T ** 2)
    raise ValueError(f"unknown law {law_type!r}")


def law_gains(law) -> tuple[str, tuple[float, ...]]:
    """The (type, gains) of a LawPlan in the order :func:`_controller` expects."""
    if law.type == "I":
        return "I", (law.ki,)
    if law.type == "PI":
        return "PI", (law.kp, law.ki)
    return "state_feedback", tuple(law.gains)


def _closed_loop(law_type: str, gains, model: LoopModel) -> Matrix:
    """The closed-loop state matrix of plant, delay line and controller (lists of rows)."""
    Phi, Gam, C = _plant(model)
    Ac, Bc, Cc, Dc = _controller(law_type, tuple(gains), model.period)
    n_p, n_c, d = len(Phi), len(Ac), _delay_ticks(model)
    n = n_p + d + n_c
    M = _zeros(n, n)
    for i in range(n_p):
        M[i][:n_p] = list(Phi[i])
    ctrl_row = [0.0] * n  # u_k as a function of the state
    for j in range(n_p):
        ctrl_row[j] = Dc * C[j]
    for j in range(n_c):
        ctrl_row[n_p + d + j] = Cc[j]
    if d == 0:
        for i in range(n_p):
            for j in range(n):
                M[i][j] += Gam[i][0] * ctrl_row[j]
    else:
        for i in range(n_p):
            M[i][n_p + d - 1] += Gam[i][0]  # the oldest command in the delay line acts
        M[n_p] = ctrl_row  # newest command enters the line
        for i in range(1, d):
            M[n_p + i][n_p + i - 1] = 1.0
    for i in range(n_c):
        for j in range(n_p):
            M[n_p + d + i][j] = Bc[i] * C[j]
        for j in range(n_c):
            M[n_p + d + i][n_p + d + j] = Ac[i][j]
    return M


def _delay_ticks(model: LoopModel) -> int:
    # the executor delays the twist it sends, not the task frame it integrates: a tracking loop
    # (the frame's angle against the contact) has no delay in it
    return 0 if model.kind == "track" else model.delay


def closed_loop_matrix(law_type: str, gains, model: LoopModel):
    """The closed-loop state matrix of plant, delay line and controller (a numpy array)."""
    import numpy as np

    return np.array(_closed_loop(law_type, gains, model))


def closed_loop_poles(law_type: str, gains, model: LoopModel) -> list[complex]:
    """The closed-loop poles in the z-plane."""
    return _roots(_charpoly(_closed_loop(law_type, gains, model)))


def spectral_radius(law_type: str, gains, model: LoopModel) -> float:
    """Largest modulus of the closed-loop poles."""
    return max(abs(p) for p in closed_loop_poles(law_type, gains, model))


def _schur_stable(coeffs: list[float]) -> bool:
    """All roots strictly inside the unit circle (Schur–Cohn recursion on real coefficients).

    Each step divides out the reflection coefficient ``k = a_n/a_0`` (constant term over
    leading one); the polynomial is stable exactly when every ``|k| < 1``.
    """
    a = list(coeffs)
    while len(a) > 1:
        k = a[-1] / a[0]
        if not abs(k) < 1.0 - 1e-12:
            return False
        a = [x - k * y for x, y in zip(a[:-1], a[:0:-1])]
    return True


def _stable(law_type, gains, model) -> bool:
    # a yes/no is all the bisection needs: the Schur–Cohn test, no roots
    return _schur_stable(_charpoly(_closed_loop(law_type, gains, model)))


def gain_margin(law_type: str, gains, model: LoopModel, iterations: int = 36) -> float:
    """The factor λ on all gains at which the loop becomes unstable (bisection from below; 36
    halvings: within 2e-11 of the bracket, far below the 4 decimals the plan shows)."""
    gains = tuple(gains)
    # one input, one output, every gain scaled together: the closed loop's characteristic
    # polynomial is affine in the scale, a(z) + λ·b(z) (the controller's states do not depend
    # on the gains, its outputs do linearly), so two polynomials serve the whole bisection
    a = _charpoly(_closed_loop(law_type, tuple(0.0 for _ in gains), model))
    b = [x - y for x, y in zip(_charpoly(_closed_loop(law_type, gains, model)), a)]

    def ok(scale):
        return _schur_stable([x + scale * y for x, y in zip(a, b)])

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


def analyse(law_type: str, gains, model: LoopModel, one_more_tick: bool = True) -> StabilityResult:
    """Poles, spectral radius and gain margin of one loop; with ``one_more_tick`` also the
    margin with one more tick of delay than ``model`` has."""
    poles = closed_loop_poles(law_type, gains, model)
    radius = max(abs(p) for p in poles)
    margin = gain_margin(law_type, gains, model)
    ordered = tuple(sorted(poles, key=lambda p: (-abs(p), p.imag)))
    extra = None
    if one_more_tick:
        extra = margin if model.kind == "track" else gain_margin(law_type, gains,
                                                                  replace(model, delay=model.delay + 1))
    return StabilityResult(radius < 1.0 - 1e-12, radius, margin, ordered, extra)


def _step_response(law_type: str, gains, model: LoopModel, seconds: Optional[float] = 3.0,
                   ticks: Optional[int] = None) -> list[float]:
    """The normalised reading after a unit step of the setpoint from contact at rest."""
    Phi, Gam, C = _plant(model)
    n = len(Phi)
    T = model.period
    p = [0.0] * n
    queue = [0.0] * _delay_ticks(model)
    F_hist = [0.0, 0.0]  # at rest in contact: F_{-1} = F_{-2} = F_0 = 0 (docs/laws.md)
    out = []
    count = ticks if ticks is not None else int(round(seconds / T)) + 1
    for _ in range(count):
        F = sum(c * x for c, x in zip(C, p))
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
        p = [sum(Phi[i][j] * p[j] for j in range(n)) + Gam[i][0] * applied for i in range(n)]
    return out


def step_response(law_type: str, gains, model: LoopModel, seconds: float = 3.0):
    """Normalised force after a unit step of F_d from contact at rest, one value per tick."""
    import numpy as np

    return np.array(_step_response(law_type, gains, model, seconds))


def _step_ticks(law_type: str, gains, model: LoopModel) -> int:
    """How many ticks the step response needs to settle well inside 2 % (from the slowest pole)."""
    radius = spectral_radius(law_type, gains, model)
    if not radius < 1.0:
        return MAX_STEP_TICKS
    if radius <= 1e-9:
        return 50
    # the slowest mode has decayed to 1e-4 of any reasonable amplitude, plus a margin
    return min(MAX_STEP_TICKS, int(math.log(1e-4) / math.log(radius)) + 50)


def step_metrics(law_type: str, gains, model: LoopModel) -> StepMetrics:
    """90 % rise, overshoot and 2 % settling of a unit force step from contact at rest.

    All None for an unstable loop (it has no step response to speak of).
    """
    if not spectral_radius(law_type, gains, model) < 1.0 - 1e-12:
        return StepMetrics(None, None, None)
    y = _step_response(law_type, gains, model, ticks=_step_ticks(law_type, gains, model))
    T = model.period
    rise = None
    for k in range(1, len(y)):
        if y[k] >= 0.9:
            frac = (0.9 - y[k - 1]) / (y[k] - y[k - 1]) if y[k] != y[k - 1] else 0.0
            rise = (k - 1 + frac) * T
            break
    outside = [k for k in range(len(y)) if abs(y[k] - 1.0) > 0.02]
    settled = not outside or outside[-1] < len(y) - 10
    settling = ((outside[-1] + 1) * T if outside else 0.0) if settled else None
    overshoot = max(0.0, max(y) - 1.0) if settled else None
    return StepMetrics(rise, overshoot, settling)


def rise_time(law_type: str, gains, model: LoopModel, level: float = 0.9) -> float | None:
    """Time (s) for the force to first reach ``level`` of a step, linearly interpolated."""
    y = _step_response(law_type, gains, model, ticks=_step_ticks(law_type, gains, model))
    T = model.period
    for k in range(1, len(y)):
        if y[k] >= level:
            frac = (level - y[k - 1]) / (y[k] - y[k - 1]) if y[k] != y[k - 1] else 0.0
            return (k - 1 + frac) * T
    return None
