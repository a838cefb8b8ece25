"""The robot's configuration and its kinematics, computed once per control tick by their one owner.

After mink's `Configuration`: it owns the Pinocchio model and a data of its own; the control loop
creates one and calls `update(q)` once per tick, which runs the one Pinocchio pass (joint Jacobians,
frame placements) that every objective of the tick then reads. Frame poses and Jacobians w.r.t. ẏ
are kept until the next update, so objectives that share a frame share its numbers.
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin
from numpy.typing import NDArray

from maris_vision.control.system import ARM_V, VEHICLE_V, v_columns
from maris_vision.robot import ARM_JOINTS, UVMSModel


class Configuration:
    """A configuration q of the UVMS with its frame poses and ẏ-Jacobians (call `update` once per tick)."""

    def __init__(self, robot: UVMSModel, q: NDArray[np.float64] | None = None) -> None:
        self.robot = robot
        self.model = robot.model
        self.data = robot.model.createData()
        self._columns = v_columns(robot)
        # pin_v_from_ydot writes the vehicle and arm into fixed slices of Pinocchio's v: check the model has that layout.
        expected = list(range(ARM_V.start, ARM_V.stop)) + list(range(VEHICLE_V.start, VEHICLE_V.stop))
        assert list(self._columns) == expected, "unexpected UVMS velocity layout"
        self._arm_q = np.array([robot.joint_q_index(j) for j in ARM_JOINTS])
        self._frame_ids: dict[str, int] = {}
        self._poses: dict[str, NDArray[np.float64]] = {}
        self._jacobians: dict[str, NDArray[np.float64]] = {}
        self.update(pin.neutral(self.model) if q is None else q)

    def update(self, q: NDArray[np.float64]) -> None:
        """Move to configuration q (copied) and run the forward kinematics and joint Jacobians there."""
        self.q = np.array(q, dtype=float)
        pin.computeJointJacobians(self.model, self.data, self.q)
        pin.updateFramePlacements(self.model, self.data)
        self._poses.clear()
        self._jacobians.clear()

    @property
    def q_arm(self) -> NDArray[np.float64]:
        """The 7 arm joint angles."""
        return self.q[self._arm_q]

    @property
    def R_world_vehicle(self) -> NDArray[np.float64]:
        """Vehicle orientation in the world."""
        return self.T_world("vehicle")[:3, :3]

    def _frame_id(self, frame: str) -> int:
        fid = self._frame_ids.get(frame)
        if fid is None:
            fid = self._frame_ids[frame] = self.model.getFrameId(frame)
        return fid

    def T_world(self, frame: str) -> NDArray[np.float64]:
        """World pose (4x4) of a Pinocchio frame (body or site)."""
        T = self._poses.get(frame)
        if T is None:
            T = self._poses[frame] = self.data.oMf[self._frame_id(frame)].homogeneous.copy()
        return T

    def jacobian(self, frame: str) -> NDArray[np.float64]:
        """6 x Y_DIM Jacobian of a frame w.r.t. ẏ: world-aligned [linear velocity of the origin; angular velocity]."""
        J = self._jacobians.get(frame)
        if J is None:
            Jv = pin.getFrameJacobian(self.model, self.data, self._frame_id(frame), pin.ReferenceFrame.LOCAL_WORLD_ALIGNED)
            J = self._jacobians[frame] = np.ascontiguousarray(Jv[:, self._columns])
        return J
