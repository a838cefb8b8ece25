"""Each objective's Jacobian is the derivative of its x along ẏ (finite differences on the UVMS)."""

import numpy as np
import pinocchio as pin
import pytest

from maris_vision.control.configuration import Configuration
from maris_vision.control.state import ControlState
from maris_vision.control.system import ARM, VEHICLE, Y_DIM, integrate
from maris_vision.control.tasks import (
    ArmMotionMinimality,
    CameraCentering,
    CameraDistance,
    CameraHeight,
    EEApproach,
    HorizontalAttitude,
    JointLimits,
    Manipulability,
    VehicleMotionMinimality,
    VehicleYawRate,
)
from maris_vision.geometry import make_T, rotation_about_axis

H = 1e-6


def _states(robot, n=6, seed=0):
    """Random configurations with an object estimate ahead of the cameras and a random grasp goal."""
    rng = np.random.default_rng(seed)
    out = []
    for _ in range(n):
        q = robot.random_configuration(rng)
        cam = Configuration(robot, q).T_world("cam_left")
        p_obj = cam[:3, 3] - cam[:3, :3] @ np.array([0.3, 0.2, 1.0]) + rng.normal(scale=0.2, size=3)  # MuJoCo camera looks along −z
        T_obj = make_T(rotation_about_axis(rng.normal(size=3), rng.uniform(0, np.pi)), p_obj)
        T_goal = make_T(rotation_about_axis(rng.normal(size=3), rng.uniform(0, 2.5)), rng.normal(size=3))
        out.append((q, T_obj, T_goal, float(rng.uniform(-6, -1))))
    return out


CONFIG_OBJECTIVES = [
    lambda r: JointLimits(r),
    lambda r: CameraCentering(),
    lambda r: CameraDistance(),
    lambda r: CameraHeight(),
    lambda r: HorizontalAttitude(),
    lambda r: Manipulability(),
    lambda r: EEApproach(),
]


@pytest.mark.parametrize("make", CONFIG_OBJECTIVES, ids=["joint_limits", "centering", "distance", "height", "attitude", "manipulability", "ee_approach"])
def test_jacobian_matches_finite_difference(robot, make):
    objective = make(robot)
    rng = np.random.default_rng(5)
    for q, T_obj, T_goal, seabed in _states(robot):

        def state(q_, T_obj=T_obj, T_goal=T_goal, seabed=seabed):
            return ControlState(Configuration(robot, q_), T_world_obj=T_obj, T_world_grasp_goal=T_goal, seabed_z=seabed)

        t = objective.compute(state(q))
        assert t.J.shape == (objective.dim, Y_DIM) and t.x.shape == t.xdot_ref.shape == t.activation.shape == (objective.dim,)
        for _ in range(3):
            ydot = rng.normal(size=Y_DIM)
            x_plus = objective.compute(state(integrate(robot, q, ydot, H))).x
            x_minus = objective.compute(state(integrate(robot, q, ydot, -H))).x
            fd = (x_plus - x_minus) / (2 * H)
            assert np.allclose(t.J @ ydot, fd, rtol=1e-5, atol=1e-5), (objective.name, t.J @ ydot, fd)


def test_rate_objectives_select_their_velocities(robot):
    rng = np.random.default_rng(3)
    q = robot.random_configuration(rng)
    s = ControlState(Configuration(robot, q))
    ydot = rng.normal(size=Y_DIM)
    assert np.array_equal(VehicleMotionMinimality().compute(s).J @ ydot, ydot[VEHICLE])
    assert np.array_equal(ArmMotionMinimality().compute(s).J @ ydot, ydot[ARM])
    yaw = VehicleYawRate(0.1, hold_s=0.0).compute(s)
    R0 = s.configuration.T_world("vehicle")[:3, :3]
    R1 = Configuration(robot, integrate(robot, q, ydot, H)).T_world("vehicle")[:3, :3]
    assert np.isclose(yaw.J @ ydot, pin.log3(R1 @ R0.T)[2] / H, atol=1e-5) and yaw.xdot_ref[0] == 0.1
    assert all(o.is_rate for o in (VehicleMotionMinimality(), ArmMotionMinimality(), VehicleYawRate()))


def test_search_holds_then_sweeps_within_its_bounds():
    """The yaw reference: zero while holding, then ±rate so the heading swings ±sweep_rad about where it was."""
    yaw = VehicleYawRate(0.1, hold_s=3.0, sweep_rad=0.6)
    dt = 0.04
    rates = np.array([yaw.reference(k * dt) for k in range(int(60 / dt))])
    heading = np.cumsum(rates) * dt
    assert np.all(rates[: int(3 / dt)] == 0.0) and set(np.unique(rates[int(3 / dt) :])) == {-0.1, 0.1}
    assert abs(heading.max() - 0.6) < 0.01 and abs(heading.min() + 0.6) < 0.01


def test_objectives_without_an_estimate_are_inactive(robot):
    s = ControlState(Configuration(robot, robot.random_configuration(np.random.default_rng(0))))
    for o in (CameraCentering(), CameraDistance(), EEApproach()):
        t = o.compute(s)
        assert np.all(t.activation == 0.0) and np.all(t.J == 0.0)


def test_reference_rates_point_back_into_the_valid_interval(robot):
    q = robot.q_from_state(np.eye(4), {"j2": 1.99, "j4": -2.49})
    t = JointLimits(robot).compute(ControlState(Configuration(robot, q)))
    assert t.activation[1] == 1.0 and t.xdot_ref[1] < 0 and t.activation[3] == 1.0 and t.xdot_ref[3] > 0
    assert np.all(t.activation[[0, 2, 4, 5, 6]] == 0.0) and np.all(t.xdot_ref[[0, 2, 4, 5, 6]] == 0.0)
    # Vehicle 0.5 m above the floor: camera height active, reference upward.
    q = robot.q_from_state(make_T(np.eye(3), [0.0, 0.0, 0.5]), {})
    t = CameraHeight().compute(ControlState(Configuration(robot, q), seabed_z=0.0))
    assert t.activation[0] == 1.0 and t.xdot_ref[0] > 0
    # Tilted 10 degrees: attitude active, reference toward level.
    q = robot.q_from_state(make_T(rotation_about_axis([1, 0, 0], np.deg2rad(10)), [0, 0, 2]), {})
    t = HorizontalAttitude().compute(ControlState(Configuration(robot, q)))
    assert t.activation[0] == 1.0 and t.xdot_ref[0] < 0 and np.isclose(t.x[0], np.deg2rad(10))
