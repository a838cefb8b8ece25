"""Arm motion minimality: the arm joint rates toward zero (holds the arm while the vehicle searches)."""

from __future__ import annotations

import numpy as np

from maris_vision.control.activation import equality
from maris_vision.control.objective import Objective, ObjectiveTerms
from maris_vision.control.system import ARM, Y_DIM, ControlState


class ArmMotionMinimality(Objective):
    """x = the arm part of ẏ (a rate objective), J selects it, ẋ̄ = 0."""

    dim = 7

    def __init__(self, name: str = "arm_motion_minimality") -> None:
        self.name = name
        self._J = np.zeros((7, Y_DIM))
        self._J[:, ARM] = np.eye(7)

    @property
    def is_rate(self) -> bool:
        """x is a velocity."""
        return True

    def compute(self, state: ControlState) -> ObjectiveTerms:
        """Selection Jacobian and zero reference."""
        return ObjectiveTerms(np.zeros(7), self._J, np.zeros(7), equality(7))
