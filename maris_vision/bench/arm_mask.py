"""`make bench` section `arm_mask`: the kinematic arm mask's recall and its time per stereo pair.

The default scene is rendered once; the mask `ArmMasker` computes from the joint angles (forward
kinematics, margins 10 mm and 3 px) is compared with the renderer's arm labels, rectified as the
tracker sees them, per camera, and timed over repeated calls.
"""

from __future__ import annotations

import time

import cv2
import numpy as np

from maris_vision.bench.report import command, machine_line
from maris_vision.bench.scene import default_scene
from maris_vision.render.stereo import StereoRenderer, arm_mask
from maris_vision.rig import SIDES


def arm_mask_section(repeats: int = 300) -> str:
    """The kinematic arm mask: recall against the renderer's arm pixels and time per stereo pair."""
    from maris_vision.perception.arm_mask import ArmMasker  # perception loads only for this section

    world, data = default_scene()
    with StereoRenderer(world, None, seed=0) as renderer:
        frame = renderer.render(data)
        masker = ArmMasker(renderer.rig, renderer.robot)
        masks = masker.masks(frame.robot.joint_names, frame.robot.joint_angles)
        start = time.perf_counter()
        for _ in range(repeats):
            masker.masks(frame.robot.joint_names, frame.robot.joint_angles)
        ms = 1000 * (time.perf_counter() - start) / repeats
        rig, rows = renderer.rig, []
        for side in SIDES:
            mx, my = rig.rectification_maps(side)
            truth = cv2.remap(arm_mask(frame.camera(side).labels).astype(np.uint8), mx, my, cv2.INTER_NEAREST).astype(bool)
            recall = (masks[side] & truth).sum() / truth.sum()
            rows.append(f"| {side} | {recall:.3f} | {masks[side].sum() / truth.sum():.2f} |")
    return "\n".join(
        [
            "## Arm and hand mask from kinematics (issue 4)",
            "",
            f"{command('or `maris bench --only arm_mask`')}.  ",
            machine_line(),
            "",
            f"Default scene, margins 10 mm and 3 px; truth: the renderer's arm labels, rectified. Time per stereo pair "
            f"(both masks, FK included), mean of {repeats}: **{ms:.2f} ms** (target <= 3 ms).",
            "",
            "| camera | recall (target >= 0.98) | mask area / arm area |",
            "| --- | ---: | ---: |",
            *rows,
        ]
    )
