"""The default scene, single-view rendering to files, and the water-class contact sheet.

The default scene is the MARIS pool trial: the orange pipe on the pool floor ahead of the vehicle,
the arm reaching towards it through the cameras' view.
"""

from __future__ import annotations

import json
import logging
from pathlib import Path

import cv2
import numpy as np

from maris_vision.render.placement import ObjectPlacement
from maris_vision.render.stereo import StereoFrame, StereoRenderer
from maris_vision.render.water import WATER_CLASSES, load_water_class
from maris_vision.render.world import World, build_world, make_data, set_joint_angles
from maris_vision.rig import SIDES

log = logging.getLogger(__name__)

# Arm reaching forward-down into the view, gripper open (radians).
DEFAULT_ARM_POSTURE = {"j1": 0.0, "j2": 0.55, "j3": 0.0, "j4": 0.85, "j5": 0.0, "j6": 0.35, "j7": 0.0}
DEFAULT_FINGERS = {f"finger_{f}_j1": 0.15 for f in "abc"} | {f"finger_{f}_j2": 0.35 for f in "abc"}
# The default target lies across the view, 1.75 m ahead of the vehicle origin: (x, y, yaw) in the
# vehicle's heading frame (placement.ObjectPlacement.ahead).
DEFAULT_TARGET_XY_YAW = (1.75, 0.05, np.deg2rad(70.0))


def default_placements(objects: list[str]) -> list[ObjectPlacement | str]:
    """The first object lies in the middle of the view, resting on the floor; any others are seeded."""
    if not objects:
        return []
    return [ObjectPlacement(objects[0], ahead=DEFAULT_TARGET_XY_YAW), *objects[1:]]


def build_default_world(world: str = "pool", objects: list[str] | None = None, seed: int = 0) -> World:
    """The default scene's world: the target in view and the arm posed in front of the cameras."""
    return build_world(world, objects=default_placements(objects or ["pipe_orange"]), seed=seed)


def render_default(world: World, water: str | None, seed: int, lighting: str = "static") -> StereoFrame:
    """One stereo frame of `world` with the default arm posture in a water class sampled with `seed`."""
    params = None if water is None else load_water_class(water).sample(np.random.default_rng(seed))
    data = make_data(world)
    set_joint_angles(world.model, data, DEFAULT_ARM_POSTURE | DEFAULT_FINGERS)
    renderer = StereoRenderer(world, params, seed=seed, lighting=lighting)
    try:
        return renderer.render(data, frame_index=0)
    finally:
        renderer.close()


def write_frame(frame: StereoFrame, out: Path) -> list[Path]:
    """Write raw RGB PNGs, 16-bit depth (mm), 16-bit labels and the robot state of a frame; returns the paths."""
    out.mkdir(parents=True, exist_ok=True)
    written = []
    for side in SIDES:
        cam = frame.camera(side)
        depth_mm = np.where(np.isfinite(cam.depth), np.round(cam.depth * 1000.0), 0).clip(0, 65535).astype(np.uint16)
        for name, image in (
            (f"rgb_{side}.png", cv2.cvtColor(cam.rgb, cv2.COLOR_RGB2BGR)),
            (f"depth_{side}.png", depth_mm),
            (f"labels_{side}.png", cam.labels.astype(np.uint16)),
        ):
            cv2.imwrite(str(out / name), image)
            written.append(out / name)
    state = {
        "T_world_vehicle": frame.robot.T_world_vehicle.tolist(),
        "joint_names": list(frame.robot.joint_names),
        "joint_angles": frame.robot.joint_angles.tolist(),
        "stamp_ns": frame.robot.stamp_ns,
        "depth_scale_mm": 1.0,
        "labels": "0 static world, k object k, 1000+i robot body i (0 vehicle hull, then arm and gripper)",
    }
    (out / "robot_state.json").write_text(json.dumps(state, indent=2))
    written.append(out / "robot_state.json")
    return written


def render_view(out: Path, world: str, water: str, objects: list[str], seed: int, lighting: str = "static") -> list[Path]:
    """`maris render`: one stereo view of a world in a water class, written to `out`."""
    load_water_class(water)  # fail on a bad water class before the world is built
    frame = render_default(build_default_world(world, objects, seed), water, seed, lighting)
    return write_frame(frame, out)


def _labelled(image: np.ndarray, text: str) -> np.ndarray:
    image = cv2.cvtColor(image, cv2.COLOR_RGB2BGR)
    cv2.rectangle(image, (0, 0), (image.shape[1], 34), (0, 0, 0), thickness=-1)
    cv2.putText(image, text, (10, 24), cv2.FONT_HERSHEY_SIMPLEX, 0.7, (255, 255, 255), 2, cv2.LINE_AA)
    return image


def contact_sheet(frames: dict[str, StereoFrame]) -> np.ndarray:
    """A BGR picture: one column per water class, rows left raw, right raw, left depth and labels."""
    columns = []
    for name, frame in frames.items():
        depth = frame.left.depth
        finite = np.isfinite(depth)
        scaled = np.zeros(depth.shape, np.uint8)
        scaled[finite] = np.clip(255 * (depth[finite] - 0.3) / 3.0, 0, 255).astype(np.uint8)
        depth_rgb = cv2.cvtColor(cv2.applyColorMap(255 - scaled, cv2.COLORMAP_VIRIDIS), cv2.COLOR_BGR2RGB)
        labels = frame.left.labels
        label_rgb = np.zeros((*labels.shape, 3), np.uint8)
        label_rgb[labels > 0] = (255, 140, 0)
        label_rgb[labels >= 1000] = (90, 90, 255)
        label_rgb[labels > 1000] = (200, 200, 200)
        gt = np.hstack([depth_rgb[::2, ::2], label_rgb[::2, ::2]])
        columns.append(
            np.vstack(
                [
                    _labelled(frame.left.rgb, f"{name} - left"),
                    _labelled(frame.right.rgb, f"{name} - right"),
                    _labelled(gt, "depth | segmentation (object, arm)"),
                ]
            )
        )
    return np.hstack(columns)


def write_contact_sheet(out: Path, world: str = "pool", objects: list[str] | None = None, seed: int = 0, lighting: str = "static") -> Path:
    """`maris render --contact-sheet`: the default scene in every water class, one PNG."""
    built = build_default_world(world, objects, seed)
    frames = {water: render_default(built, water, seed, lighting) for water in WATER_CLASSES}
    out.parent.mkdir(parents=True, exist_ok=True)
    cv2.imwrite(str(out), contact_sheet(frames))
    return out
