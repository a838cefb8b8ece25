"""Thruster allocation: the allocated thrusts produce the requested wrench in MuJoCo's own dynamics."""

import mujoco
import numpy as np
import pytest

from maris_vision.paths import UVMS_XML
from maris_vision.sim.thrusters import ThrusterAllocation


@pytest.fixture(scope="module")
def model():
    return mujoco.MjModel.from_xml_path(str(UVMS_XML))


def test_layout_controls_every_wrench_direction(model):
    alloc = ThrusterAllocation.from_model(model)
    assert len(alloc.actuator_ids) >= 6
    assert np.linalg.matrix_rank(alloc.B) == 6


def test_allocated_thrusts_give_the_wrench_mujoco_applies(model):
    alloc = ThrusterAllocation.from_model(model)
    data = mujoco.MjData(model)
    rng = np.random.default_rng(0)
    quat = rng.normal(size=4)
    data.qpos[3:7] = quat / np.linalg.norm(quat)
    wrench = np.array([120.0, -60.0, 80.0, 15.0, -20.0, 30.0])
    thrusts = alloc.allocate(wrench)
    assert np.all(np.abs(thrusts) <= alloc.max_thrust_n + 1e-9)
    np.testing.assert_allclose(alloc.wrench(thrusts), wrench, atol=1e-9)
    alloc.set_controls(data, thrusts)
    mujoco.mj_forward(model, data)
    # MuJoCo's free joint: generalised force = (world-frame force, body-frame torque about the origin).
    R_world_vehicle = data.xmat[1].reshape(3, 3)
    np.testing.assert_allclose(data.qfrc_actuator[:3], R_world_vehicle @ wrench[:3], atol=1e-8)
    np.testing.assert_allclose(data.qfrc_actuator[3:6], wrench[3:], atol=1e-8)


def test_saturation_keeps_the_wrench_direction(model):
    alloc = ThrusterAllocation.from_model(model)
    wrench = np.array([5000.0, 0, 0, 0, 0, 400.0])
    thrusts = alloc.allocate(wrench)
    assert np.isclose(np.max(np.abs(thrusts) / alloc.max_thrust_n), 1.0)
    achieved = alloc.wrench(thrusts)
    cos = achieved @ wrench / np.linalg.norm(achieved) / np.linalg.norm(wrench)
    assert cos > 1 - 1e-9


def test_non_finite_wrench_is_rejected(model):
    with pytest.raises(ValueError, match="finite"):
        ThrusterAllocation.from_model(model).allocate([np.nan, 0, 0, 0, 0, 0])
