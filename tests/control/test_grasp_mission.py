"""The grasp mission on a kinematic UVMS (ẏ integrated at 20 Hz, no physics): approach, descend, grasp, lift, hold."""

import numpy as np
import pytest

from maris_vision.control.action import Action, unified_hierarchy
from maris_vision.control.configuration import Configuration
from maris_vision.control.mission import GOAL_TOL_RAD, LIFT_HEIGHT, PREGRASP_HEIGHT_M, PREGRASP_TOL_M, grasp_mission
from maris_vision.control.state import ControlState
from maris_vision.control.system import ARM, VEHICLE_ANGULAR, integrate
from maris_vision.control.tasks import EEApproach, JointLimits, VehicleMotionMinimality
from maris_vision.errors import MarisError
from maris_vision.geometry import make_T, rotation_about_axis, rotation_angle
from maris_vision.render.scene import DEFAULT_ARM_POSTURE

DT = 0.05  # 20 Hz kinematic control
PIPE_RADIUS = 0.08


def pipe_goal(T_obj, R_grasp_now):
    """Grasp frame on a pipe lying on the floor along the object's x: z down, y along the axis.

    A pipe is symmetric under a half turn about the vertical, so of the two grasp frames the one
    nearer the hand's current orientation is taken (as a grasp planner would).
    """
    axis = T_obj[:3, 0]
    candidates = []
    for y in (axis, -axis):
        z = np.array([0.0, 0.0, -1.0])
        R = np.column_stack([np.cross(y, z), y, z])
        candidates.append(make_T(R, T_obj[:3, 3]))
    return min(candidates, key=lambda T: rotation_angle(T[:3, :3] @ R_grasp_now.T))


def start(robot, pipe_xy, pipe_yaw_deg, vehicle_z=1.3):
    q = robot.q_from_state(make_T(np.eye(3), [0.0, 0.0, vehicle_z]), DEFAULT_ARM_POSTURE)
    T_obj = make_T(rotation_about_axis([0, 0, 1], np.deg2rad(pipe_yaw_deg)), [*pipe_xy, PIPE_RADIUS])
    T_goal = pipe_goal(T_obj, Configuration(robot, q).T_world("grasp")[:3, :3])
    return q, T_obj, T_goal


def run(robot, mission, q, T_obj, T_goal, seconds, flags=None, until=None):
    """Integrate the mission's ẏ; returns the final q and a log of (action, ẏ, q, tilt, gripper)."""
    log, configuration = [], Configuration(robot)
    for _ in range(int(seconds / DT)):
        configuration.update(q)
        out = mission.step(ControlState(configuration, T_world_obj=T_obj, T_world_grasp_goal=T_goal, seabed_z=0.0, dt=DT), flags)
        log.append((out.action, out.ydot, q.copy(), np.arccos(np.clip(configuration.R_world_vehicle[2, 2], -1, 1)), out.gripper))
        q = integrate(robot, q, out.ydot, DT)
        if until is not None and out.action == until:
            break
    return q, log


def _check_safe(robot, log):
    lo, hi = robot.model.lowerPositionLimit[7:14], robot.model.upperPositionLimit[7:14]
    qs = np.array([entry[2] for entry in log])
    assert np.all(qs[:, 7:14] >= lo) and np.all(qs[:, 7:14] <= hi), "joint limit violated"
    assert max(entry[3] for entry in log) < np.deg2rad(5.0), "roll/pitch beyond 5 degrees"
    assert np.all(qs[:, 2] - 0.3 > 0.2), "hull too close to the floor"  # skids 0.3 m below the vehicle origin


@pytest.mark.parametrize("pipe_xy, yaw", [((2.6, 0.3), 70.0), ((2.5, -0.4), 20.0), ((2.8, 0.0), 90.0), ((2.4, 0.5), -45.0)])
def test_approach_reaches_the_grasp_goal(robot, pipe_xy, yaw):
    q, T_obj, T_goal = start(robot, pipe_xy, yaw)
    d0 = np.linalg.norm(Configuration(robot, q).T_world("grasp")[:3, 3] - T_goal[:3, 3])
    assert 1.0 < d0 < 2.0  # starts ~1.5 m away
    mission = grasp_mission(robot)
    q, log = run(robot, mission, q, T_obj, T_goal, 60.0, until="grasp")
    assert log[-1][0] == "grasp", "goal never reached"
    actions = [entry[0] for entry in log]
    descent = actions.index("descend")
    assert set(actions[:descent]) == {"approach"} and set(actions[descent:-1]) == {"descend"}
    # The descent began over the goal: within PREGRASP_TOL_M of the point PREGRASP_HEIGHT_M above it.
    above = Configuration(robot, log[descent][2]).T_world("grasp")[:3, 3] - T_goal[:3, 3]
    assert np.linalg.norm(above - [0.0, 0.0, PREGRASP_HEIGHT_M]) < PREGRASP_TOL_M
    T = Configuration(robot, q).T_world("grasp")
    assert np.linalg.norm(T[:3, 3] - T_goal[:3, 3]) < 0.03
    assert rotation_angle(T[:3, :3] @ T_goal[:3, :3].T) < GOAL_TOL_RAD
    _check_safe(robot, log)
    assert all(entry[4] == "open" for entry in log[:-1]) and log[-1][4] == "close"


def test_full_grasp_sequence_is_smooth(robot):
    q, T_obj, T_goal = start(robot, (2.6, 0.3), 70.0)
    mission = grasp_mission(robot)
    q, log = run(robot, mission, q, T_obj, T_goal, 90.0, until="done")
    actions = list(dict.fromkeys(entry[0] for entry in log))
    assert actions == ["approach", "descend", "grasp", "lift", "hold", "done"]
    _check_safe(robot, log)
    # Lifted by LIFT_HEIGHT from where the grasp ended.
    z_grasp_end = Configuration(robot, [e[2] for e in log if e[0] == "grasp"][-1]).T_world("grasp")[2, 3]
    z_final = Configuration(robot, q).T_world("grasp")[2, 3]
    assert abs(z_final - z_grasp_end - LIFT_HEIGHT) < 0.03
    # ẏ continuous: per-tick changes stay small (bounded accelerations), and smaller still at the
    # action changes, where objectives are ramped in and out. The descent is the exception by design:
    # one objective serves approach and descent, and its aim drops PREGRASP_HEIGHT_M at once, one step.
    ydots = np.array([e[1] for e in log])
    steps = np.abs(np.diff(ydots, axis=0)).max(axis=1)
    changes = [i for i in range(1, len(log)) if log[i][0] != log[i - 1][0]]
    assert len(changes) == 5 and log[changes[0]][0] == "descend"
    assert np.delete(steps, changes[0] - 1).max() < 0.1 and steps[changes[0] - 1] < 0.3
    assert max(steps[i - 2 : i + 20].max() for i in changes[1:]) < 0.025


def test_target_lost_searches_then_resumes(robot):
    q, T_obj, T_goal = start(robot, (2.6, 0.3), 70.0)
    mission = grasp_mission(robot, search_yaw_rate=0.1)
    q, _ = run(robot, mission, q, T_obj, T_goal, 2.0)
    q, log = run(robot, mission, q, None, None, 4.0)
    assert log[-1][0] == "search" and log[-1][4] == "open"
    ydot = log[-1][1]
    assert np.isclose((Configuration(robot, q).R_world_vehicle @ ydot[VEHICLE_ANGULAR])[2], 0.1, atol=0.02)  # turning to look for it
    assert np.abs(ydot[ARM]).max() < 0.02  # arm held
    q, log = run(robot, mission, q, T_obj, T_goal, 1.0)
    assert log[-1][0] == "approach"


def test_evaluating_the_mission_does_not_advance_the_search(robot):
    """`levels` is pure: only `step` moves the search pattern on, so a bench or a plot may evaluate the mission freely."""
    q, T_obj, T_goal = start(robot, (2.6, 0.3), 70.0)
    missions = grasp_mission(robot, search_yaw_rate=0.1), grasp_mission(robot, search_yaw_rate=0.1)
    for mission in missions:
        q_end, _ = run(robot, mission, q, T_obj, T_goal, 1.0)
        run(robot, mission, q_end, None, None, 2.5)  # in search, 0.5 s short of the end of its hold
    configuration = Configuration(robot, q_end)
    state = ControlState(configuration, seabed_z=0.0, dt=DT)
    for _ in range(40):  # two seconds' worth of evaluations
        missions[0].levels(state)
    assert missions[0].step(state).ydot.tobytes() == missions[1].step(state).ydot.tobytes()


def test_grasp_failure_retreats_and_retries(robot):
    q, T_obj, T_goal = start(robot, (2.6, 0.3), 70.0)
    mission = grasp_mission(robot)
    q, log = run(robot, mission, q, T_obj, T_goal, 60.0, until="grasp")
    q, log = run(robot, mission, q, T_obj, T_goal, 1.0, flags={"grasp_failed": True, "grasped": False})
    assert log[-1][0] == "retreat" and log[-1][4] == "open"
    q, log = run(robot, mission, q, T_obj, T_goal, 30.0, flags={"grasped": False}, until="approach")
    assert log[-1][0] == "approach"
    q, log = run(robot, mission, q, T_obj, T_goal, 30.0, flags={"grasped": False}, until="grasp")
    assert log[-1][0] == "grasp"


def test_unified_hierarchy_keeps_each_actions_priorities(robot):
    jl, ee, vmm = JointLimits(robot), EEApproach(), VehicleMotionMinimality()
    other = EEApproach(name="other")
    levels = unified_hierarchy([Action("a", [[jl], [ee], [vmm]]), Action("b", [[jl], [other], [vmm]])])
    assert [[o.name for o in lv] for lv in levels] == [["joint_limits"], ["ee_approach"], ["other"], ["vehicle_motion_minimality"]]
    with pytest.raises(MarisError):
        unified_hierarchy([Action("a", [[jl], [ee]]), Action("b", [[ee], [jl]])])
    mission = grasp_mission(robot)
    names = [[o.name for o in lv] for lv in mission.hierarchy]
    assert names[:5] == [
        ["joint_limits", "camera_centering"],
        ["manipulability", "camera_distance", "camera_height"],
        ["horizontal_attitude"],
        ["ee_approach"],
        ["vehicle_yaw_rate"],
    ] and names[-1] == ["vehicle_motion_minimality"]
