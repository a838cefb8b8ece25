"""End-effector approach: the grasp frame to a goal frame, position and orientation (equality, 6 rows).

x = [p − p_goal; log(R_goal Rᵀ)] (world); the orientation rows use the exact derivative of the
rotation vector, ṙ = −Jlog3(R_goal Rᵀ) ω, so ẋ̄ = −γ x makes the error decay exponentially along
the geodesic (ω = γ r).
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin
from numpy.typing import NDArray

from maris_vision.control.activation import equality
from maris_vision.control.linalg import norm
from maris_vision.control.objective import Objective, ObjectiveTerms
from maris_vision.control.state import ControlState


class EEApproach(Objective):
    """The `frame` (default: the "grasp" site) to `state.T_world_grasp_goal`; inactive without a goal."""

    dim = 6

    def __init__(
        self, name: str = "ee_approach", frame: str = "grasp", gain: float = 0.6, max_linear: float = 0.15, max_angular: float = 0.25
    ) -> None:
        self.name, self.frame, self.gain = name, frame, gain
        self.max_linear, self.max_angular = max_linear, max_angular

    def goal(self, state: ControlState) -> NDArray[np.float64] | None:
        """The target pose of `frame` this tick."""
        return state.T_world_grasp_goal

    def error(self, state: ControlState) -> tuple[float, float] | None:
        """Position (m) and orientation (rad) distance of `frame` to the goal, or None without a goal."""
        T_goal = self.goal(state)
        if T_goal is None:
            return None
        T = state.configuration.T_world(self.frame)
        return norm(T[:3, 3] - T_goal[:3, 3]), norm(pin.log3(T_goal[:3, :3] @ T[:3, :3].T))

    def compute(self, state: ControlState) -> ObjectiveTerms:
        """x = pose error, J = [J_lin; −Jlog3 J_ang], ẋ̄ = −γ x with linear and angular parts saturated apart."""
        T_goal = self.goal(state)
        if T_goal is None:
            return ObjectiveTerms.inactive(6)
        T = state.configuration.T_world(self.frame)
        R_err = T_goal[:3, :3] @ T[:3, :3].T
        x = np.concatenate([T[:3, 3] - T_goal[:3, 3], pin.log3(R_err)])
        Jf = state.configuration.jacobian(self.frame)
        J = np.concatenate([Jf[:3], -pin.Jlog3(R_err) @ Jf[3:]])
        rate = -self.gain * x
        for part, limit in ((slice(0, 3), self.max_linear), (slice(3, 6), self.max_angular)):
            size = norm(rate[part])
            if size > limit:
                rate[part] *= limit / size
        return ObjectiveTerms(x, J, rate, equality(6))


class EEPoseHold(EEApproach):
    """Keeps `frame` at the pose it had when the action began, offset by `offset_world` (lift: +z)."""

    def __init__(self, name: str, offset_world: tuple[float, float, float] = (0.0, 0.0, 0.0), **kwargs: float) -> None:
        super().__init__(name=name, **kwargs)
        self.offset_world = np.asarray(offset_world, dtype=float)
        self.target: NDArray[np.float64] | None = None

    def on_enter(self, state: ControlState) -> None:
        """Latch the target: the current pose of `frame` plus the offset."""
        self.target = state.configuration.T_world(self.frame).copy()
        self.target[:3, 3] += self.offset_world

    def goal(self, state: ControlState) -> NDArray[np.float64] | None:
        """The latched target (None until the action begins)."""
        return self.target
