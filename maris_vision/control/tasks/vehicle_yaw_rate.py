"""Vehicle yaw rate: turn about the world vertical at a set rate (the search for a lost target)."""

from __future__ import annotations

import numpy as np

from maris_vision.control.activation import equality
from maris_vision.control.objective import Objective, ObjectiveTerms
from maris_vision.control.system import VEHICLE_ANGULAR, Y_DIM, ControlState


class VehicleYawRate(Objective):
    """x = world-z angular rate of the vehicle (= R[2, :] ω_body, a rate objective), ẋ̄ = `rate`."""

    dim = 1

    def __init__(self, rate: float = 0.1, name: str = "vehicle_yaw_rate") -> None:
        self.name, self.rate = name, rate

    @property
    def is_rate(self) -> bool:
        """x is a velocity."""
        return True

    def compute(self, state: ControlState) -> ObjectiveTerms:
        """J maps body ω to world yaw rate; the reference is the constant search rate."""
        J = np.zeros((1, Y_DIM))
        J[0, VEHICLE_ANGULAR] = state.R_world_vehicle[2]
        return ObjectiveTerms(np.zeros(1), J, np.array([self.rate]), equality(1))
