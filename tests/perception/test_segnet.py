"""Segmentation network: the tracker's interface, weights errors, deterministic training, committed weights."""

import json

import numpy as np
import pytest
import torch

from maris_vision.datasets.bop import FrameAnnotation, SceneWriter, write_rig
from maris_vision.errors import MarisError
from maris_vision.geometry import make_T
from maris_vision.perception import segnet, training
from maris_vision.rig import StereoRig

H, W = 120, 160
SIDES = ("left", "right")
WATER = {"name": "coastal"}


@pytest.fixture(autouse=True)
def one_thread():
    torch.set_num_threads(1)


@pytest.fixture(scope="module")
def random_weights(tmp_path_factory):
    """A weights file of an untrained net (seeded)."""
    torch.manual_seed(0)
    path = tmp_path_factory.mktemp("weights") / "segnet.pt"
    segnet.save_weights(segnet.SegNet(), path, {})
    return path


def _rig() -> StereoRig:
    K = np.array([[120.0, 0, W / 2], [0, 120.0, H / 2], [0, 0, 1]])
    return StereoRig.from_calibration((W, H), K, np.zeros(5), K, np.zeros(5), np.eye(3), [-0.12, 0, 0], np.eye(4))


def _camera_image(rng: np.random.Generator) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """A greenish textured background with a coloured ellipse (the object) and a grey bar (the arm)."""
    yy, xx = np.mgrid[:H, :W]
    cx, cy, a, b = rng.uniform(50, 110), rng.uniform(40, 80), rng.uniform(15, 35), rng.uniform(8, 20)
    obj = ((xx - cx) / a) ** 2 + ((yy - cy) / b) ** 2 <= 1
    arm = (xx > 130) & (yy > 70)
    rgb = (rng.normal(0, 10, (H, W, 3)) + [40, 120, 110]).clip(0, 255)
    rgb[obj] = rng.uniform(60, 250, 3)
    rgb[arm] = 200
    return rgb.astype(np.uint8), obj & ~arm, arm


def _write_synthetic(root, scenes: int = 2, frames: int = 3) -> None:
    """A tiny BOP-stereo train split of synthetic frames (no rendering)."""
    rng = np.random.default_rng(3)
    write_rig(root, _rig())
    for scene_id in range(scenes):
        writer = SceneWriter(root, "train", scene_id, WATER, "static")
        for im_id in range(frames):
            rgb, ann = {}, {}
            for side in SIDES:
                rgb[side], visib, arm = _camera_image(rng)
                ann[side] = FrameAnnotation(np.eye(4), _rig().K(side), [1], [make_T(np.eye(3), [0, 0, 1.0])],
                                            [visib], [visib], arm)  # fmt: skip
            depth = {side: np.full((H, W), 1.0, np.float32) for side in SIDES}
            robot = {"stamp_ns": im_id, "joint_names": [], "joint_angles": [], "T_world_vehicle_nav": np.eye(4),
                     "T_world_vehicle_true": np.eye(4)}  # fmt: skip
            writer.add_frame(im_id, rgb, depth, ann, robot)
        writer.finish()


@pytest.fixture(scope="module")
def synthetic(tmp_path_factory):
    root = tmp_path_factory.mktemp("synthetic")
    _write_synthetic(root)
    return root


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


def test_training_is_deterministic(synthetic, tmp_path):
    runs = []
    for name in ("a", "b"):
        out = tmp_path / name / "net.pt"
        record = training.train(synthetic, out, epochs=1, steps_per_epoch=1, progress=False, seed=5)
        runs.append(torch.load(out, weights_only=True)["state"])
        assert (tmp_path / name / "net_training.png").is_file()
        log = json.loads((tmp_path / name / "net_training.json").read_text())
        assert log["settings"]["seed"] == 5 and len(log["history"]) == 1 == len(record["history"])
    assert runs[0].keys() == runs[1].keys()
    assert all(torch.equal(runs[0][k], runs[1][k]) for k in runs[0])


def test_training_input_errors(tmp_path, synthetic):
    with pytest.raises(MarisError, match="not found"):
        training.train(tmp_path / "nothing", tmp_path / "w.pt", progress=False)
    with pytest.raises(MarisError, match="no 'test' split"):
        training.evaluate_iou(synthetic, "test", weights=None)


def test_evaluate_iou_runs(synthetic, random_weights):
    result = training.evaluate_iou(synthetic, "train", weights=random_weights, stride=1)
    assert result["count"]["all"] == 12
    assert 0.0 <= result["roi_iou"]["all"] <= 1.0 and 0.0 <= result["full_iou"]["coastal"] <= 1.0


def test_committed_weights_segment_a_smoke_frame(smoke):
    """The committed net on a rendered frame of an object it was not trained on: IoU far above chance."""
    result = training.evaluate_iou(smoke, "test", stride=1)
    assert result["roi_iou"]["all"] > 0.7
    assert result["full_iou"]["all"] > 0.4
