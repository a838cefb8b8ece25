"""Shared synthetic data of the perception tests."""

from collections.abc import Callable

import numpy as np
import pytest
import trimesh

from maris_vision.paths import DEFAULT_RIG
from maris_vision.perception.body import Body, projection
from maris_vision.perception.roi_stereo import DisparityImage
from maris_vision.rig import StereoRig


@pytest.fixture(scope="session")
def true_disparity() -> Callable[[Body, np.ndarray], DisparityImage]:
    """A function: the default rig's exact left disparity of a body at T (z-buffered dense surface samples), NaN off the body."""
    rig = StereoRig.load(DEFAULT_RIG)

    def disparity_of(body: Body, T: np.ndarray) -> DisparityImage:
        points, _ = trimesh.sample.sample_surface(trimesh.Trimesh(body.vertices, body.faces), 200_000, seed=1)
        X = points @ T[:3, :3].T + T[:3, 3]
        uv = np.round(projection(rig.P1, X)).astype(int)
        w, h = rig.size
        inside = (uv[:, 0] >= 0) & (uv[:, 0] < w) & (uv[:, 1] >= 0) & (uv[:, 1] < h)
        depth = np.full((h, w), np.inf)
        np.minimum.at(depth, (uv[inside, 1], uv[inside, 0]), X[inside, 2])
        disparity = np.where(np.isfinite(depth), rig.P1[0, 0] * rig.baseline_m / depth, np.nan)
        return DisparityImage(disparity.astype(np.float32), 0, 0)

    return disparity_of

