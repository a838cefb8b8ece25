"""Training of the segmentation network: deterministic, clear errors, the IoU evaluation, the committed weights."""

import json

import numpy as np
import pytest
import torch

from maris_vision.datasets.bop import FrameAnnotation, SceneWriter, write_rig
from maris_vision.errors import MarisError
from maris_vision.geometry import make_T
from maris_vision.rig import StereoRig
from maris_vision.training.train import train
from maris_vision.training.validation import evaluate_iou

H, W = 120, 160
SIDES = ("left", "right")
WATER = {"name": "coastal"}


@pytest.fixture(autouse=True)
def one_thread():
    torch.set_num_threads(1)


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


def test_training_is_deterministic(synthetic, tmp_path):
    runs = []
    for name in ("a", "b"):
        out = tmp_path / name / "net.pt"
        record = train(synthetic, out, epochs=1, steps_per_epoch=1, progress=False, seed=5)
        runs.append(torch.load(out, weights_only=True)["state"])
        assert (tmp_path / name / "net_training.png").is_file()
        log = json.loads((tmp_path / name / "net_training.json").read_text())
        assert log["settings"]["seed"] == 5 and len(log["history"]) == 1 == len(record["history"])
    assert runs[0].keys() == runs[1].keys()
    assert all(torch.equal(runs[0][k], runs[1][k]) for k in runs[0])


def test_a_network_trained_on_preprocessed_input_reads_its_input_the_same_way(synthetic, tmp_path, monkeypatch):
    """`--preprocess` is recorded with the weights, and the segmenter loading them runs the same chain before the network."""
    from maris_vision.perception import segnet
    from maris_vision.perception.preprocess import Preprocessor

    out = tmp_path / "net.pt"
    train(synthetic, out, epochs=1, steps_per_epoch=1, progress=False, preprocess=True)
    assert segnet.load_model(out)[1]["settings"]["preprocess"] is True
    segmenter = segnet.ObjectSegmenter(out)
    assert isinstance(segmenter.preprocessor, Preprocessor)
    calls = []
    monkeypatch.setattr(Preprocessor, "__call__", lambda self, image: calls.append(image.shape) or image)
    segmenter.probability(np.full((H, W, 3), 90, np.uint8), (10, 10, 90, 70))
    assert calls == [(segnet.ROI_INPUT, segnet.ROI_INPUT, 3)]  # once, at the network's input size
    plain = tmp_path / "plain.pt"
    train(synthetic, plain, epochs=1, steps_per_epoch=1, progress=False)
    assert segnet.ObjectSegmenter(plain).preprocessor is None


def test_training_input_errors(tmp_path, synthetic):
    with pytest.raises(MarisError, match="not found"):
        train(tmp_path / "nothing", tmp_path / "w.pt", progress=False)
    with pytest.raises(MarisError, match="no 'test' split"):
        evaluate_iou(synthetic, "test", weights=None)


def test_evaluate_iou_runs(synthetic, random_weights):
    result = evaluate_iou(synthetic, "train", weights=random_weights, stride=1)
    assert result["count"]["all"] == 12
    assert 0.0 <= result["roi_iou"]["all"] <= 1.0 and 0.0 <= result["full_iou"]["coastal"] <= 1.0


def test_committed_weights_segment_a_smoke_frame(smoke):
    """The committed net on a rendered frame of an object it was not trained on: IoU far above chance."""
    result = evaluate_iou(smoke, "test", stride=1)
    assert result["roi_iou"]["all"] > 0.7
    assert result["full_iou"]["all"] > 0.4
