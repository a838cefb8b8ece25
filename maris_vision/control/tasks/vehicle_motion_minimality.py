"""Vehicle motion minimality: the vehicle's velocity toward zero, the lowest priority.

Whatever freedom the objectives above leave is spent keeping the vehicle still, so the arm does the
fine motion (the vehicle is the slow, imprecise part of the system).
"""

from __future__ import annotations

import numpy as np

from maris_vision.control.activation import equality
from maris_vision.control.objective import Objective, ObjectiveTerms
from maris_vision.control.system import VEHICLE, Y_DIM, ControlState


class VehicleMotionMinimality(Objective):
    """x = the vehicle part of ẏ (a rate objective), J selects it, ẋ̄ = 0."""

    dim = 6

    def __init__(self, name: str = "vehicle_motion_minimality") -> None:
        self.name = name
        self._J = np.zeros((6, Y_DIM))
        self._J[:, VEHICLE] = np.eye(6)

    @property
    def is_rate(self) -> bool:
        """x is a velocity."""
        return True

    def compute(self, state: ControlState) -> ObjectiveTerms:
        """Selection Jacobian and zero reference (x is not a configuration function: reported as zeros)."""
        return ObjectiveTerms(np.zeros(6), self._J, np.zeros(6), equality(6))
