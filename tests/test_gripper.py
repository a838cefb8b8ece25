"""The 3-finger gripper grasps and holds: power grasps of 10-220 mm cylinders, tripod grasps of small objects.

Vehicle and arm are held still and gravity is off (the object is taken as neutrally buoyant), so
this checks the hand alone: finger geometry, joint ranges and force-limited servos. The servo targets
and where the object sits come from the grasp planner (maris_vision.sim.gripper); the hand is the
same for every object.
"""

import mujoco
import numpy as np
import pytest

from maris_vision.paths import UVMS_XML
from maris_vision.robot import read_custom_numerics
from maris_vision.sim.gripper import (
    CUBE_YAW,
    GraspPlan,
    power_grasp_targets,
    precision_grasp_targets,
)

TIMESTEP = 0.001
PALM_FACE_BELOW_VEHICLE_M = 1.5  # arm straight down: arm base 0.3 m + links 1.1 m + palm 0.1 m
VEHICLE_Z = 3.0
FRICTION = [1.0, 0.02, 0.001]


def _grasp_trial(plan: GraspPlan, add_object, force: float) -> tuple[dict[str, set[str]], float, int]:
    """Close the hand on an object under the palm, then push the object with `force` (N) along +-x, +-y, +-z.

    Returns the geoms touching the object after closing (finger geoms under their finger's letter, any
    other geom, such as the palm, under its own name), its worst
    displacement under the pushes (m) and the number of MuJoCo "bad QACC" (unstable) warnings.
    """
    spec = mujoco.MjSpec.from_file(str(UVMS_XML))
    spec.option.gravity = [0, 0, 0]
    spec.option.timestep = TIMESTEP
    # The arm hangs straight down, so the palm axis is world -z and the object sits on it.
    body = spec.worldbody.add_body(name="target", pos=[0.5, 0, VEHICLE_Z - PALM_FACE_BELOW_VEHICLE_M - plan.object_depth])
    body.add_freejoint()
    add_object(body)
    model = spec.compile()
    data = mujoco.MjData(model)
    data.qpos[2] = VEHICLE_Z
    for joint, angle in plan.open.items():
        data.qpos[model.jnt_qposadr[model.joint(joint).id]] = angle
        data.ctrl[model.actuator(f"{joint}_servo").id] = angle
    mujoco.mj_forward(model, data)
    held_q, held_v = data.qpos[:14].copy(), 13  # free joint + 7 arm joints

    def run(seconds: float) -> None:
        for _ in range(round(seconds / TIMESTEP)):
            mujoco.mj_step(model, data)
            data.qpos[:14], data.qvel[:held_v] = held_q, 0.0

    for joint, angle in plan.close.items():
        data.ctrl[model.actuator(f"{joint}_servo").id] = angle
    run(3.0)
    target = model.body("target").id
    touching: dict[str, set[str]] = {}
    for c in data.contact[: data.ncon]:
        for mine, other in ((c.geom1, c.geom2), (c.geom2, c.geom1)):
            name = model.geom(other).name
            if model.geom_bodyid[mine] == target:
                touching.setdefault(name[len("finger_")] if name.startswith("finger_") else name, set()).add(name)
    start, worst = data.xpos[target].copy(), 0.0
    for direction in np.vstack([np.eye(3), -np.eye(3)]):
        data.xfrc_applied[target, :3] = force * direction
        run(0.8)
        worst = max(worst, float(np.linalg.norm(data.xpos[target] - start)))
    return touching, worst, int(data.warning[mujoco.mjtWarning.mjWARN_BADQACC].number)


def _cylinder(diameter: float, length: float = 0.3, mass: float = 1.0):
    # Axis along world y: across finger a's closing plane, as a pipe lies under the hand.
    def add(body):
        body.add_geom(type=mujoco.mjtGeom.mjGEOM_CYLINDER, size=[diameter / 2, length / 2, 0],
                      quat=[0.7071068, 0.7071068, 0, 0], mass=mass, friction=FRICTION, condim=4)  # fmt: skip

    return add


@pytest.mark.parametrize("diameter", [0.01, 0.03, 0.05, 0.10, 0.16, 0.22])
def test_power_grasp_holds_a_cylinder(diameter):
    touching, worst, unstable = _grasp_trial(power_grasp_targets(diameter), _cylinder(diameter), force=30.0)
    assert unstable == 0, "Nan, Inf or huge value in QACC"
    assert {"a", "b", "c"} <= touching.keys(), f"touching: {sorted(touching)}"
    assert worst < 0.05, f"the cylinder moved {worst * 1000:.0f} mm under 30 N"


@pytest.mark.parametrize(("shape", "size", "mass"), [("sphere", 0.04, 0.1), ("sphere", 0.04, 0.2), ("cube", 0.03, 0.1), ("cube", 0.03, 0.2)])
def test_precision_grasp_holds_a_small_object_between_the_fingertips(shape, size, mass):
    def add(body):
        if shape == "sphere":
            body.add_geom(type=mujoco.mjtGeom.mjGEOM_SPHERE, size=[size / 2, 0, 0], mass=mass, friction=FRICTION, condim=4)
        else:  # turned as planned: an edge toward finger a
            quat = [np.cos(CUBE_YAW / 2), 0, 0, np.sin(CUBE_YAW / 2)]
            body.add_geom(type=mujoco.mjtGeom.mjGEOM_BOX, size=[size / 2] * 3, quat=quat, mass=mass, friction=FRICTION, condim=4)

    touching, worst, unstable = _grasp_trial(precision_grasp_targets(size, shape), add, force=5.0)
    assert unstable == 0, "Nan, Inf or huge value in QACC"
    assert touching.keys() == {"a", "b", "c"}, f"touching: {sorted(touching)} (tripod: fingertips only, not the palm)"
    for f, geoms in touching.items():
        assert geoms <= {f"finger_{f}_pad", f"finger_{f}_distal_geom"}, f"finger {f} touches with {sorted(geoms)}"
    assert worst < 0.02, f"the {shape} moved {worst * 1000:.0f} mm under 5 N"


def test_finger_torque_limits_cap_the_fingertip_force():
    model = mujoco.MjModel.from_xml_path(str(UVMS_XML))
    f_max = read_custom_numerics(UVMS_XML)["gripper/fingertip_force_max"][0]
    assert f_max == 150
    for f in "abc":
        distal = model.site(f"finger_{f}_tip").pos[2]
        proximal = model.body(f"finger_{f}_distal").pos[2]
        for joint, lever in ((f"finger_{f}_j1", proximal + distal), (f"finger_{f}_j2", distal)):
            servo = model.actuator(f"{joint}_servo")
            assert np.allclose(servo.forcerange, [-f_max * lever, f_max * lever]), joint
            assert np.allclose(model.jnt_actfrcrange[model.joint(joint).id], servo.forcerange), joint
            assert np.allclose(servo.ctrlrange, model.joint(joint).range), joint
