"""Lens distortion of pinhole renders: the inverse of cv2.projectPoints with the same K and D."""

from __future__ import annotations

import cv2
import numpy as np
import pytest

from maris_vision.geometry import intrinsics_from_fovy, project_points
from maris_vision.render.lens import DistortionMaps

W, H = 320, 240
K = intrinsics_from_fovy(46.8, W, H)
# Strong barrel distortion with tangential terms, as a wide underwater housing would show.
D = np.array([-0.28, 0.11, 0.0015, -0.001, -0.02])


@pytest.fixture(scope="module")
def maps() -> DistortionMaps:
    return DistortionMaps.from_camera(K, D, W, H)


def _dot(center: np.ndarray, sigma: float = 2.0) -> np.ndarray:
    """A small bright Gaussian dot in a float image (wide enough that cv2.remap's 1/32-px
    interpolation grid, not the maps, sets the resampled centroid's error: ~0.02 px)."""
    yy, xx = np.mgrid[0:H, 0:W]
    return np.exp(-((xx - center[0]) ** 2 + (yy - center[1]) ** 2) / (2 * sigma**2)).astype(np.float32)


def _centroid(img: np.ndarray, around: np.ndarray, half: int = 9) -> np.ndarray:
    u, v = np.rint(around).astype(int)
    win = img[v - half : v + half + 1, u - half : u + half + 1].astype(float)
    yy, xx = np.mgrid[v - half : v + half + 1, u - half : u + half + 1]
    return np.array([(win * xx).sum(), (win * yy).sum()]) / win.sum()


def test_zero_distortion_is_the_identity():
    identity = DistortionMaps.from_camera(K, np.zeros(5), W, H)
    rng = np.random.default_rng(0)
    rgb = rng.integers(0, 256, (H, W, 3), dtype=np.uint8)
    labels = rng.integers(-1, 50, (H, W), dtype=np.int32)
    depth = rng.uniform(0.5, 5.0, (H, W)).astype(np.float32)
    assert np.array_equal(identity.apply(rgb, "linear"), rgb)
    assert np.array_equal(identity.apply(labels, "nearest"), labels)
    assert np.array_equal(identity.apply(depth, "nearest"), depth)


def test_maps_invert_projectPoints(maps: DistortionMaps):
    """Each distorted pixel's source ray projects, with distortion, back onto that pixel."""
    rays = np.column_stack(
        [(maps.map_x.ravel() - K[0, 2]) / K[0, 0], (maps.map_y.ravel() - K[1, 2]) / K[1, 1], np.ones(W * H)]
    )
    projected, _ = cv2.projectPoints(rays, np.zeros(3), np.zeros(3), K, D)
    u, v = np.meshgrid(np.arange(W), np.arange(H))
    assert np.abs(projected.reshape(-1, 2) - np.column_stack([u.ravel(), v.ravel()])).max() < 1e-3


@pytest.mark.parametrize(
    "point", [[0.0, 0.0, 2.0], [0.3, -0.2, 1.5], [-0.6, 0.4, 1.8], [0.55, 0.35, 1.2], [-0.7, -0.5, 1.6]]
)
def test_feature_lands_where_projectPoints_puts_it(maps: DistortionMaps, point):
    P = np.array([point])
    pinhole_px = project_points(K, P)[0]
    expected, _ = cv2.projectPoints(P, np.zeros(3), np.zeros(3), K, D)
    distorted = maps.apply(_dot(pinhole_px), "linear")
    assert np.linalg.norm(_centroid(distorted, expected.ravel()) - expected.ravel()) < 0.05


def test_nearest_keeps_labels_and_depth_values(maps: DistortionMaps):
    rng = np.random.default_rng(1)
    labels = rng.integers(0, 7, (H // 8, W // 8), dtype=np.int32).repeat(8, 0).repeat(8, 1)
    depth = rng.uniform(0.5, 5.0, (H // 8, W // 8)).astype(np.float32).repeat(8, 0).repeat(8, 1)
    out_labels = maps.apply(labels, "nearest")
    out_depth = maps.apply(depth, "nearest")
    assert out_labels.dtype == np.int32 and set(np.unique(out_labels)) <= set(np.unique(labels))
    seen = np.isfinite(out_depth)
    assert set(np.unique(out_depth[seen])) <= set(np.unique(depth))
    # Barrel distortion: the corners see beyond the pinhole image, i.e. no surface.
    assert np.isinf(out_depth[0, 0]) and out_labels[0, 0] == 0 and seen[H // 2, W // 2]


def test_bad_interpolation_is_refused(maps: DistortionMaps):
    with pytest.raises(ValueError, match="interpolation"):
        maps.apply(np.zeros((H, W), np.float32), "cubic")
