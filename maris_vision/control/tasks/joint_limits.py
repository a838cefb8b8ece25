"""Joint limits: each arm joint stays inside its range, with a margin (inequality, 7 rows)."""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from maris_vision.control.activation import ramp
from maris_vision.control.linalg import clip
from maris_vision.control.objective import InequalityObjective, ObjectiveTerms
from maris_vision.control.state import ControlState
from maris_vision.control.system import ARM, Y_DIM
from maris_vision.robot import ARM_JOINTS, UVMSModel


class JointLimits(InequalityObjective):
    """q_arm within [lower + margin, upper − margin]; active in the last `band` radians before that."""

    dim = len(ARM_JOINTS)

    def __init__(self, robot: UVMSModel, margin: float = 0.05, band: float = 0.25, gain: float = 1.0, max_rate: float = 0.5) -> None:
        idx = np.array([robot.joint_q_index(j) for j in ARM_JOINTS])
        lo = robot.model.lowerPositionLimit[idx] + margin
        hi = robot.model.upperPositionLimit[idx] - margin
        super().__init__("joint_limits", lo, hi, band, gain, max_rate)
        self._J = np.zeros((self.dim, Y_DIM))
        self._J[:, ARM] = np.eye(self.dim)
        self._inner_lo, self._inner_hi = lo + band, hi - band

    def compute(self, state: ControlState) -> ObjectiveTerms:
        """x = arm joint angles, J selects the arm rates."""
        return self.terms(state.configuration.q_arm, self._J)

    def terms(self, x: NDArray[np.float64], J: NDArray[np.float64]) -> ObjectiveTerms:
        """Interval activation per joint; each joint's reference saturates on its own (they are independent)."""
        a = ramp(np.maximum(x - self.upper, self.lower - x) / self.band + 1.0)
        x_star = clip(x, self._inner_lo, self._inner_hi)
        return ObjectiveTerms(x, J, clip(self.gain * (x_star - x), -self.max_rate, self.max_rate), a)
