"""The bundled grasp controller as the closed loop runs it: sensors in, the TPC mission's ẏ and gripper command out.

Each control tick it updates its `Configuration` from what the robot knows (navigation pose, joint
encoders), builds the `ControlState` with the pose filter's object estimate and the grasp goal on
the object, derives the gripper's flags from the finger encoders, and steps the grasp mission.
- The goal: the grasp frame's z points down and its y along the pipe's axis (the power grasp
  wraps a cylinder lying along the palm's y), of the two such frames the one nearer the hand now
  (the pipe is symmetric end for end), placed so the pipe's axis sits where the grasp planner puts
  it below the palm. The mission's approach aims above it, then its descent brings the open hand
  down onto it; the mission decides when the goal is reached.
- `grasped` / `grasp_failed`: once the fingers have been closing for `CLOSE_SETTLE_S`, fingers
  stopped short of their closing targets are holding something; fingers that reached them closed
  on nothing (a miss, or the object slipped out later).
- With no trusted estimate the mission's `target_lost` takes over (search: hold altitude and
  attitude, arm still, turn slowly). When the estimate is lost because the poses are broken (NaN,
  stale) or the pose source stopped answering, the controller holds station instead (ẏ = 0: the
  DCL keeps the vehicle where it is, the arm stops) and reports why, until good poses return.
  Bad vision never reaches ẏ.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from maris_vision.control import Configuration, ControlState, grasp_mission
from maris_vision.control.mission import ControlOutput
from maris_vision.control.pose_filter import PoseFilter
from maris_vision.control.system import Y_DIM
from maris_vision.geometry import make_T, rotation_angle
from maris_vision.objects.model import ObjectModel
from maris_vision.robot import FINGER_JOINTS, UVMSModel
from maris_vision.sim.gripper import power_grasp_targets

CLOSE_SETTLE_S = 2.0
# Open pre-shape for an object on the floor: proximals 69 deg out, so the fingertips stay above the
# floor while the palm comes down over the pipe (the planner's pre-shape assumes free space).
FLOOR_PRESHAPE_J1 = -1.2
BLOCKED_RAD = 0.04  # a finger this far short of its closing target is pressing on something
SEABED_Z = 0.0  # the pool's floor; a seabed world would read an altimeter
HOLD_STATION = "hold_station"  # not a mission action: the controller's answer to broken pose data
# The actions that move toward the object: on broken pose data the controller holds station instead.
STATION_HOLD_ACTIONS = ("approach", "descend", "search")


class GraspController:
    """The grasp mission fed from the robot's sensors and the pose filter."""

    def __init__(self, robot: UVMSModel, model: ObjectModel):
        """The mission, the power-grasp plan for the object's diameter, and where the planner wants the axis."""
        self.robot, self.model = robot, model
        self.mission = grasp_mission(robot)
        self.configuration = Configuration(robot)
        diameter = float(min(model.extents_m[:2]))
        self.plan = power_grasp_targets(diameter)
        robot.forward(robot.q_from_state(np.eye(4), {}))
        T_ee, T_grasp = robot.T_world_frame("ee"), robot.T_world_frame("grasp")
        # Palm face (the ee site) to the grasp site, along the palm axis; the planner's axis depth is from the palm face.
        self.axis_offset_m = float(np.dot(T_grasp[:3, 3] - T_ee[:3, 3], T_ee[:3, 2])) - self.plan.object_depth
        self.axis_obj = np.asarray(model.symmetries_continuous[0].axis, float) if model.symmetries_continuous else np.array([0.0, 0.0, 1.0])
        # The middle stretch of the object's axis the hand may close anywhere on (a tenth of its length each side).
        self.along_axis_m = 0.1 * float(np.max(model.extents_m))
        self._closing_since: float | None = None

    def finger_targets(self, gripper: str) -> dict[str, float]:
        """Finger servo targets for the mission's gripper command."""
        if gripper == "close":
            return self.plan.close
        return {j: (FLOOR_PRESHAPE_J1 if j.endswith("_j1") else 0.0) for j in FINGER_JOINTS}

    def step(self, t: float, T_world_vehicle_nav: NDArray[np.float64], joint_angles: dict[str, float], pose_filter: PoseFilter, dt: float):
        """One control tick: the mission's ControlOutput (ẏ, gripper, action, activations)."""
        fault = pose_filter.fault(t)
        if fault is not None and self.mission.action in STATION_HOLD_ACTIONS:
            return ControlOutput(np.zeros(Y_DIM), self.mission.current.gripper, HOLD_STATION, {}, {"fault": fault})
        self.configuration.update(self.robot.q_from_state(T_world_vehicle_nav, joint_angles))
        T_obj = None if pose_filter.lost(t) else pose_filter.T_world_obj
        state = ControlState(self.configuration, T_world_obj=T_obj, seabed_z=SEABED_Z, dt=dt)
        T_grasp = self.configuration.T_world("grasp")
        # The goal is built from the estimate the state has already checked (a non-finite one became
        # None), so it is finite too.
        T_obj = state.T_world_obj
        state.T_world_grasp_goal = None if T_obj is None else self._goal(T_obj, T_grasp)
        return self.mission.step(state, self._gripper_flags(t, joint_angles), dt)

    def _goal(self, T_obj: NDArray[np.float64], T_grasp_now: NDArray[np.float64]) -> NDArray[np.float64]:
        """The grasp frame on the object nearer the hand's current orientation, at the point of the axis nearest the hand."""
        axis = T_obj[:3, :3] @ self.axis_obj
        axis[2] = 0.0
        axis /= max(np.linalg.norm(axis), 1e-9)
        z = np.array([0.0, 0.0, -1.0])
        candidates = [np.column_stack([np.cross(y, z), y, z]) for y in (axis, -axis)]
        R = min(candidates, key=lambda R: rotation_angle(R @ T_grasp_now[:3, :3].T))
        # Anywhere along the middle of a pipe is as good: the hand need not travel along the axis.
        along = float(np.clip(np.dot(T_grasp_now[:3, 3] - T_obj[:3, 3], axis), -self.along_axis_m, self.along_axis_m))
        return make_T(R, T_obj[:3, 3] + along * axis + self.axis_offset_m * z)

    def _gripper_flags(self, t: float, joint_angles: dict[str, float]) -> dict[str, bool]:
        """`grasped` / `grasp_failed` from the finger encoders once the fingers have settled."""
        closing = self.mission.action in ("grasp", "lift", "hold", "done")
        if not closing:
            self._closing_since = None
            return {}
        self._closing_since = t if self._closing_since is None else self._closing_since
        if t - self._closing_since < CLOSE_SETTLE_S:
            return {"grasped": False}
        short = [self.plan.close[j] - joint_angles[j] > BLOCKED_RAD for j in FINGER_JOINTS if j.endswith("_j1")]
        holding = sum(short) >= 2
        return {"grasped": holding, "grasp_failed": not holding}
