"""ẏ layout, its conversion to Pinocchio's velocity, and frame Jacobians w.r.t. ẏ."""

import numpy as np
import pinocchio as pin

from maris_vision.control.system import (
    ARM,
    VEHICLE,
    Y_DIM,
    ControlState,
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
    assert v.shape == (robot.model.nv,) and np.all(v[13:] == 0.0)  # fingers are not in ẏ
    assert np.array_equal(v[0:6], ydot[VEHICLE]) and np.array_equal(v[6:13], ydot[ARM])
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
        s = ControlState(robot, q)
        plus, minus = ControlState(robot, integrate(robot, q, ydot, h)), ControlState(robot, integrate(robot, q, ydot, -h))
        for f in FRAMES:
            J = s.jacobian(f)
            assert J.shape == (6, Y_DIM)
            v_fd = (plus.T_world(f)[:3, 3] - minus.T_world(f)[:3, 3]) / (2 * h)
            w_fd = pin.log3(plus.T_world(f)[:3, :3] @ minus.T_world(f)[:3, :3].T) / (2 * h)
            assert np.allclose(J @ ydot, np.concatenate([v_fd, w_fd]), atol=1e-6), f


def test_states_do_not_share_stale_kinematics(robot):
    rng = np.random.default_rng(2)
    q1, q2 = robot.random_configuration(rng), robot.random_configuration(rng)
    s1 = ControlState(robot, q1)
    s2 = ControlState(robot, q2)  # reuses the same Pinocchio data
    J1 = s1.jacobian("ee")
    assert np.allclose(J1, ControlState(robot, q1).jacobian("ee"))
    assert not np.allclose(s2.jacobian("ee"), J1)


def test_non_finite_estimates_count_as_missing(robot):
    bad = np.eye(4)
    bad[0, 3] = np.nan
    s = ControlState(robot, robot.random_configuration(np.random.default_rng(4)), T_world_obj=bad, T_world_grasp_goal=bad)
    assert s.T_world_obj is None and s.T_world_grasp_goal is None
