"""Task-priority control of the UVMS (issue 6): objectives, activations, the TPC solver, actions, missions.

The control loop owns one `Configuration` (the kinematics) and one mission; per control tick it
updates the configuration, builds a `ControlState` of the tick's inputs and calls `Mission.step`,
which returns ẏ (`Y_DIM`: arm joint rates, vehicle body-frame linear and angular velocity) and the
gripper command:

    configuration, mission = Configuration(robot), grasp_mission(robot)
    configuration.update(q)
    out = mission.step(ControlState(configuration, T_world_obj, T_world_grasp_goal, seabed_z, dt))
    q = integrate(robot, q, out.ydot, dt)  # or hand out.ydot to the dynamic control layer
"""

from maris_vision.control.action import Action, unified_hierarchy
from maris_vision.control.configuration import Configuration
from maris_vision.control.mission import Arc, ControlOutput, Mission, grasp_mission
from maris_vision.control.objective import Objective, ObjectiveTerms
from maris_vision.control.state import ControlState
from maris_vision.control.system import (
    Y_DIM,
    integrate,
    pin_v_from_ydot,
    velocity_limits,
    ydot_from_pin_v,
)
from maris_vision.control.tpc import Level, TPCSettings, TPCSolver, scale_to_limits

__all__ = [
    "Y_DIM",
    "Action",
    "Arc",
    "Configuration",
    "ControlOutput",
    "ControlState",
    "Level",
    "Mission",
    "Objective",
    "ObjectiveTerms",
    "TPCSettings",
    "TPCSolver",
    "grasp_mission",
    "integrate",
    "pin_v_from_ydot",
    "scale_to_limits",
    "unified_hierarchy",
    "velocity_limits",
    "ydot_from_pin_v",
]
