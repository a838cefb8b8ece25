"""Segmentation network: the tracker's interface, weights errors, the committed weights' size."""

import numpy as np
import pytest
import torch

from maris_vision.errors import MarisError
from maris_vision.perception import segnet


@pytest.fixture(autouse=True)
def one_thread():
    torch.set_num_threads(1)


def test_probability_shapes_and_range(random_weights):
    seg = segnet.ObjectSegmenter(random_weights)
    rgb = np.random.default_rng(0).integers(0, 256, (480, 640, 3), dtype=np.uint8)
    for roi, shape in [((100, 50, 300, 250), (200, 200)), ((600, 400, 700, 520), (80, 40)), (None, (480, 640)),
                       ((10, 10, 10, 30), (20, 0)), ((0, 0, 3, 700), (480, 3))]:  # fmt: skip
        p = seg.probability(rgb, roi)
        assert p.shape == shape and p.dtype == np.float32
        assert p.size == 0 or (0.0 <= p.min() and p.max() <= 1.0)
    both = seg.probabilities(rgb, (0, 0, 64, 48))
    assert both.shape == (2, 48, 64)
    np.testing.assert_array_equal(both[0], seg.probability(rgb, (0, 0, 64, 48)))


def test_opencv_network_matches_the_torch_module(random_weights):
    model, _ = segnet.load_model(random_weights)
    opencv, eager = segnet.ObjectSegmenter(random_weights), segnet.ObjectSegmenter.from_model(model)
    rgb = np.random.default_rng(1).integers(0, 256, (480, 640, 3), dtype=np.uint8)
    for roi in [(30, 40, 230, 140), None]:
        np.testing.assert_allclose(opencv.probability(rgb, roi), eager.probability(rgb, roi), atol=1e-4)


def test_normalise_is_per_channel_standardisation():
    """OpenCV's one-pass blob equals the formula written out, also for views (crops, flips) and a flat patch."""
    rgb = np.random.default_rng(2).integers(0, 256, (90, 130, 3), dtype=np.uint8)
    for image in (rgb, rgb[10:70, 20:110], rgb[:, ::-1], rgb[..., ::-1], np.full((32, 48, 3), 77, np.uint8)):
        x = image.reshape(-1, 3).astype(np.float64)
        expected = ((x - x.mean(axis=0)) / np.maximum(x.std(axis=0), 4.0)).reshape(image.shape).transpose(2, 0, 1)
        got = segnet.normalise(image)
        assert got.shape == (3, *image.shape[:2]) and got.dtype == np.float32
        np.testing.assert_allclose(got, expected, atol=1e-5)


def test_missing_onnx_is_a_clear_error(random_weights, monkeypatch):
    find_spec = segnet.importlib.util.find_spec
    monkeypatch.setattr(segnet.importlib.util, "find_spec", lambda name, *a: None if name == "onnx" else find_spec(name, *a))
    with pytest.raises(MarisError, match="onnx package is missing"):
        segnet.ObjectSegmenter(random_weights)


def test_weights_errors_name_the_file(tmp_path):
    missing = tmp_path / "none.pt"
    with pytest.raises(MarisError, match="none.pt"):
        segnet.ObjectSegmenter(missing)
    corrupt = tmp_path / "corrupt.pt"
    corrupt.write_bytes(b"not a torch file")
    with pytest.raises(MarisError, match="corrupt.pt"):
        segnet.ObjectSegmenter(corrupt)


def test_weights_are_small():
    assert segnet.DEFAULT_WEIGHTS.stat().st_size <= 5 * 2**20
