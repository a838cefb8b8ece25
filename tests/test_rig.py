"""The rig files: consistent with the MuJoCo cameras, round-trip exactly, and fail clearly when malformed."""

import dataclasses

import numpy as np
import pytest
import yaml

from maris_vision.calib.charuco import BoardSpec, detect
from maris_vision.calib.underwater import board_world, place_board
from maris_vision.errors import MarisError
from maris_vision.geometry import (
    invert_T,
    make_T,
    project_points,
    rotation_about_axis,
    transform_points,
)
from maris_vision.paths import CALIB_DIR, DEFAULT_RIG
from maris_vision.render.camera import CameraRenderer
from maris_vision.rig import StereoRig, rig_from_model


def test_committed_rig_is_the_model_truth():
    committed, truth = StereoRig.load(DEFAULT_RIG), rig_from_model()
    for field in dataclasses.fields(StereoRig):
        np.testing.assert_allclose(getattr(committed, field.name), getattr(truth, field.name), atol=1e-9, err_msg=field.name)
    assert abs(committed.baseline_m - 0.12) < 1e-12
    hfov = 2 * np.degrees(np.arctan(committed.image_width / 2 / committed.K1[0, 0]))
    assert abs(hfov - 60.0) < 0.1
    for side in ("left", "right"):
        info = yaml.safe_load((CALIB_DIR / f"maris_{side}.yaml").read_text())
        _assert_same_camera_info(info, yaml.safe_load(yaml.safe_dump(truth.camera_info(side))))
        assert info["distortion_model"] == "plumb_bob"


def _assert_same_camera_info(committed: dict, truth: dict) -> None:
    """Same fields and text; matrices equal to 1e-9 (OpenCV's rectification differs in the last digit between releases)."""
    assert committed.keys() == truth.keys()
    for key, value in committed.items():
        if isinstance(value, dict) and "data" in value:
            assert (value["rows"], value["cols"]) == (truth[key]["rows"], truth[key]["cols"]), key
            np.testing.assert_allclose(value["data"], truth[key]["data"], rtol=0, atol=1e-9, err_msg=key)
        else:
            assert value == truth[key], key


def test_save_load_round_trip(tmp_path):
    rig = rig_from_model()
    rig.save(tmp_path / "rig.yaml")
    again = StereoRig.load(tmp_path / "rig.yaml")
    for field in dataclasses.fields(StereoRig):
        np.testing.assert_array_equal(getattr(again, field.name), getattr(rig, field.name))


@pytest.mark.parametrize(
    "edit, problem",
    [
        (lambda text: text.replace("K1:", "K9:"), "missing matrix field 'K1'"),
        (lambda text: text.replace("image_width: 640", "image_width: -3"), "image_width"),
        (lambda text: text.replace("rows: 5", "rows: 4", 1), "D1"),
        (lambda text: "this is : not : [ a rig", "readable"),
    ],
)
def test_malformed_rig_file_names_file_and_problem(tmp_path, edit, problem):
    path = tmp_path / "bad_rig.yaml"
    path.write_text(edit(DEFAULT_RIG.read_text()))
    with pytest.raises(MarisError) as err:
        StereoRig.load(path)
    assert "bad_rig.yaml" in str(err.value) and problem in str(err.value)


def test_missing_rig_file(tmp_path):
    with pytest.raises(MarisError, match="not found"):
        StereoRig.load(tmp_path / "none.yaml")


def test_rig_projects_like_the_mujoco_cameras():
    """Board corners rendered by MuJoCo land where the rig file's K and extrinsics project them."""
    board = BoardSpec()
    world, data, mocap = board_world(board)
    model = world.model
    rig = StereoRig.load(DEFAULT_RIG)
    T_world_vehicle = make_T(data.xmat[1].reshape(3, 3), data.xpos[1])
    T_world_left = T_world_vehicle @ rig.T_vehicle_cam_left
    # Board 1.1 m in front of the left camera, tilted, seen by both cameras.
    R = rotation_about_axis([1, 0, 0], 0.35) @ rotation_about_axis([0, 1, 0], -0.25)
    T_cam_board = make_T(R, [-0.35, -0.2, 1.1])
    T_world_board = T_world_left @ T_cam_board
    place_board(world, data, mocap, T_world_board)
    renderer = CameraRenderer(model, rig.image_width, rig.image_height)
    try:
        for side, T_vehicle_cam, K in (
            ("left", rig.T_vehicle_cam_left, rig.K1),
            ("right", rig.T_vehicle_cam_right, rig.K2),
        ):
            clean = renderer.render(data, renderer.camera_id(f"cam_{side}"))
            found = detect(board, clean.rgb)
            assert found is not None and len(found.ids) >= 30, side
            corners_board = board.board().getChessboardCorners()[found.ids]
            T_cam_world = invert_T(T_world_vehicle @ T_vehicle_cam)
            expected = project_points(K, transform_points(T_cam_world @ T_world_board, corners_board))
            rms = np.sqrt(np.mean(np.sum((found.image_points - expected) ** 2, axis=1)))
            assert rms < 0.15, f"{side}: rms {rms:.3f} px"
    finally:
        renderer.close()
