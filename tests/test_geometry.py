"""Rigid-motion helpers: the rotations spread over all orientations."""

import numpy as np
from scipy.spatial.transform import Rotation

from maris_vision.geometry import rotation_angle, spread_rotations


def test_spread_rotations_cover_every_orientation_and_repeat():
    """200 proper rotations, the same on every call, and none of 2000 random orientations farther than 40 deg from one of them
    (the spiral's covering radius; 200 drawn at random leave gaps beyond 45 deg)."""
    R = spread_rotations(200)
    assert R.shape == (200, 3, 3)
    assert np.allclose(np.einsum("nij,nkj->nik", R, R), np.eye(3)) and np.allclose(np.linalg.det(R), 1.0)
    assert np.array_equal(R, spread_rotations(200))
    probes = Rotation.random(2000, random_state=7).as_matrix()
    farthest = max(min(rotation_angle(p.T @ r) for r in R) for p in probes)
    assert np.degrees(farthest) < 40.0
