"""ẏ layout, its conversion to Pinocchio's velocity, and the configuration's frame Jacobians w.r.t. ẏ."""

import numpy as np
import pinocchio as pin

from maris_vision.control.configuration import Configuration
from maris_vision.control.state import ControlState
from maris_vision.control.system import (
    ARM,
    ARM_V,
    VEHICLE,
    VEHICLE_V,
    Y_DIM,
    integrate,
    pin_v_from_ydot,
    velocity_limits,
    ydot_from_pin_v,
)

FRAMES = ("vehicle", "arm_base", "ee", "grasp", "cam_left", "cam_right")


def test_ydot_round_trip(robot):
    rng = np.random.default_rng(0)
    ydot = rng.normal(size=Y_DIM)
    v = pin_v_from_ydot(ydot, robot.model.nv)
    assert v.shape == (robot.model.nv,) and np.all(v[ARM_V.stop :] == 0.0)  # fingers are not in ẏ
    assert np.array_equal(v[VEHICLE_V], ydot[VEHICLE]) and np.array_equal(v[ARM_V], ydot[ARM])
    assert np.array_equal(ydot_from_pin_v(v), ydot)


def test_velocity_limits(robot):
    lim = velocity_limits(robot)
    assert lim.shape == (Y_DIM,) and np.all(lim > 0)
    assert np.allclose(lim[ARM], robot.velocity_limits(("j1", "j2", "j3", "j4", "j5", "j6", "j7")))


def test_frame_jacobians_match_finite_differences(robot):
    rng = np.random.default_rng(1)
    h = 1e-6
    for _ in range(5):
        q = robot.random_configuration(rng)
        ydot = rng.normal(size=Y_DIM)
        s = Configuration(robot, q)
        plus, minus = Configuration(robot, integrate(robot, q, ydot, h)), Configuration(robot, integrate(robot, q, ydot, -h))
        for f in FRAMES:
            J = s.jacobian(f)
            assert J.shape == (6, Y_DIM)
            v_fd = (plus.T_world(f)[:3, 3] - minus.T_world(f)[:3, 3]) / (2 * h)
            w_fd = pin.log3(plus.T_world(f)[:3, :3] @ minus.T_world(f)[:3, :3].T) / (2 * h)
            assert np.allclose(J @ ydot, np.concatenate([v_fd, w_fd]), atol=1e-6), f


def test_an_update_replaces_the_kinematics(robot):
    rng = np.random.default_rng(2)
    q1, q2 = robot.random_configuration(rng), robot.random_configuration(rng)
    configuration = Configuration(robot, q1)
    J1, T1 = configuration.jacobian("ee").copy(), configuration.T_world("ee").copy()
    configuration.update(q2)
    assert np.array_equal(configuration.q, q2)
    assert np.array_equal(configuration.jacobian("ee"), Configuration(robot, q2).jacobian("ee"))
    assert not np.allclose(configuration.jacobian("ee"), J1) and not np.allclose(configuration.T_world("ee"), T1)
    configuration.update(q1)
    assert np.array_equal(configuration.jacobian("ee"), J1) and np.array_equal(configuration.T_world("ee"), T1)


def test_non_finite_estimates_count_as_missing(robot):
    bad = np.eye(4)
    bad[0, 3] = np.nan
    s = ControlState(Configuration(robot, robot.random_configuration(np.random.default_rng(4))), T_world_obj=bad, T_world_grasp_goal=bad)
    assert s.T_world_obj is None and s.T_world_grasp_goal is None
