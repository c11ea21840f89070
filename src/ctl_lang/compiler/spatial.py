# spatial.py - the 6x6 compliance of a spatial robot as the task frame sees it (DESIGN.md §8)
"""The compliance matrix in the task frame, and what the decoupling by it can and cannot remove.

The compliant wrist is six springs acting about its *centre* ``c`` (a point given relative to
the tool tip, in tool axes): in the centre's own axes its compliance is diagonal,
``C_c = diag(cx, cy, cz, cax, cay, caz)``. The task frame sees it from its own origin and axes,
where it is a full 6x6 matrix. Two changes of reference give it:

* moving the reference point of a wrench ``w = (f, m)`` from P to Q keeps ``f`` and adds
  ``(P − Q) × f`` to the moment: ``w_Q = S(P − Q)·w_P`` with ``S(d) = [[I, 0], [[d]×, I]]``; the
  deflection twist ``δ = (d, φ)`` moves the dual way, ``δ_P = S(P − Q)ᵀ·δ_Q``; so a compliance
  taken about Q is ``C_P = S(P − Q)ᵀ·C_Q·S(P − Q)``;
* turning the axes by ``R`` (columns: the new axes in the old ones) gives ``Rbᵀ·C·Rb`` with
  ``Rb = diag(R, R)``.

Part II decouples the six one-dimensional loops with this matrix (the ``K⁻¹`` of its Fig. 7):
each force law computes its output as if its direction were alone, normalised by the
compliance (a rate of force, N/s or N·mm/s), and the velocities sent are ``C_FF`` times these —
the block of the matrix between the force-controlled directions. The wrist then answers each law
in its own direction only. What the decoupling cannot remove is the block ``C_VF``: a change of
force in a force direction deflects the tool along a *velocity* direction (the robot commands
that direction's velocity, not its deflection); the compiler warns when it is large.

Plain Python (no numpy): ``ctl check`` uses it.
"""

from __future__ import annotations

import math
from typing import Optional, Sequence

from .. import rotations
from ..space import SPATIAL

__all__ = ["DIRECTIONS", "rotation_xyz", "angles_xyz", "task_compliance", "couplings",
           "matmul", "transpose"]

DIRECTIONS = SPATIAL.directions

Matrix = list[list[float]]


def rotation_xyz(ax: float, ay: float, az: float) -> Matrix:
    """``Rz(az)·Ry(ay)·Rx(ax)`` as rows (:func:`ctl_lang.rotations.from_xyz`)."""
    R = rotations.from_xyz(ax, ay, az)
    return [list(R[0:3]), list(R[3:6]), list(R[6:9])]


def angles_xyz(R: Sequence[Sequence[float]]) -> tuple[float, float, float]:
    """The fixed-axis angles (ax, ay, az) of a rotation given as rows (:func:`ctl_lang.rotations.to_xyz`)."""
    return rotations.to_xyz(tuple(v for row in R for v in row))


def transpose(A: Matrix) -> Matrix:
    return [list(row) for row in zip(*A)]


def matmul(A: Matrix, B: Matrix) -> Matrix:
    Bt = list(zip(*B))
    return [[sum(a * b for a, b in zip(row, col)) for col in Bt] for row in A]


def _shift(d: Sequence[float]) -> Matrix:
    """``S(d) = [[I, 0], [[d]×, I]]``: a wrench about P seen about Q, with ``d = P − Q``."""
    x, y, z = d
    S = [[1.0 if i == j else 0.0 for j in range(6)] for i in range(6)]
    S[3][1], S[3][2] = -z, y
    S[4][0], S[4][2] = z, -x
    S[5][0], S[5][1] = -y, x
    return S


def _turn(R: Matrix) -> Matrix:
    """``diag(R, R)``."""
    out = [[0.0] * 6 for _ in range(6)]
    for i in range(3):
        for j in range(3):
            out[i][j] = out[i + 3][j + 3] = R[i][j]
    return out


def task_compliance(compliance: dict[str, float], centre: Optional[Sequence[float]] = None,
                    frame_in_tool: Optional[Matrix] = None,
                    origin_in_tool: Optional[Sequence[float]] = None) -> Matrix:
    """The 6x6 compliance seen at the task frame's origin, in its axes (mm/N, rad/(N*mm), 1/N).

    ``compliance``: the six values of the robot block (about the wrist's centre, tool axes);
    ``centre``: the centre relative to the tool tip, tool axes (None: at the tip);
    ``frame_in_tool``: the task frame's axes as columns in tool axes (None: aligned);
    ``origin_in_tool``: the frame origin relative to the tip, tool axes (None: at the tip).
    """
    C: Matrix = [[compliance[d] if i == j else 0.0 for j in range(6)] for i, d in enumerate(DIRECTIONS)]
    if centre is not None and any(centre):
        S = _shift([-c for c in centre])  # tip − centre
        C = matmul(transpose(S), matmul(C, S))
    if origin_in_tool is not None and any(origin_in_tool):
        S = _shift(origin_in_tool)  # origin − tip
        C = matmul(transpose(S), matmul(C, S))
    if frame_in_tool is not None:
        Rb = _turn(frame_in_tool)
        C = matmul(transpose(Rb), matmul(C, Rb))
    return C


def couplings(C: Matrix, modes: dict[str, str], threshold: float = 0.05) -> list[tuple[str, str, float]]:
    """The (velocity direction, force direction, ρ) pairs whose coupling the decoupling leaves:
    ``ρ = C_vf / sqrt(C_vv·C_ff)``, largest first, those with ``|ρ| > threshold``."""
    out = []
    for i, v in enumerate(DIRECTIONS):
        if modes.get(v) != "velocity":
            continue
        for j, f in enumerate(DIRECTIONS):
            if modes.get(f) != "force":
                continue
            scale = math.sqrt(abs(C[i][i] * C[j][j]))
            rho = C[i][j] / scale if scale > 0 else 0.0
            if abs(rho) > threshold:
                out.append((v, f, rho))
    return sorted(out, key=lambda t: -abs(t[2]))
