"""The scene the rendering and arm-mask sections measure on: the default world, arm and fingers in their default posture."""

from __future__ import annotations

import mujoco

from maris_vision.render.scene import DEFAULT_ARM_POSTURE, DEFAULT_FINGERS, build_default_world
from maris_vision.render.world import World, make_data, set_joint_angles


def default_scene() -> tuple[World, mujoco.MjData]:
    """The default world and its simulation state with the arm and fingers posed."""
    world = build_default_world()
    data = make_data(world)
    set_joint_angles(world.model, data, DEFAULT_ARM_POSTURE | DEFAULT_FINGERS)
    return world, data
