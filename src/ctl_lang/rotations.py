# rotations.py - 3-D rotations as row-major 3x3 tuples, in plain Python (fast for single matrices)
"""Rotation matrices for the spatial tick loop, the worlds and the planner of ``move to``.

A rotation is a row-major tuple of nine floats, ``(r00, r01, r02, r10, …, r22)``; its columns
are the rotated frame's axes in the fixed one. Everything is written out: for one 3x3 matrix
per call plain floats are several times faster than numpy, and the tick loop calls these every
period. Angles follow DESIGN.md §8: fixed-axis rotations about x, then y, then z,
``R = Rz(az)·Ry(ay)·Rx(ax)``.

Imports nothing heavy: ``ctl check`` may use it.
"""

from __future__ import annotations

import math

__all__ = ["IDENTITY", "exp", "log", "mul", "tmul", "mult", "orthonormalise", "from_xyz", "to_xyz"]

IDENTITY = (1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0)

Rotation = tuple  # nine floats, row-major


def exp(x: float, y: float, z: float) -> Rotation:
    """``exp([w]×)``: the rotation by the rotation vector ``w = (x, y, z)`` (Rodrigues)."""
    t2 = x * x + y * y + z * z
    if t2 < 1e-16:  # second order: exact to rounding for the angles a tick turns
        a, b = 1.0, 0.5
    else:
        t = math.sqrt(t2)
        a, b = math.sin(t) / t, (1.0 - math.cos(t)) / t2
    return (1.0 - b * (y * y + z * z), -a * z + b * x * y, a * y + b * x * z,
            a * z + b * x * y, 1.0 - b * (x * x + z * z), -a * x + b * y * z,
            -a * y + b * x * z, a * x + b * y * z, 1.0 - b * (x * x + y * y))


def log(R: Rotation) -> tuple[float, float, float]:
    """The rotation vector of ``R`` (angle in [0, π]); near a half turn the axis comes from the
    symmetric part, its sign from the antisymmetric one."""
    c = 0.5 * (R[0] + R[4] + R[8] - 1.0)
    vx, vy, vz = R[7] - R[5], R[2] - R[6], R[3] - R[1]  # 2·sin(angle)·axis
    if c > 1.0 - 1e-12:  # nearly the identity: first order
        return 0.5 * vx, 0.5 * vy, 0.5 * vz
    c = max(-1.0, c)
    angle = math.acos(c)
    s = math.sin(angle)
    if s > 1e-4:
        k = angle / (2.0 * s)
        return k * vx, k * vy, k * vz
    # a half turn: R + Rᵀ = 2c·I + 2(1 − c)·n nᵀ
    d = 1.0 - c
    diag = ((R[0] - c) / d, (R[4] - c) / d, (R[8] - c) / d)
    i = max(range(3), key=lambda k: diag[k])
    ni = math.sqrt(max(diag[i], 0.0))
    sym = ((R[1] + R[3]) / (2.0 * d), (R[2] + R[6]) / (2.0 * d), (R[5] + R[7]) / (2.0 * d))  # n0n1, n0n2, n1n2
    n = [0.0, 0.0, 0.0]
    n[i] = ni
    pair = {(0, 1): sym[0], (0, 2): sym[1], (1, 2): sym[2]}
    for j in range(3):
        if j != i:
            n[j] = pair[(min(i, j), max(i, j))] / ni
    if n[0] * vx + n[1] * vy + n[2] * vz < 0.0:
        n = [-v for v in n]
    return angle * n[0], angle * n[1], angle * n[2]


def mul(A: Rotation, B: Rotation) -> Rotation:
    """``A·B``."""
    a0, a1, a2, a3, a4, a5, a6, a7, a8 = A
    b0, b1, b2, b3, b4, b5, b6, b7, b8 = B
    return (a0 * b0 + a1 * b3 + a2 * b6, a0 * b1 + a1 * b4 + a2 * b7, a0 * b2 + a1 * b5 + a2 * b8,
            a3 * b0 + a4 * b3 + a5 * b6, a3 * b1 + a4 * b4 + a5 * b7, a3 * b2 + a4 * b5 + a5 * b8,
            a6 * b0 + a7 * b3 + a8 * b6, a6 * b1 + a7 * b4 + a8 * b7, a6 * b2 + a7 * b5 + a8 * b8)


def tmul(A: Rotation, B: Rotation) -> Rotation:
    """``Aᵀ·B``: ``B`` seen in the axes of ``A``."""
    a0, a1, a2, a3, a4, a5, a6, a7, a8 = A
    b0, b1, b2, b3, b4, b5, b6, b7, b8 = B
    return (a0 * b0 + a3 * b3 + a6 * b6, a0 * b1 + a3 * b4 + a6 * b7, a0 * b2 + a3 * b5 + a6 * b8,
            a1 * b0 + a4 * b3 + a7 * b6, a1 * b1 + a4 * b4 + a7 * b7, a1 * b2 + a4 * b5 + a7 * b8,
            a2 * b0 + a5 * b3 + a8 * b6, a2 * b1 + a5 * b4 + a8 * b7, a2 * b2 + a5 * b5 + a8 * b8)


def mult(A: Rotation, B: Rotation) -> Rotation:
    """``A·Bᵀ``: the rotation from ``B`` to ``A`` in the fixed axes."""
    a0, a1, a2, a3, a4, a5, a6, a7, a8 = A
    b0, b1, b2, b3, b4, b5, b6, b7, b8 = B
    return (a0 * b0 + a1 * b1 + a2 * b2, a0 * b3 + a1 * b4 + a2 * b5, a0 * b6 + a1 * b7 + a2 * b8,
            a3 * b0 + a4 * b1 + a5 * b2, a3 * b3 + a4 * b4 + a5 * b5, a3 * b6 + a4 * b7 + a5 * b8,
            a6 * b0 + a7 * b1 + a8 * b2, a6 * b3 + a7 * b4 + a8 * b5, a6 * b6 + a7 * b7 + a8 * b8)


def orthonormalise(R: Rotation) -> Rotation:
    """The rotation nearest an almost-orthonormal ``R`` (Gram-Schmidt on its columns): what a
    long integration of small turns needs now and then."""
    x = (R[0], R[3], R[6])
    n = math.sqrt(x[0] ** 2 + x[1] ** 2 + x[2] ** 2)
    x = (x[0] / n, x[1] / n, x[2] / n)
    y = (R[1], R[4], R[7])
    d = x[0] * y[0] + x[1] * y[1] + x[2] * y[2]
    y = (y[0] - d * x[0], y[1] - d * x[1], y[2] - d * x[2])
    n = math.sqrt(y[0] ** 2 + y[1] ** 2 + y[2] ** 2)
    y = (y[0] / n, y[1] / n, y[2] / n)
    z = (x[1] * y[2] - x[2] * y[1], x[2] * y[0] - x[0] * y[2], x[0] * y[1] - x[1] * y[0])
    return (x[0], y[0], z[0], x[1], y[1], z[1], x[2], y[2], z[2])


def from_xyz(ax: float, ay: float, az: float) -> Rotation:
    """``Rz(az)·Ry(ay)·Rx(ax)``: fixed-axis rotations about x, then y, then z."""
    cx, sx, cy, sy, cz, sz = math.cos(ax), math.sin(ax), math.cos(ay), math.sin(ay), math.cos(az), math.sin(az)
    return (cz * cy, cz * sy * sx - sz * cx, cz * sy * cx + sz * sx,
            sz * cy, sz * sy * sx + cz * cx, sz * sy * cx - cz * sx,
            -sy, cy * sx, cy * cx)


def to_xyz(R: Rotation) -> tuple[float, float, float]:
    """The fixed-axis angles (ax, ay, az) of ``R`` (the inverse of :func:`from_xyz`; at gimbal
    lock, ay = ±90°, the whole turn about the vertical is put in az)."""
    sy = -R[6]
    sy = 1.0 if sy > 1.0 else -1.0 if sy < -1.0 else sy
    ay = math.asin(sy)
    if abs(sy) < 1.0 - 1e-12:
        return math.atan2(R[7], R[8]), ay, math.atan2(R[3], R[0])
    return 0.0, ay, math.atan2(-R[1], R[4])
