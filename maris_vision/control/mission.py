"""A mission: a graph of actions with decision arcs on the action-state flags, and smooth transitions.

Every tick the mission takes the flags (above_goal, goal_reached, target_lost, grasped,
grasp_failed, lifted, held, ...: the caller's, over the ones it derives itself), follows the first
arc of the current action whose flag has the arc's value, and solves the unified hierarchy of all
actions' objectives. Objectives of the current action have a transition activation ramping to 1
over `transition_time`, the others ramp to 0 (Simetti & Casalino's action transitions), so ẏ stays
continuous when the action changes. An action may aim its objectives above the grasp goal
(`Action.aim_above_goal_m`): the flags are derived with the current action's aim, and the solve
uses it too, except on the tick the action changes, which aims at the goal itself. `grasp_mission()`
builds the seed's grasp: approach (above the goal), descend, grasp, lift, hold, with search when the
target is lost and retreat-and-retry when a grasp fails.
"""

from __future__ import annotations

import logging
from collections.abc import Callable
from dataclasses import dataclass, field, replace

import numpy as np
from numpy.typing import NDArray

from maris_vision.control.action import Action, Gripper, unified_hierarchy
from maris_vision.control.activation import ramp_scalar
from maris_vision.control.linalg import norm
from maris_vision.control.objective import Objective
from maris_vision.control.state import ControlState
from maris_vision.control.system import Y_DIM, velocity_limits
from maris_vision.control.tasks import (
    ArmMotionMinimality,
    CameraCentering,
    CameraDistance,
    CameraHeight,
    EEApproach,
    EEPoseHold,
    HorizontalAttitude,
    JointLimits,
    Manipulability,
    VehicleMotionMinimality,
    VehicleYawRate,
)
from maris_vision.control.tpc import Level, TPCSettings, TPCSolver, scale_to_limits
from maris_vision.errors import MarisError
from maris_vision.geometry import rotation_angle
from maris_vision.robot import UVMSModel

log = logging.getLogger(__name__)

Flags = dict[str, bool]


@dataclass(frozen=True)
class Arc:
    """Decision arc: from `source`, when flag `flag` equals `value`, go to `target`."""

    source: str
    flag: str
    target: str
    value: bool = True


@dataclass
class ControlOutput:
    """One tick's command: ẏ (Y_DIM), the gripper command, the current action, per-objective activations."""

    ydot: NDArray[np.float64]
    gripper: Gripper
    action: str
    activations: dict[str, float]
    flags: Flags = field(default_factory=dict)


class Mission:
    """Actions, arcs between them and the solver; call `step` once per kinematic control tick."""

    def __init__(
        self,
        robot: UVMSModel,
        actions: list[Action],
        arcs: list[Arc],
        initial: str,
        transition_time: float = 1.0,
        derive_flags: Callable[[Mission, ControlState], Flags] | None = None,
        settings: TPCSettings | None = None,
    ) -> None:
        self.actions = {a.name: a for a in actions}
        for arc in arcs:
            if arc.source not in self.actions or arc.target not in self.actions:
                raise MarisError(f"arc {arc} names an unknown action")
        if initial not in self.actions:
            raise MarisError(f"unknown initial action {initial!r}")
        self.arcs, self.initial, self.transition_time = arcs, initial, transition_time
        self.hierarchy: list[list[Objective]] = unified_hierarchy(actions)
        self._objectives = {o.name: o for level in self.hierarchy for o in level}
        self.derive_flags = derive_flags
        self.solver = TPCSolver(settings)
        self.limits = velocity_limits(robot)
        self.reset()

    def reset(self) -> None:
        """Back to the initial action, at the next `step`, without ramps."""
        self.action = self.initial
        self.time_in_action = 0.0
        self._progress: dict[str, float] | None = None

    @property
    def current(self) -> Action:
        """The action now running."""
        return self.actions[self.action]

    def objective(self, name: str) -> Objective:
        """An objective of the hierarchy by name."""
        try:
            return self._objectives[name]
        except KeyError:
            raise MarisError(f"mission has no objective {name!r}") from None

    def _switch(self, target: str, state: ControlState, flag: str) -> None:
        old = {o.name for o in self.current.objectives}
        log.info("action %s -> %s (%s)", self.action, target, flag)
        self.action, self.time_in_action = target, 0.0
        for o in self.current.objectives:
            if o.name not in old:
                o.on_enter(state)

    def aimed(self, state: ControlState) -> ControlState:
        """The state as the current action's objectives see it: the grasp goal raised by the action's aim."""
        height = self.current.aim_above_goal_m
        if height == 0.0 or state.T_world_grasp_goal is None:
            return state
        goal = state.T_world_grasp_goal.copy()
        goal[2, 3] += height
        return replace(state, T_world_grasp_goal=goal)

    def _decide(self, state: ControlState, flags: Flags) -> None:
        for arc in self.arcs:
            if arc.source == self.action and flags.get(arc.flag, False) == arc.value:
                self._switch(arc.target, state, f"{arc.flag}={arc.value}")
                return

    def _advance_ramps(self, dt: float) -> None:
        active = {o.name for o in self.current.objectives}
        if self._progress is None:  # first tick: the initial action is fully on
            self._progress = {o.name: float(o.name in active) for level in self.hierarchy for o in level}
            return
        step = dt / self.transition_time if self.transition_time > 0 else 1.0
        for name, p in self._progress.items():
            self._progress[name] = min(p + step, 1.0) if name in active else max(p - step, 0.0)

    def levels(self, state: ControlState) -> tuple[list[Level], dict[str, float]]:
        """The hierarchy's levels at this state as given (`aimed(state)`: as the current action aims), with transition
        ramps folded into the activations (changes nothing)."""
        assert self._progress is not None
        levels, activations = [], {}
        for level in self.hierarchy:
            Js, rates, acts = [], [], []
            for o in level:
                p = self._progress[o.name]
                if p <= 0.0:
                    activations[o.name] = 0.0  # not computed: a zero-activation row contributes exactly nothing
                    continue
                t = o.compute(state)
                a = t.activation if p >= 1.0 else t.activation * ramp_scalar(p)  # fully on: a * 1.0 is a
                activations[o.name] = float(a.max(initial=0.0))
                Js.append(t.J)
                rates.append(t.xdot_ref)
                acts.append(a)
            if len(Js) == 1:  # the solver only reads a level: one objective's arrays serve as they are
                levels.append(Level(Js[0], rates[0], acts[0]))
            elif Js:
                levels.append(Level(np.concatenate(Js), np.concatenate(rates), np.concatenate(acts)))
        return levels, activations

    def step(self, state: ControlState, flags: Flags | None = None, dt: float | None = None) -> ControlOutput:
        """One control tick: decide the action, ramp transitions, solve the priorities for ẏ, advance the objectives."""
        dt = state.dt if dt is None else dt
        if self._progress is None:
            for o in self.current.objectives:
                o.on_enter(state)
        action = self.action
        aimed = self.aimed(state)
        merged = (self.derive_flags(self, aimed) if self.derive_flags else {}) | (flags or {})
        self._decide(aimed, merged)
        if self.action != action:
            # The tick of a change aims at the goal itself, the new action's aim applies from its next
            # tick (docs/decisions.md: The pre-grasp descent as a mission action).
            aimed = state
        self._advance_ramps(dt)
        levels, activations = self.levels(aimed)
        ydot = self.solver.solve(levels)
        if not np.isfinite(ydot).all():
            log.warning("non-finite ẏ in action %s: holding still", self.action)
            ydot = np.zeros(Y_DIM)
        for level in self.hierarchy:
            for o in level:
                if self._progress[o.name] > 0.0:  # the objectives `levels` computed
                    o.on_tick(aimed)
        self.time_in_action += dt
        return ControlOutput(scale_to_limits(ydot, self.limits), self.current.gripper, self.action, activations, merged)


# The approach aims this far above the grasp goal, so the open fingers come down over the pipe
# instead of sweeping into it; within PREGRASP_TOL_M of that point (position only) the descent begins.
PREGRASP_HEIGHT_M = 0.30
PREGRASP_TOL_M = 0.03
# The grasp goal is reached (descend -> grasp) within GOAL_TOL_M and GOAL_TOL_RAD (the angle of
# R_goalᵀ R): the power grasp tolerates a little tilt.
GOAL_TOL_M = 0.02
GOAL_TOL_RAD = np.deg2rad(7.0)
# The lift's and the retreat's latched targets are reached within these (angle: |log(R_target Rᵀ)|).
LIFT_TOL_M = 0.02
RETREAT_TOL_M = 0.03
TARGET_TOL_RAD = np.deg2rad(4.0)
GRASP_CLOSE_TIME = 3.0  # s: without the caller's `grasped` flag, the gripper is taken as closed after this
HOLD_TIME = 5.0  # s: without the caller's `held` flag, the hold is complete after this
LIFT_HEIGHT = 0.3  # m
RETREAT_HEIGHT = 0.15  # m: after a failed grasp, back off upward before approaching again


def _reached(objective: Objective, state: ControlState, tol_m: float) -> bool:
    """The objective's frame within tol_m and TARGET_TOL_RAD of its goal."""
    assert isinstance(objective, EEApproach)
    error = objective.error(state)
    return error is not None and error[0] < tol_m and error[1] < TARGET_TOL_RAD


def _above_goal(objective: Objective, state: ControlState) -> bool:
    """The frame within PREGRASP_TOL_M of the approach's aim (`state` aims as the approach does)."""
    assert isinstance(objective, EEApproach)
    error = objective.error(state)
    return error is not None and error[0] < PREGRASP_TOL_M


def _at_goal(objective: Objective, state: ControlState) -> bool:
    """The frame within GOAL_TOL_M and GOAL_TOL_RAD of the grasp goal: close enough to close the hand."""
    assert isinstance(objective, EEApproach)
    T_goal = objective.goal(state)
    if T_goal is None:
        return False
    T = state.configuration.T_world(objective.frame)
    return bool(norm(T[:3, 3] - T_goal[:3, 3]) < GOAL_TOL_M and rotation_angle(T_goal[:3, :3].T @ T[:3, :3]) < GOAL_TOL_RAD)


def _grasp_flags(mission: Mission, state: ControlState) -> Flags:
    """Flags the grasp mission derives from its own state, the goal as the current action aims at it; the caller's flags override them."""
    t, action = mission.time_in_action, mission.action
    return {
        "target_lost": state.T_world_obj is None or state.T_world_grasp_goal is None,
        "above_goal": action == "approach" and _above_goal(mission.objective("ee_approach"), state),
        "goal_reached": action == "descend" and _at_goal(mission.objective("ee_approach"), state),
        "grasped": action == "grasp" and t >= GRASP_CLOSE_TIME,
        "lifted": action == "lift" and _reached(mission.objective("ee_lift"), state, LIFT_TOL_M),
        "retreated": action == "retreat" and _reached(mission.objective("ee_retreat"), state, RETREAT_TOL_M),
        "held": action == "hold" and t >= HOLD_TIME,
    }


def grasp_mission(robot: UVMSModel, search_yaw_rate: float = 0.1, transition_time: float = 1.0, settings: TPCSettings | None = None) -> Mission:
    """The seed's grasp mission: approach (the priority stack below), descend, grasp, lift, hold; search; retry.

    Approach: (1) joint limits, camera centering; (2) manipulability, camera distance, camera height;
    (3) horizontal attitude; (4) end-effector approach; (5) vehicle motion minimality. The approach
    aims PREGRASP_HEIGHT_M above the grasp goal; the descent is the same stack aiming at the goal
    itself. One end-effector objective serves approach, descend and grasp, so the aim moves at once
    instead of ramping from one objective to another.
    """
    jl, cc, man = JointLimits(robot), CameraCentering(), Manipulability()
    cd, ch, ha = CameraDistance(), CameraHeight(), HorizontalAttitude()
    ee, vmm = EEApproach(), VehicleMotionMinimality()
    lift = EEPoseHold("ee_lift", (0.0, 0.0, LIFT_HEIGHT))
    hold = EEPoseHold("ee_hold")
    retreat = EEPoseHold("ee_retreat", (0.0, 0.0, RETREAT_HEIGHT))
    yaw, arm_still = VehicleYawRate(search_yaw_rate), ArmMotionMinimality()
    approach = [[jl, cc], [man, cd, ch], [ha], [ee], [vmm]]
    actions = [
        Action("approach", approach, aim_above_goal_m=PREGRASP_HEIGHT_M),
        Action("descend", [list(level) for level in approach]),
        # Target lost: keep altitude and attitude, hold the arm, turn slowly to bring the object back into view.
        Action("search", [[jl], [ch], [ha], [yaw], [arm_still], [vmm]]),
        # The gripper closes with the grasp frame held on the goal and the vehicle still.
        Action("grasp", [[jl], [ch], [ha], [ee], [vmm]], gripper="close"),
        Action("lift", [[jl], [ch], [ha], [lift], [vmm]], gripper="close"),
        Action("hold", [[jl], [ch], [ha], [hold], [vmm]], gripper="close"),
        Action("done", [[jl], [ch], [ha], [hold], [vmm]], gripper="close"),
        Action("retreat", [[jl], [ch], [ha], [retreat], [vmm]], gripper="open"),
    ]
    arcs = [
        Arc("approach", "target_lost", "search"),
        Arc("approach", "above_goal", "descend"),
        Arc("descend", "target_lost", "search"),
        Arc("descend", "goal_reached", "grasp"),
        Arc("search", "target_lost", "approach", value=False),
        Arc("grasp", "grasp_failed", "retreat"),
        Arc("grasp", "grasped", "lift"),
        Arc("lift", "grasp_failed", "retreat"),
        Arc("lift", "lifted", "hold"),
        Arc("hold", "grasp_failed", "retreat"),
        Arc("hold", "held", "done"),
        Arc("retreat", "retreated", "approach"),
    ]
    return Mission(robot, actions, arcs, "approach", transition_time, _grasp_flags, settings)
