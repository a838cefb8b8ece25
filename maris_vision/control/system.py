"""The controlled system: velocity ẏ = [q̇ arm (7); v vehicle linear, body (3); ω vehicle angular, body (3)].

`ControlState` carries what objectives need at one control tick (configuration, object estimate,
grasp goal, seabed height) and caches the forward kinematics and frame Jacobians, so every objective
of a stack reads the same Pinocchio pass. Fingers are not part of ẏ: the gripper is commanded apart.
The conversion between ẏ and Pinocchio's velocity vector lives here and nowhere else.
"""

from __future__ import annotations

import logging
from dataclasses import dataclass, field

import numpy as np
import pinocchio as pin
from numpy.typing import NDArray

from maris_vision.robot import ARM_JOINTS, UVMSModel

log = logging.getLogger(__name__)

Y_DIM = 13
ARM = slice(0, 7)  # ẏ indices of the arm joint rates
VEHICLE = slice(7, 13)  # ẏ indices of the vehicle twist (body frame)
VEHICLE_LINEAR = slice(7, 10)
VEHICLE_ANGULAR = slice(10, 13)
# Vehicle velocity limits (body frame): a slow, station-keeping intervention vehicle.
VEHICLE_LINEAR_LIMIT = 0.3  # m/s
VEHICLE_ANGULAR_LIMIT = 0.3  # rad/s


def _arm_v_indices(robot: UVMSModel) -> NDArray[np.intp]:
    return np.array([robot.model.joints[robot.model.getJointId(j)].idx_v for j in ARM_JOINTS])


def _arm_q_indices(robot: UVMSModel) -> NDArray[np.intp]:
    return np.array([robot.joint_q_index(j) for j in ARM_JOINTS])


def v_columns(robot: UVMSModel) -> NDArray[np.intp]:
    """Pinocchio velocity index of each ẏ component (free flyer occupies v[0:6])."""
    return np.concatenate([_arm_v_indices(robot), np.arange(6)])


def pin_v_from_ydot(ydot: NDArray[np.float64], nv: int) -> NDArray[np.float64]:
    """Pinocchio velocity (free flyer first, then arm, fingers zero) from ẏ."""
    v = np.zeros(nv)
    v[0:6] = ydot[VEHICLE]
    v[6:13] = ydot[ARM]
    return v


def ydot_from_pin_v(v: NDArray[np.float64]) -> NDArray[np.float64]:
    """ẏ from a Pinocchio velocity (finger rates dropped)."""
    return np.concatenate([v[6:13], v[0:6]])


def integrate(robot: UVMSModel, q: NDArray[np.float64], ydot: NDArray[np.float64], dt: float) -> NDArray[np.float64]:
    """Configuration after applying ẏ for dt seconds (exact on the free flyer's SE(3))."""
    return pin.integrate(robot.model, q, pin_v_from_ydot(ydot, robot.model.nv) * dt)


def velocity_limits(robot: UVMSModel) -> NDArray[np.float64]:
    """Per-component limits of |ẏ|: arm joints from the model, vehicle from the constants above."""
    return np.concatenate(
        [robot.velocity_limits(ARM_JOINTS), np.full(3, VEHICLE_LINEAR_LIMIT), np.full(3, VEHICLE_ANGULAR_LIMIT)]
    )


class _Kinematics:
    """One Pinocchio data per robot, shared by the states of a control loop (allocation is not free)."""

    def __init__(self, robot: UVMSModel) -> None:
        self.model = robot.model
        self.data = robot.model.createData()
        self.q: NDArray[np.float64] | None = None
        self.columns = v_columns(robot)
        # Pinocchio's v order is [vehicle (6), arm (7), fingers]; this checks the layout pin_v_from_ydot assumes.
        assert list(self.columns) == list(range(6, 13)) + list(range(6)), "unexpected UVMS velocity layout"
        self.arm_q = _arm_q_indices(robot)


_KINEMATICS: dict[int, _Kinematics] = {}


def _kinematics(robot: UVMSModel) -> _Kinematics:
    kin = _KINEMATICS.get(id(robot.model))
    if kin is None or kin.model is not robot.model:  # an id can be reused once a model is freed
        kin = _KINEMATICS[id(robot.model)] = _Kinematics(robot)
    return kin


@dataclass
class ControlState:
    """What the objectives see at one control tick; frame poses and Jacobians are computed once and cached."""

    robot: UVMSModel
    q: NDArray[np.float64]
    T_world_obj: NDArray[np.float64] | None = None
    T_world_grasp_goal: NDArray[np.float64] | None = None
    seabed_z: float = 0.0
    dt: float = 0.05
    _poses: dict[str, NDArray[np.float64]] = field(default_factory=dict, init=False, repr=False)
    _jacobians: dict[str, NDArray[np.float64]] = field(default_factory=dict, init=False, repr=False)

    def __post_init__(self) -> None:
        self.q = np.asarray(self.q, dtype=float)
        # Never drive on bad data: a non-finite estimate counts as no estimate (the mission then searches).
        for name in ("T_world_obj", "T_world_grasp_goal"):
            T = getattr(self, name)
            if T is not None and not np.all(np.isfinite(T)):
                log.warning("non-finite %s ignored", name)
                setattr(self, name, None)
        self._kin = _kinematics(self.robot)
        self._compute()

    def _compute(self) -> None:
        kin = self._kin
        pin.computeJointJacobians(self.robot.model, kin.data, self.q)
        pin.updateFramePlacements(self.robot.model, kin.data)
        kin.q = self.q.copy()

    def _ensure_current(self) -> None:
        # Another state may have reused the shared data since; recompute rather than read stale kinematics.
        if self._kin.q is None or not np.array_equal(self._kin.q, self.q):
            self._compute()

    @property
    def q_arm(self) -> NDArray[np.float64]:
        """The 7 arm joint angles."""
        return self.q[self._kin.arm_q]

    @property
    def R_world_vehicle(self) -> NDArray[np.float64]:
        """Vehicle orientation in the world."""
        return self.T_world("vehicle")[:3, :3]

    def T_world(self, frame: str) -> NDArray[np.float64]:
        """World pose (4x4) of a Pinocchio frame (body or site)."""
        T = self._poses.get(frame)
        if T is None:
            self._ensure_current()
            M = self._kin.data.oMf[self.robot.model.getFrameId(frame)]
            T = self._poses[frame] = M.homogeneous.copy()
        return T

    def jacobian(self, frame: str) -> NDArray[np.float64]:
        """6x13 Jacobian of a frame w.r.t. ẏ: world-aligned [linear velocity of the origin; angular velocity]."""
        J = self._jacobians.get(frame)
        if J is None:
            self._ensure_current()
            fid = self.robot.model.getFrameId(frame)
            Jv = pin.getFrameJacobian(self.robot.model, self._kin.data, fid, pin.ReferenceFrame.LOCAL_WORLD_ALIGNED)
            J = self._jacobians[frame] = np.ascontiguousarray(Jv[:, self._kin.columns])
        return J


def frame_jacobian(state: ControlState, frame: str) -> NDArray[np.float64]:
    """6x13 world-aligned Jacobian (linear rows first) of `frame` w.r.t. ẏ."""
    return state.jacobian(frame)
