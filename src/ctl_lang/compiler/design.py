# design.py - control design rules of part II §2: gains of the I, PI and state-feedback laws
"""Design rules for the external force and tracking laws (DESIGN.md §4, paper §2).

All force laws are normalised by the compliance ``c = 1/k0`` (paper eq. 8, 11), so a design
depends only on the identified position loop ``h(s) = wp²/(s² + 2·zp·wp·s + wp²)``:

* **I** ``g_c = c·ki/s`` with ``ki ≈ 0.5·wp`` (eq. 9); ``K_vx = c·ki`` (eq. 10).
* **PI** ``g_c = c·(kp + ki/s)`` with ``kp ≈ 1, ki ≈ wp`` (eq. 13), i.e. the break frequency
  ``ki/kp = wp`` (eq. 12); ``K_vx = c·ki`` (eq. 14). When only one of the two gains is written,
  the other follows from eq. 12.
* **state_feedback** on the third-order model ``k0·h(s)/s`` (§2.3) in phase variables
  ``(F, dF/dt, d²F/dt²)``; law ``v = c·(g1·e − g2·Ḟ − g3·F̈)``. The closed-loop poles are
  placed relative to the position loop: one real pole at ``−omega`` and a pair with the damping of
  the position loop, ``omega·(−zp ± j·√(1−zp²))``, with ``omega = wp`` unless written. Gains are
  found by matching the characteristic polynomial (exact for the phase-variable form, and the
  same as ``scipy.signal.place_poles`` — tested — without importing scipy, which ``ctl check``
  must not do). ``K_vx = c·g1``.
* **speed = N %** scales every *designed* gain (the paper's 71 % and 50 % PI controllers);
  gains written in the program are kept as written.

Tracking laws (I, PI on the tracking angle) are not normalised by a compliance: the default is
``I(ki = 1 /s)`` (the paper's contour experiment, a deliberately slow tracker); a PI with no gains
gets ``ki = 1 /s`` and ``kp = ki/wp`` (break frequency at the position loop, as eq. 12).

How the runtime executes the laws (velocity form, initialisation, delay) is written in
``docs/laws.md`` and in :mod:`ctl_lang.compiler.stability`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Mapping, Optional

from .plan import LawPlan

__all__ = ["LawSpec", "LAW_ARGS", "design_force_law", "design_tracking_law", "K_vx_force",
           "K_vx_tracking", "state_feedback_gains", "state_feedback_poles", "closed_loop_poles_sf",
           "DEFAULT_TRACKING_KI"]

DEFAULT_TRACKING_KI = 1.0  # 1/s, paper §5.2: k_ti = 1 /s suffices for the contour

# Accepted law arguments and their kind: gains of the velocity-form laws (docs/laws.md).
LAW_ARGS: dict[str, dict[str, str]] = {
    "I": {"ki": "rate", "speed": "fraction"},
    "PI": {"kp": "number", "ki": "rate", "speed": "fraction"},
    "state_feedback": {"g1": "rate", "g2": "number", "g3": "time", "omega": "rate",
                       "speed": "fraction"},
}


@dataclass(frozen=True)
class LawSpec:
    """A law as written: its name and the canonical values of the gains given (None = design)."""

    name: str
    args: Mapping[str, float]

    def get(self, key: str) -> Optional[float]:
        return self.args.get(key)


def _speed(spec: LawSpec) -> float:
    speed = spec.get("speed")
    return 1.0 if speed is None else float(speed)


def design_force_law(spec: Optional[LawSpec], omega: float, zeta: float) -> LawPlan:
    """The gains of a force law on a position loop (omega rad/s, zeta); None means `PI` designed."""
    spec = spec or LawSpec("PI", {})
    speed = _speed(spec)
    if spec.name == "I":
        ki = spec.get("ki")
        designed = ki is None
        if designed:
            ki = 0.5 * omega * speed  # eq. (9)
        return LawPlan("I", kp=0.0, ki=float(ki), speed=speed, designed=designed)
    if spec.name == "PI":
        kp, ki = spec.get("kp"), spec.get("ki")
        designed = kp is None and ki is None
        if designed:  # eq. (13), scaled
            kp, ki = 1.0 * speed, omega * speed
        elif kp is None:  # eq. (12): break frequency at the position loop
            kp = ki / omega
        elif ki is None:
            ki = kp * omega
        return LawPlan("PI", kp=float(kp), ki=float(ki), speed=speed, designed=designed)
    if spec.name == "state_feedback":
        written = [spec.get(k) for k in ("g1", "g2", "g3")]
        if all(g is not None for g in written):
            gains = tuple(float(g) for g in written)
            designed = False
        else:
            bandwidth = spec.get("omega") or omega
            poles = state_feedback_poles(bandwidth, zeta)
            designed_gains = state_feedback_gains(poles, omega, zeta)
            gains = tuple(g * speed if w is None else float(w) for g, w in zip(designed_gains, written))
            designed = all(w is None for w in written)
        poles = tuple(closed_loop_poles_sf(gains, omega, zeta))
        return LawPlan("state_feedback", kp=gains[1], ki=gains[0], speed=speed, designed=designed,
                       gains=gains, poles=poles)
    raise ValueError(f"unknown force law {spec.name!r}")


def design_tracking_law(spec: Optional[LawSpec], omega: float) -> LawPlan:
    """The gains of a tracking law (I or PI on the angle error); None means `I(ki = 1 /s)`."""
    spec = spec or LawSpec("I", {})
    speed = _speed(spec)
    if spec.name == "I":
        ki = spec.get("ki")
        designed = ki is None
        return LawPlan("I", kp=0.0, ki=float(DEFAULT_TRACKING_KI * speed if designed else ki),
                       speed=speed, designed=designed)
    if spec.name == "PI":
        kp, ki = spec.get("kp"), spec.get("ki")
        designed = kp is None and ki is None
        if ki is None:
            ki = DEFAULT_TRACKING_KI * (speed if designed else 1.0)
        if kp is None:
            kp = ki / omega
        return LawPlan("PI", kp=float(kp), ki=float(ki), speed=speed, designed=designed)
    raise ValueError(f"a tracking direction takes an I or PI law, not {spec.name!r}")


def K_vx_force(law: LawPlan, compliance: float) -> float:
    """Static velocity error coefficient of a force law, eq. (4): ``c·ki`` (eq. 10, 14)."""
    return compliance * law.ki


def K_vx_tracking(law: LawPlan) -> float:
    """Velocity coefficient of a tracking law: its integral gain, 1/s (paper §5.2)."""
    return law.ki


# ---- state feedback on the third-order model k0·h(s)/s ---------------------------------------

def state_feedback_poles(bandwidth: float, zeta: float) -> list[complex]:
    """Closed-loop poles relative to the bandwidth: ``−ω`` and ``ω·(−ζ ± j·√(1−ζ²))``."""
    z = min(max(zeta, 0.0), 1.0)
    im = bandwidth * math.sqrt(1.0 - z * z)
    return [complex(-bandwidth, 0.0), complex(-bandwidth * z, im), complex(-bandwidth * z, -im)]


def plant_phase_variable(omega: float, zeta: float):
    """(A, B) of the normalised plant ``h(s)/s`` in phase variables (F, Ḟ, F̈), input ``k0·v``."""
    A = [[0.0, 1.0, 0.0], [0.0, 0.0, 1.0], [0.0, -omega * omega, -2.0 * zeta * omega]]
    B = [[0.0], [0.0], [omega * omega]]
    return A, B


def state_feedback_gains(poles, omega: float, zeta: float) -> tuple[float, float, float]:
    """Gains (g1, g2, g3) placing the poles of ``s³ + (2ζω + ω²g3)s² + ω²(1+g2)s + ω²g1``."""
    # (s − p1)(s − p2)(s − p3) = s³ + a2 s² + a1 s + a0, coefficients real for conjugate pairs
    p1, p2, p3 = poles
    a2 = -(p1 + p2 + p3).real
    a1 = (p1 * p2 + p1 * p3 + p2 * p3).real
    a0 = -(p1 * p2 * p3).real
    w2 = omega * omega
    return (a0 / w2, a1 / w2 - 1.0, (a2 - 2.0 * zeta * omega) / w2)


def closed_loop_poles_sf(gains, omega: float, zeta: float) -> list[complex]:
    """Continuous closed-loop poles of the state-feedback loop with these gains."""
    import numpy as np

    g1, g2, g3 = gains
    w2 = omega * omega
    roots = np.roots([1.0, 2.0 * zeta * omega + w2 * g3, w2 * (1.0 + g2), w2 * g1])
    return sorted((complex(round(r.real, 12), round(r.imag, 12)) for r in roots),
                  key=lambda p: (p.real, p.imag))
