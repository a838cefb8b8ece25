"""Pinocchio (from render/uvms.xml) and MuJoCo (the same file) must agree on every frame."""

import mujoco
import numpy as np
import pytest

from maris_vision.errors import MarisError
from maris_vision.geometry import optical_from_mjcam, rotation_angle
from maris_vision.paths import UVMS_XML
from maris_vision.robot import (
    ARM_JOINTS,
    CAMERAS,
    STOWED_POSTURE,
    UVMSModel,
    mj_qpos_from_pin_q,
    mj_qvel_from_pin_v,
    pin_q_from_mj_qpos,
    pin_v_from_mj_qvel,
)


@pytest.fixture(scope="module")
def models():
    mj = mujoco.MjModel.from_xml_path(str(UVMS_XML))
    return mj, mujoco.MjData(mj), UVMSModel()


def _assert_same_pose(T_pin, pos, mat, what):
    assert np.abs(T_pin[:3, 3] - pos).max() < 1e-9, what
    assert rotation_angle(T_pin[:3, :3].T @ mat.reshape(3, 3)) < 1e-9, what


def test_frames_agree_for_random_configurations(models):
    mj, d, robot = models
    rng = np.random.default_rng(0)
    assert len(robot.link_names) == mj.nbody - 1
    for _ in range(25):
        q = robot.random_configuration(rng)
        d.qpos[:] = mj_qpos_from_pin_q(q)
        mujoco.mj_kinematics(mj, d)
        mujoco.mj_camlight(mj, d)  # camera poses are computed here, not in mj_kinematics
        robot.forward(q)
        for name in robot.link_names:
            b = mujoco.mj_name2id(mj, mujoco.mjtObj.mjOBJ_BODY, name)
            _assert_same_pose(robot.T_world_frame(name), d.xpos[b], d.xmat[b], name)
        for site in ("ee", "grasp", "finger_a_tip", "finger_b_tip", "finger_c_tip", *CAMERAS):
            s = mujoco.mj_name2id(mj, mujoco.mjtObj.mjOBJ_SITE, site)
            _assert_same_pose(robot.T_world_frame(site), d.site_xpos[s], d.site_xmat[s], site)
        for cam in CAMERAS:
            c = mujoco.mj_name2id(mj, mujoco.mjtObj.mjOBJ_CAMERA, cam)
            _assert_same_pose(robot.T_world_frame(cam), d.cam_xpos[c], d.cam_xmat[c], f"camera {cam}")
            T_world_optical = optical_from_mjcam(np.block([[d.cam_xmat[c].reshape(3, 3), d.cam_xpos[c][:, None]], [0, 0, 0, 1]]))
            np.testing.assert_allclose(robot.T_world_cam(cam[4:]), T_world_optical, atol=1e-9)


def test_free_joint_conversions_round_trip_and_match_mujoco_velocity(models):
    mj, d, robot = models
    rng = np.random.default_rng(1)
    q = robot.random_configuration(rng)
    v = rng.normal(size=robot.model.nv)
    qpos, qvel = mj_qpos_from_pin_q(q), mj_qvel_from_pin_v(q, v)
    np.testing.assert_allclose(pin_q_from_mj_qpos(qpos), q, atol=1e-15)
    np.testing.assert_allclose(pin_v_from_mj_qvel(qpos, qvel), v, atol=1e-12)
    # MuJoCo's own velocity of the vehicle body (world-linear at its origin) must equal R @ v_body.
    d.qpos[:], d.qvel[:] = qpos, qvel
    mujoco.mj_forward(mj, d)
    vel6 = np.zeros(6)
    mujoco.mj_objectVelocity(mj, d, mujoco.mjtObj.mjOBJ_XBODY, 1, vel6, 0)  # at the body frame, not the COM
    R = d.xmat[1].reshape(3, 3)
    np.testing.assert_allclose(vel6[3:], R @ v[:3], atol=1e-12)
    np.testing.assert_allclose(vel6[:3], R @ v[3:6], atol=1e-12)


def test_model_is_an_intervention_class_uvms(models):
    mj, _, robot = models
    total_mass = mj.body_subtreemass[1]
    assert 150 <= total_mass <= 250
    buoyant_mass = 1000 * robot.numerics["buoyancy/volume_m3"][0]
    assert abs(buoyant_mass - total_mass) / total_mass < 0.03, "near-neutral buoyancy"
    n_thrusters = sum(mj.actuator_trntype[i] == mujoco.mjtTrn.mjTRN_SITE for i in range(mj.nu))
    assert n_thrusters >= 6
    assert len(ARM_JOINTS) == 7 and all(np.isfinite(robot.velocity_limits()))
    assert all(0 < v <= 2.5 for v in robot.velocity_limits())


def test_missing_robot_file_is_a_clear_error(tmp_path):
    with pytest.raises(MarisError, match="not found"):
        UVMSModel(tmp_path / "nope.xml")


def test_reach_brings_the_grasp_frame_to_a_point_in_the_workspace(models):
    _, _, robot = models
    T_world_vehicle = np.eye(4)
    q0 = robot.q_from_state(T_world_vehicle, STOWED_POSTURE)
    target = np.array([1.2, 0.1, -0.9])
    q, error = robot.reach(q0, "grasp", target)
    assert error < 1e-3
    robot.forward(q)
    np.testing.assert_allclose(robot.T_world_frame("grasp")[:3, 3], target, atol=1e-3)
    np.testing.assert_array_equal(q[:7], q0[:7])  # the vehicle does not move
    lo, hi = robot.model.lowerPositionLimit, robot.model.upperPositionLimit
    assert np.all(q[7:] >= lo[7:]) and np.all(q[7:] <= hi[7:])
    _, far_error = robot.reach(q0, "grasp", np.array([5.0, 0.0, -1.0]))
    assert far_error > 2.0  # out of reach: it says so instead of pretending
