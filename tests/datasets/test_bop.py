"""BOP-stereo writer and reader on synthetic frames: round trip, BOP compatibility, resume, errors."""

import dataclasses
import json
import shutil
from pathlib import Path

import cv2
import numpy as np
import pytest
import trimesh

from maris_vision.datasets.bop import (
    BopStereoDataset,
    FrameAnnotation,
    SceneWriter,
    mask_bbox,
    scene_is_done,
    write_models,
    write_rig,
)
from maris_vision.errors import MarisError
from maris_vision.geometry import make_T, rotation_about_axis
from maris_vision.objects.model import load_object
from maris_vision.rig import StereoRig

H, W = 48, 64
IM_IDS = (0, 2, 10)  # not contiguous, and "10" sorts before "2" as a string
SIDES = ("left", "right")
WATER = {"name": "harbour", "beta_D": np.array([0.4, 0.1, 0.2]), "marine_snow_density": 20.0}
JOINTS = ["shoulder", "elbow", "wrist"]

# Instance 0 (the pipe): silhouette rows 10..29 x cols 20..39 (400 px), right half occluded
# (200 visible), no depth on rows 10..14 (100 px): valid 300, visib_fract 0.5.
# Instance 1 (the box): silhouette rows 35..39 x cols 50..59, fully occluded.
ALL_0 = np.zeros((H, W), bool)
ALL_0[10:30, 20:40] = True
VISIB_0 = ALL_0.copy()
VISIB_0[:, 30:] = False
ALL_1 = np.zeros((H, W), bool)
ALL_1[35:40, 50:60] = True
ARM = np.zeros((H, W), bool)
ARM[40:, :15] = True


def _pose(rng: np.random.Generator, distance_m: float) -> np.ndarray:
    """A random rigid transform about distance_m away."""
    R = rotation_about_axis(rng.normal(size=3), rng.uniform(-np.pi, np.pi))
    return make_T(R, rng.normal(size=3) * 0.2 + [0, 0, distance_m])


def _rig() -> StereoRig:
    K = np.array([[50.0, 0, W / 2], [0, 50.0, H / 2], [0, 0, 1]])
    return StereoRig.from_calibration((W, H), K, np.zeros(5), K, np.zeros(5), np.eye(3), [-0.12, 0, 0], np.eye(4))


def _frame(rng: np.random.Generator, im_id: int) -> dict:
    """Synthetic images and ground truth of one stereo frame."""
    frame = {"rgb": {}, "depth": {}, "annotations": {}}
    for side in SIDES:
        depth = rng.uniform(0.3, 6.0, size=(H, W)).astype(np.float32)
        depth[10:15, 20:40] = np.inf
        depth[0, :5] = 7.0  # beyond the 6553.5 mm of a uint16 depth PNG
        frame["rgb"][side] = rng.integers(0, 256, size=(H, W, 3), dtype=np.uint8)
        frame["depth"][side] = depth
        frame["annotations"][side] = FrameAnnotation(
            T_cam_world=_pose(rng, 5.0),
            K=_rig().K(side),
            obj_ids=[1, 2],
            T_cam_obj=[_pose(rng, 1.5), _pose(rng, 2.5)],
            mask_visib=[VISIB_0, np.zeros((H, W), bool)],
            mask_all=[ALL_0, ALL_1],
            mask_arm=ARM,
        )
    frame["robot"] = {
        "stamp_ns": 1_000_000 * im_id,
        "joint_names": JOINTS,
        "joint_angles": rng.uniform(-1, 1, 3),
        "T_world_vehicle_nav": _pose(rng, 1.0),
        "T_world_vehicle_true": _pose(rng, 1.0),
        "arm_occlusion": {"left": 0.25, "right": np.float64(0.5)},  # a caller's extra, kept as given
    }
    return frame


def _write_scene(root: Path, scene_id: int, frames: dict[int, dict], finish: bool = True) -> None:
    writer = SceneWriter(root, "test", scene_id, WATER, "dynamic")
    for im_id, frame in frames.items():
        writer.add_frame(im_id, frame["rgb"], frame["depth"], frame["annotations"], frame["robot"])
    if finish:
        writer.finish()


@pytest.fixture(scope="module")
def models(tmp_path_factory):
    box_path = tmp_path_factory.mktemp("mesh") / "box.stl"
    trimesh.creation.box((0.02, 0.03, 0.04)).export(box_path)
    return [load_object("pipe_orange"), load_object(box_path)]


@pytest.fixture(scope="module")
def written(tmp_path_factory, models):
    """A dataset of one finished scene of three frames, and the frames written to it."""
    root = tmp_path_factory.mktemp("bop")
    rng = np.random.default_rng(7)
    frames = {im_id: _frame(rng, im_id) for im_id in IM_IDS}
    write_rig(root, _rig())
    write_models(root, models)
    _write_scene(root, 1, frames)
    return root, frames


@pytest.fixture
def copy(written, tmp_path):
    """A private copy of the written dataset, to damage."""
    root, _ = written
    shutil.copytree(root, tmp_path / "bop")
    return tmp_path / "bop"


def test_round_trip(written):
    root, frames = written
    dataset = BopStereoDataset(root, "test")
    assert dataset.scenes() == [1]
    samples = list(dataset.frames(1))
    assert [s.im_id for s in samples] == list(IM_IDS)
    for sample in samples:
        frame = frames[sample.im_id]
        for side in SIDES:
            ann = frame["annotations"][side]
            assert np.array_equal(sample.rgb[side], frame["rgb"][side])
            np.testing.assert_allclose(sample.T_cam_world[side], ann.T_cam_world, atol=1e-9)
            np.testing.assert_array_equal(sample.K[side], ann.K)
            assert [g.obj_id for g in sample.gt[side]] == ann.obj_ids
            for got, want in zip(sample.gt[side], ann.T_cam_obj, strict=True):
                np.testing.assert_allclose(got.T_cam_obj, want, atol=1e-9)
            assert [g.visib_fract for g in sample.gt[side]] == [0.5, 0.0]
            _check_depth(sample.depth[side], frame["depth"][side])
            assert all(map(np.array_equal, sample.mask_visib[side], ann.mask_visib))
            assert all(map(np.array_equal, sample.mask_all[side], ann.mask_all))
            assert np.array_equal(sample.mask_arm[side], ARM)
        robot = frame["robot"]
        assert sample.robot["stamp_ns"] == robot["stamp_ns"] and sample.robot["joint_names"] == JOINTS
        np.testing.assert_array_equal(sample.robot["joint_angles"], robot["joint_angles"])
        np.testing.assert_array_equal(sample.robot["T_world_vehicle_true"], robot["T_world_vehicle_true"])
        assert sample.robot["arm_occlusion"] == {"left": 0.25, "right": 0.5}
    conditions = dataset.conditions(1)
    assert conditions.lighting == "dynamic" and conditions.water["beta_D"] == [0.4, 0.1, 0.2]
    assert dataset.rig().baseline_m == pytest.approx(0.12)


def _check_depth(got: np.ndarray, want: np.ndarray) -> None:
    """Depth within 0.05 mm (plus float32's 0.24 um at 6 m) where stored; inf where unseen or beyond the PNG range."""
    stored = np.isfinite(want) & (want < 6.5)
    assert got.dtype == np.float32 and np.all(np.isinf(got[~stored]))
    assert np.max(np.abs(got[stored].astype(float) - want[stored].astype(float))) <= 0.05e-3 + 5e-7


def test_gt_info_by_hand(written):
    root, _ = written
    info = json.loads((root / "test/000001/scene_gt_info_left.json").read_text())
    pipe, box = info["2"]
    # BOP's boxes: w = x_max - x_min, h = y_max - y_min.
    assert pipe == {
        "bbox_obj": [20, 10, 19, 19], "bbox_visib": [20, 10, 9, 19], "px_count_all": 400,
        "px_count_valid": 300, "px_count_visib": 200, "visib_fract": 0.5,
    }  # fmt: skip
    assert box["bbox_visib"] == [-1, -1, -1, -1] and box["visib_fract"] == 0.0 and box["px_count_all"] == 50
    assert mask_bbox(np.eye(4, dtype=bool)[::-1]) == [0, 0, 3, 3]


def test_json_keys_sorted_as_integers(written):
    root, _ = written
    text = (root / "test/000001/scene_gt_left.json").read_text()
    assert text.index('"0"') < text.index('"2"') < text.index('"10"')
    robot = json.loads((root / "test/000001/scene_robot.json").read_text())
    assert list(robot["images"]) == ["0", "2", "10"] and robot["lighting"] == "dynamic"
    assert json.loads((root / "test/000001/scene_done.json").read_text()) == {"frames": 3}


def test_models_in_millimetres(written, models):
    root, _ = written
    pipe, box = models
    info = json.loads((root / "models/models_info.json").read_text())
    assert set(info) == {"1", "2"}
    assert info["1"]["diameter"] == pytest.approx(pipe.diameter_m * 1000, abs=1e-9)
    assert info["1"]["size_z"] == pytest.approx(1000.0) and info["1"]["min_z"] == pytest.approx(-500.0)
    assert info["1"]["symmetries_continuous"] == [{"axis": [0.0, 0.0, 1.0], "offset": [0.0, 0.0, 0.0]}]
    assert len(info["1"]["symmetries_discrete"]) == 1 and len(info["1"]["symmetries_discrete"][0]) == 16
    assert info["2"]["diameter"] == pytest.approx(box.diameter_m * 1000) and "symmetries_discrete" in info["2"]
    mesh = trimesh.load(root / "models/obj_000002.ply", force="mesh")
    np.testing.assert_allclose(np.sort(mesh.vertices, axis=0), np.sort(box.vertices * 1000, axis=0), atol=1e-3)
    entries = BopStereoDataset(root, "test").models_info()
    assert entries[1].diameter_m == pytest.approx(pipe.diameter_m)
    np.testing.assert_allclose(entries[2].size_m, [0.02, 0.03, 0.04])


def test_discrete_symmetry_translation_in_mm(tmp_path, models):
    pipe = models[0]
    shifted = make_T(np.diag([1.0, -1.0, -1.0]), [0.0, 0.0, 0.25])
    model = dataclasses.replace(pipe, symmetries_discrete=[shifted])
    write_models(tmp_path, [model])
    sym = json.loads((tmp_path / "models/models_info.json").read_text())["1"]["symmetries_discrete"][0]
    assert sym[11] == pytest.approx(250.0)
    np.testing.assert_allclose(BopStereoDataset(tmp_path, "x").models_info()[1].symmetries_discrete[0], shifted)


def test_plain_bop_reader_without_suffix(copy, written):
    _, frames = written
    scene = copy / "test/000001"
    shutil.copy(scene / "scene_gt_left.json", scene / "scene_gt.json")
    shutil.copy(scene / "scene_camera_left.json", scene / "scene_camera.json")
    gt = {int(k): v for k, v in json.loads((scene / "scene_gt.json").read_text()).items()}
    cam = {int(k): v for k, v in json.loads((scene / "scene_camera.json").read_text()).items()}
    ann = frames[10]["annotations"]["left"]
    assert gt[10][0]["obj_id"] == 1
    np.testing.assert_allclose(gt[10][0]["cam_t_m2c"], ann.T_cam_obj[0][:3, 3] * 1000, atol=1e-9)
    R_m2c = np.reshape(gt[10][0]["cam_R_m2c"], (3, 3))
    np.testing.assert_allclose(R_m2c, ann.T_cam_obj[0][:3, :3], atol=1e-12)
    np.testing.assert_allclose(cam[10]["cam_t_w2c"], ann.T_cam_world[:3, 3] * 1000, atol=1e-9)
    # BOP: depth in mm = PNG value * depth_scale.
    depth_png = cv2.imread(str(scene / "depth_left/000010.png"), cv2.IMREAD_UNCHANGED)
    want_mm = frames[10]["depth"]["left"][30, 10] * 1000.0
    assert depth_png.dtype == np.uint16 and abs(depth_png[30, 10] * cam[10]["depth_scale"] - want_mm) <= 0.05 + 1e-4
    assert (scene / "mask_visib_left/000010_000001.png").is_file()


def test_unfinished_scene_is_skipped_and_rewritten(copy, written):
    _, frames = written
    _write_scene(copy, 2, {0: frames[0]}, finish=False)
    stale = copy / "test/000002/rgb_left/000099.png"
    stale.write_bytes(b"left over by a crash")
    dataset = BopStereoDataset(copy, "test")
    assert dataset.scenes() == [1] and not scene_is_done(copy, "test", 2)
    with pytest.raises(MarisError, match="unfinished"):
        next(dataset.frames(2))
    _write_scene(copy, 2, {0: frames[0], 2: frames[2]})
    assert not stale.exists() and dataset.scenes() == [1, 2] and scene_is_done(copy, "test", 2)
    assert [s.im_id for s in dataset.frames(2)] == [0, 2]
    with pytest.raises(MarisError, match="already finished"):
        SceneWriter(copy, "test", 2, WATER, "static")


@pytest.mark.parametrize("damage", ["garbage", "truncated"])
def test_corrupt_png_names_the_file(copy, damage):
    path = copy / "test/000001/rgb_right/000002.png"
    data = path.read_bytes()
    path.write_bytes(b"not a png at all" if damage == "garbage" else data[: len(data) // 2])
    frames = BopStereoDataset(copy, "test").frames(1)
    next(frames)
    with pytest.raises(MarisError, match="unreadable PNG") as exc:
        next(frames)
    assert exc.value.path == path


def test_corrupt_mask_raises_on_access(copy):
    path = copy / "test/000001/mask_visib_left/000000_000001.png"
    path.write_bytes(b"\x89PNG\r\n\x1a\n broken")
    sample = next(BopStereoDataset(copy, "test").frames(1))
    with pytest.raises(MarisError, match="unreadable PNG") as exc:
        _ = sample.mask_visib
    assert exc.value.path == path


def test_truncated_json_names_the_file(copy):
    path = copy / "test/000001/scene_gt_right.json"
    path.write_bytes(path.read_bytes()[:100])
    with pytest.raises(MarisError, match="JSON decode error") as exc:
        next(BopStereoDataset(copy, "test").frames(1))
    assert exc.value.path == path


def test_missing_file_and_image_id(copy):
    scene = copy / "test/000001"
    gt = json.loads((scene / "scene_gt_left.json").read_text())
    del gt["10"]
    (scene / "scene_gt_left.json").write_text(json.dumps(gt))
    with pytest.raises(MarisError, match="missing image id 10") as exc:
        list(BopStereoDataset(copy, "test").frames(1))
    assert exc.value.path == scene / "scene_gt_left.json"
    (scene / "scene_gt_info_right.json").unlink()
    with pytest.raises(MarisError, match="missing file") as exc:
        next(BopStereoDataset(copy, "test").frames(1))
    assert exc.value.path == scene / "scene_gt_info_right.json"


def test_wrong_json_content_names_the_file(copy):
    path = copy / "test/000001/scene_camera_left.json"
    cam = json.loads(path.read_text())
    cam["0"]["cam_K"] = cam["0"]["cam_K"][:4]
    path.write_text(json.dumps(cam))
    with pytest.raises(MarisError, match="unexpected JSON content.*cam_K") as exc:
        next(BopStereoDataset(copy, "test").frames(1))
    assert exc.value.path == path


def test_writer_rejects_bad_input(tmp_path, written):
    _, frames = written
    frame = frames[0]
    writer = SceneWriter(tmp_path, "test", 3, WATER, "static")
    with pytest.raises(ValueError, match="sides"):
        writer.add_frame(0, {"left": frame["rgb"]["left"]}, frame["depth"], frame["annotations"], frame["robot"])
    with pytest.raises(ValueError, match="stamp_ns"):
        writer.add_frame(0, frame["rgb"], frame["depth"], frame["annotations"], {})
    writer.add_frame(0, frame["rgb"], frame["depth"], frame["annotations"], frame["robot"])
    with pytest.raises(ValueError, match="already added"):
        writer.add_frame(0, frame["rgb"], frame["depth"], frame["annotations"], frame["robot"])
    with pytest.raises(ValueError, match="lighting"):
        SceneWriter(tmp_path, "test", 4, WATER, "flickering")
    bad_pose = FrameAnnotation(np.full((4, 4), np.nan), np.eye(3), [], [], [], [], ARM)
    with pytest.raises(ValueError, match="non-finite"):
        writer.add_frame(1, frame["rgb"], frame["depth"], {**frame["annotations"], "right": bad_pose}, frame["robot"])
    ragged = dataclasses.replace(frame["annotations"]["left"], obj_ids=[1])
    with pytest.raises(ValueError, match="one entry per instance"):
        writer.add_frame(1, frame["rgb"], frame["depth"], {**frame["annotations"], "left": ragged}, frame["robot"])
    small_depth = {**frame["depth"], "right": frame["depth"]["right"][:-1]}
    with pytest.raises(ValueError, match="depth and masks"):
        writer.add_frame(1, frame["rgb"], small_depth, frame["annotations"], frame["robot"])
    # A refused frame leaves nothing behind, even from the side that was fine.
    assert not (writer.dir / "rgb_left/000001.png").exists()
    writer.add_frame(1, frame["rgb"], frame["depth"], frame["annotations"], frame["robot"])
    writer.finish()
    assert [s.im_id for s in BopStereoDataset(tmp_path, "test").frames(3)] == [0, 1]
