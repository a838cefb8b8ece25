"""The controlled system: velocity ẏ = [q̇ arm (7); v vehicle linear, body (3); ω vehicle angular, body (3)].

The ẏ layout is named here and nowhere else (`Y_DIM`, `ARM`, `VEHICLE`, `VEHICLE_LINEAR`,
`VEHICLE_ANGULAR`), with the conversion between ẏ and Pinocchio's velocity vector and the velocity
limits. Fingers are not part of ẏ: the gripper is commanded apart.
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin
from numpy.typing import NDArray

from maris_vision.robot import ARM_JOINTS, UVMSModel

Y_DIM = 13
ARM = slice(0, 7)  # ẏ indices of the arm joint rates
VEHICLE = slice(7, 13)  # ẏ indices of the vehicle twist (body frame)
VEHICLE_LINEAR = slice(7, 10)
VEHICLE_ANGULAR = slice(10, 13)
# Where Pinocchio's velocity vector holds the same quantities: the free flyer first, then the arm, then the fingers.
VEHICLE_V = slice(0, 6)
ARM_V = slice(6, 13)
# Vehicle velocity limits (body frame): a slow, station-keeping intervention vehicle.
VEHICLE_LINEAR_LIMIT = 0.3  # m/s
VEHICLE_ANGULAR_LIMIT = 0.3  # rad/s


def v_columns(robot: UVMSModel) -> NDArray[np.intp]:
    """Pinocchio velocity index of each ẏ component (free flyer occupies v[0:6])."""
    arm_v = np.array([robot.model.joints[robot.model.getJointId(j)].idx_v for j in ARM_JOINTS])
    return np.concatenate([arm_v, np.arange(VEHICLE_V.start, VEHICLE_V.stop)])


def pin_v_from_ydot(ydot: NDArray[np.float64], nv: int) -> NDArray[np.float64]:
    """Pinocchio velocity (free flyer first, then arm, fingers zero) from ẏ."""
    v = np.zeros(nv)
    v[VEHICLE_V] = ydot[VEHICLE]
    v[ARM_V] = ydot[ARM]
    return v


def ydot_from_pin_v(v: NDArray[np.float64]) -> NDArray[np.float64]:
    """ẏ from a Pinocchio velocity (finger rates dropped)."""
    return np.concatenate([v[ARM_V], v[VEHICLE_V]])


def integrate(robot: UVMSModel, q: NDArray[np.float64], ydot: NDArray[np.float64], dt: float) -> NDArray[np.float64]:
    """Configuration after applying ẏ for dt seconds (exact on the free flyer's SE(3))."""
    return pin.integrate(robot.model, q, pin_v_from_ydot(ydot, robot.model.nv) * dt)


def velocity_limits(robot: UVMSModel) -> NDArray[np.float64]:
    """Per-component limits of |ẏ|: arm joints from the model, vehicle from the constants above."""
    return np.concatenate(
        [robot.velocity_limits(ARM_JOINTS), np.full(3, VEHICLE_LINEAR_LIMIT), np.full(3, VEHICLE_ANGULAR_LIMIT)]
    )
