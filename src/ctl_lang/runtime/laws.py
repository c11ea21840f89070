# laws.py - discrete force and tracking laws in velocity form, normalised by the compliance
"""The external control laws of part II, executed at the control rate in velocity form.

The paper writes each law in position form ``x_d = g_c(s)·e`` with ``e = F_d − F``; the runtime's
output is a velocity (the backend integrates the commanded twist into position setpoints), so
each law is its backward-difference derivative (exactly the forms of ``docs/laws.md``, the
ones the compiler's stability check assumes):

* **I** (paper eq. 8):  ``v_k = c·ki·e_k``
* **PI** (paper eq. 11, setpoint weight 0): ``v_k = c·(−kp·(F_k − F_{k−1})/T + ki·e_k)``.
  The loop of eq. 11 (same closed-loop poles, ``K_vx = c·ki``, same disturbance rejection and
  tracking of a moving workpiece), but the proportional term acts on the measured force, not on
  the error. Why: with the error form ``kp·(e_k − e_{k−1})/T`` a setpoint step ΔF commands a
  one-tick velocity spike ``c·kp·ΔF/T`` (250 mm/s for 15 N at 3 N/mm and 50 Hz), a position jump
  of ``c·kp·ΔF`` the robot cannot follow; with the force form a setpoint step is taken up by the
  integral term and the force rises as fast as the position loop (paper §5.1: 0.24 s for both).
  At a move's first tick ``F_{k−1} = F_k`` (no derivative kick) unless the previous move also
  controlled this direction in force, whose last force then carries over.
* **state feedback** (paper §2.3, third-order model ``k0·h(s)/s``):
  ``v_k = c·(g1·e_k − g2·Ḟ_k − g3·F̈_k)``, derivatives of the measured force by backward
  differences.

``c`` is the direction's compliance (mm/N or rad/(N*mm)), so that ``c·k0 = 1`` and the same
gains fit any stiffness. Tracking laws act on the estimated angle error θ (there is no setpoint,
so the tracking PI keeps the error form ``kp·(θ_k − θ_{k−1})/T + ki·θ_k``, :class:`TrackPILaw`)
and have no compliance factor (their gains are already in 1/s).

Each law is a small slotted object with ``update(e, F) -> v``; its history (``e_prev``,
``F_prev`` or the last forces) is what carries from one move to the next when a direction stays
force-controlled.
"""

from __future__ import annotations

from typing import Optional

__all__ = ["ForceLaw", "ILaw", "PILaw", "TrackPILaw", "StateFeedbackLaw", "make_force_law",
           "make_track_law"]


class ForceLaw:
    """Base of the force laws: ``update(e, F)`` returns the velocity for this tick."""

    __slots__ = ("e_prev", "F_prev")

    def __init__(self) -> None:
        self.e_prev = 0.0
        self.F_prev: Optional[float] = None  # None: the first tick of a fresh history

    def update(self, e: float, F: float) -> float:  # pragma: no cover - abstract
        raise NotImplementedError

    def carry_from(self, other: Optional["ForceLaw"], e0: float, F0: float) -> None:
        """Initialise the history at a move's first tick.

        ``other`` is the previous move's law of this direction when that move also controlled
        the direction in force (then the history carries over: no kick between moves);
        otherwise the error history starts from zero and the force history from the first
        reading of the move (``F_{k−1} = F_k``: no derivative kick).
        """
        self.e_prev = other.e_prev if other is not None else 0.0
        self.F_prev = other.F_prev if other is not None else None


class ILaw(ForceLaw):
    """Integral force law, paper eq. (8): ``v_k = c·ki·e_k``."""

    __slots__ = ("b",)

    def __init__(self, ki: float, compliance: float) -> None:
        super().__init__()
        self.b = compliance * ki

    def update(self, e: float, F: float) -> float:
        self.e_prev = e
        self.F_prev = F
        return self.b * e


class PILaw(ForceLaw):
    """PI force law, paper eq. (11) with setpoint weight 0 (module docstring).

    ``v_k = c·(−kp·(F_k − F_{k−1})/T + ki·e_k)``; position form ``x_d = c·(−kp·F + ki·∫e dt)``.
    """

    __slots__ = ("a", "b")

    def __init__(self, kp: float, ki: float, compliance: float, period: float) -> None:
        super().__init__()
        self.a = compliance * kp / period
        self.b = compliance * ki

    def update(self, e: float, F: float) -> float:
        Fp = self.F_prev
        v = self.b * e if Fp is None else self.b * e - self.a * (F - Fp)
        self.e_prev = e
        self.F_prev = F
        return v


class TrackPILaw(ForceLaw):
    """PI on the tracking angle error θ (no setpoint, so the error form):
    ``ω_k = kp·(θ_k − θ_{k−1})/T + ki·θ_k``; θ_{−1} = 0 unless carried over."""

    __slots__ = ("a", "b")

    def __init__(self, kp: float, ki: float, period: float) -> None:
        super().__init__()
        self.a = kp / period
        self.b = ki

    def update(self, e: float, F: float) -> float:
        v = self.a * (e - self.e_prev) + self.b * e
        self.e_prev = e
        return v


class StateFeedbackLaw(ForceLaw):
    """State feedback on the third-order model ``k0·h(s)/s`` (paper §2.3).

    ``v_k = c·(g1·e_k − g2·Ḟ_k − g3·F̈_k)`` with ``Ḟ_k = (F_k − F_{k−1})/T`` and
    ``F̈_k = (F_k − 2F_{k−1} + F_{k−2})/T²``; at a move's first tick ``F_{k−1} = F_{k−2} = F_k``.
    """

    __slots__ = ("g1", "g2", "g3", "F1", "F2", "started")

    def __init__(self, gains: tuple[float, ...], compliance: float, period: float) -> None:
        super().__init__()
        g = tuple(gains) + (0.0, 0.0, 0.0)
        self.g1 = compliance * g[0]
        self.g2 = compliance * g[1] / period
        self.g3 = compliance * g[2] / (period * period)
        self.F1 = self.F2 = 0.0
        self.started = False

    def carry_from(self, other, e0, F0) -> None:
        super().carry_from(other, e0, F0)
        if isinstance(other, StateFeedbackLaw) and other.started:
            self.F1, self.F2, self.started = other.F1, other.F2, True

    def update(self, e: float, F: float) -> float:
        if not self.started:
            self.F1 = self.F2 = F
            self.started = True
        v = self.g1 * e - self.g2 * (F - self.F1) - self.g3 * (F - 2.0 * self.F1 + self.F2)
        self.F2, self.F1 = self.F1, F
        self.e_prev = e
        self.F_prev = F
        return v


def make_force_law(law, compliance: float, period: float) -> ForceLaw:
    """The executable law for a :class:`~ctl_lang.compiler.plan.LawPlan` of a force direction."""
    if law is None:
        raise ValueError("a force direction needs a law (the compiler designs one by default)")
    kind = law.type
    if kind == "I":
        return ILaw(law.ki, compliance)
    if kind == "PI":
        return PILaw(law.kp, law.ki, compliance, period)
    if kind == "state_feedback":
        gains = tuple(law.gains) if law.gains else (law.ki, law.kp, 0.0)
        return StateFeedbackLaw(gains, compliance, period)
    raise ValueError(f"unknown law type {kind!r}")


def make_track_law(law, period: float) -> ForceLaw:
    """The law of a tracking direction: ``ω = ki·θ`` (I) or the PI velocity form on θ.

    Tracking gains carry no compliance (they are in 1/s), so the I class is reused with
    ``c = 1``; with no law in the plan the paper's contour law ``I(ki = 1 /s)`` is used.
    """
    if law is None or law.type == "I":
        return ILaw(law.ki if law is not None else 1.0, 1.0)
    if law.type == "PI":
        return TrackPILaw(law.kp, law.ki, period)
    raise ValueError(f"tracking directions take I or PI, not {law.type!r}")
