"""The 3-finger gripper power-grasps cylinders: all three fingers close on it and hold it against 30 N.

Vehicle and arm are held still and gravity is off (the object is taken as neutrally buoyant), so
this checks the hand alone: finger geometry, joint ranges and force-limited servos.
"""

import mujoco
import numpy as np
import pytest

from maris_vision.paths import UVMS_XML

TIMESTEP = 0.001
PALM_FACE_BELOW_VEHICLE_M = 1.5  # arm straight down: arm base 0.3 m + links 1.1 m + palm 0.1 m
VEHICLE_Z = 3.0


def _grasp_trial(diameter: float, length: float = 0.3) -> tuple[set[str], float]:
    """Close the hand on a cylinder under the palm; (fingers touching it, worst displacement under 30 N)."""
    spec = mujoco.MjSpec.from_file(str(UVMS_XML))
    spec.option.gravity = [0, 0, 0]
    spec.option.timestep = TIMESTEP
    radius = diameter / 2
    body = spec.worldbody.add_body(name="target", pos=[0.5, 0, VEHICLE_Z - PALM_FACE_BELOW_VEHICLE_M - radius - 0.02])
    body.add_freejoint()
    # Cylinder axis along world y: across finger a's closing plane, as a pipe lies under the hand.
    body.add_geom(type=mujoco.mjtGeom.mjGEOM_CYLINDER, size=[radius, length / 2, 0], quat=[0.7071068, 0.7071068, 0, 0],
                  mass=1.0, friction=[1.0, 0.02, 0.001], condim=4)  # fmt: skip
    model = spec.compile()
    data = mujoco.MjData(model)
    data.qpos[2] = VEHICLE_Z
    for f in "abc":
        data.qpos[model.jnt_qposadr[model.joint(f"finger_{f}_j1").id]] = -1.0
        data.ctrl[model.actuator(f"finger_{f}_j1_servo").id] = -1.0
    mujoco.mj_forward(model, data)
    held_q, held_v = data.qpos[:14].copy(), 13  # free joint + 7 arm joints

    def run(seconds: float) -> None:
        for _ in range(int(seconds / TIMESTEP)):
            mujoco.mj_step(model, data)
            data.qpos[:14], data.qvel[:held_v] = held_q, 0.0

    for f in "abc":
        data.ctrl[model.actuator(f"finger_{f}_j1_servo").id] = 1.6
        data.ctrl[model.actuator(f"finger_{f}_j2_servo").id] = 1.8
    run(3.0)
    target = model.body("target").id
    touching = {
        model.body(model.geom_bodyid[other]).name[len("finger_")]
        for c in data.contact[: data.ncon]
        for mine, other in ((c.geom1, c.geom2), (c.geom2, c.geom1))
        if model.geom_bodyid[mine] == target and model.body(model.geom_bodyid[other]).name.startswith("finger_")
    }
    start, worst = data.xpos[target].copy(), 0.0
    for direction in np.vstack([np.eye(3), -np.eye(3)]):
        data.xfrc_applied[target, :3] = 30.0 * direction
        run(0.8)
        worst = max(worst, float(np.linalg.norm(data.xpos[target] - start)))
    return touching, worst


@pytest.mark.parametrize("diameter", [0.05, 0.10, 0.16])
def test_power_grasp_holds_a_cylinder(diameter):
    touching, worst = _grasp_trial(diameter)
    assert touching == {"a", "b", "c"}
    assert worst < 0.05, f"the cylinder moved {worst * 1000:.0f} mm under 30 N"
