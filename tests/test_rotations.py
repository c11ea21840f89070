# test_rotations.py - the row-major rotation helpers against scipy's, near the identity and a half turn
import math
import random

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from ctl_lang import rotations as r


def vectors(n=120, seed=3):
    rng = random.Random(seed)
    for _ in range(n):
        axis = np.array([rng.uniform(-1, 1) for _ in range(3)])
        axis /= np.linalg.norm(axis)
        angle = rng.choice([rng.uniform(0, math.pi), math.pi - rng.uniform(0, 1e-5), rng.uniform(0, 1e-7)])
        yield axis * angle


@pytest.mark.parametrize("w", list(vectors()), ids=lambda w: f"{np.linalg.norm(w):.3g}")
def test_exp_and_log_agree_with_scipy_up_to_a_half_turn(w):
    R = r.exp(*w)
    assert np.allclose(np.reshape(R, (3, 3)), Rotation.from_rotvec(w).as_matrix(), atol=1e-12)
    # log returns the rotation vector itself (sign included, also a hair below a half turn)
    assert np.allclose(r.log(R), w, atol=1e-6)


def test_products_angles_and_orthonormalising():
    rng = np.random.default_rng(5)
    for _ in range(50):
        a = rng.uniform([-3, -1.5, -3], [3, 1.5, 3])
        A, B = r.from_xyz(*a), r.exp(*rng.uniform(-2, 2, 3))
        MA, MB = np.reshape(A, (3, 3)), np.reshape(B, (3, 3))
        assert np.allclose(MA, Rotation.from_euler("xyz", a).as_matrix(), atol=1e-12)  # fixed axes x, y, z
        assert np.allclose(r.to_xyz(A), a, atol=1e-9)
        assert np.allclose(r.mul(A, B), np.ravel(MA @ MB))
        assert np.allclose(r.tmul(A, B), np.ravel(MA.T @ MB))
        assert np.allclose(r.mult(A, B), np.ravel(MA @ MB.T))
        noisy = tuple(v + 1e-6 * e for v, e in zip(A, rng.standard_normal(9)))
        O = np.reshape(r.orthonormalise(noisy), (3, 3))
        assert np.allclose(O @ O.T, np.eye(3), atol=1e-12) and np.allclose(O, MA, atol=1e-5)
