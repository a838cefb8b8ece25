"""The kinematic arm mask covers the renderer's arm pixels (recall >= 0.98) without swallowing the view."""

import cv2
import numpy as np
import pytest

from maris_vision.perception.arm_mask import ArmMasker
from maris_vision.render.scene import DEFAULT_ARM_POSTURE, DEFAULT_FINGERS, build_default_world
from maris_vision.render.stereo import StereoRenderer, arm_mask
from maris_vision.render.world import make_data, set_joint_angles
from maris_vision.rig import SIDES

POSTURES = [
    DEFAULT_ARM_POSTURE | DEFAULT_FINGERS,
    {"j1": 0.35, "j2": 0.7, "j3": 0.4, "j4": 0.6, "j5": -0.5, "j6": 0.6, "j7": 1.0},
    {"j1": -0.3, "j2": 0.45, "j3": -0.2, "j4": 1.1, "j5": 0.3, "j6": -0.2, "j7": -0.7, "finger_a_j1": 0.8, "finger_b_j1": 0.8},
]


@pytest.fixture(scope="module")
def scene():
    world = build_default_world()
    renderer = StereoRenderer(world, None, seed=0)
    yield world, make_data(world), renderer
    renderer.close()


def _rectify(rig, side, image):
    mx, my = rig.rectification_maps(side)
    return cv2.remap(image.astype(np.uint8), mx, my, cv2.INTER_NEAREST).astype(bool)


@pytest.mark.parametrize("posture", range(len(POSTURES)))
def test_mask_recalls_the_rendered_arm(scene, posture):
    world, data, renderer = scene
    set_joint_angles(world.model, data, POSTURES[posture])
    frame = renderer.render(data)
    masker = ArmMasker(renderer.rig, renderer.robot)
    masks = masker.masks(frame.robot.joint_names, frame.robot.joint_angles)
    for side in SIDES:
        truth = _rectify(renderer.rig, side, arm_mask(frame.camera(side).labels))
        assert truth.sum() > 2000, "the arm is in view"
        recall = (masks[side] & truth).sum() / truth.sum()
        assert recall >= 0.98, f"{side}: recall {recall:.3f}"
        # The margin must not turn the mask into the whole image.
        assert masks[side].sum() < 2.0 * truth.sum() + 8000, f"{side}: mask {masks[side].sum()} vs arm {truth.sum()}"


def test_nan_joint_angles_are_rejected(scene):
    _, _, renderer = scene
    masker = ArmMasker(renderer.rig, renderer.robot)
    with pytest.raises(ValueError, match="finite"):
        masker.masks(("j1",), np.array([np.nan]))
