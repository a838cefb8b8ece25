"""Vehicle yaw rate: turn about the world vertical at a set rate (the search for a lost target).

The search first holds still for `hold_s` (the tracker gets a few frames of the view where it last
saw the object), then sweeps the heading back and forth by `sweep_rad` either side at `rate`: a
target lost nearby comes back into view, where a steady spin would carry the cameras away from it.
"""

from __future__ import annotations

import numpy as np

from maris_vision.control.activation import equality
from maris_vision.control.objective import Objective, ObjectiveTerms
from maris_vision.control.state import ControlState
from maris_vision.control.system import VEHICLE_ANGULAR, Y_DIM


class VehicleYawRate(Objective):
    """x = world-z angular rate of the vehicle (= R[2, :] ω_body, a rate objective), ẋ̄ = `rate`."""

    dim = 1

    def __init__(self, rate: float = 0.1, name: str = "vehicle_yaw_rate", hold_s: float = 3.0, sweep_rad: float = 0.6) -> None:
        self.name, self.rate, self.hold_s, self.sweep_rad = name, rate, hold_s, sweep_rad
        self._elapsed = 0.0

    def on_enter(self, state: ControlState) -> None:
        """Restart the pattern: hold, then sweep."""
        self._elapsed = 0.0

    def on_tick(self, state: ControlState) -> None:
        """The pattern's clock: the sum of the ticks' dt since `on_enter`, over every tick that computed the objective."""
        self._elapsed += state.dt

    def reference(self, elapsed_s: float) -> float:
        """The yaw rate `elapsed_s` into the search: zero while holding, then a triangle sweep of ±`sweep_rad`."""
        t = elapsed_s - self.hold_s
        if t < 0 or self.rate == 0:
            return 0.0
        quarter = self.sweep_rad / abs(self.rate)  # time to swing from the middle to one side
        phase = (t + quarter) % (4 * quarter)  # 0..2q: one way, 2q..4q: back
        return self.rate if phase < 2 * quarter else -self.rate

    @property
    def is_rate(self) -> bool:
        """x is a velocity."""
        return True

    def compute(self, state: ControlState) -> ObjectiveTerms:
        """J maps body ω to world yaw rate; the reference is the search pattern's rate at its clock."""
        J = np.zeros((1, Y_DIM))
        J[0, VEHICLE_ANGULAR] = state.configuration.R_world_vehicle[2]
        return ObjectiveTerms(np.zeros(1), J, np.array([self.reference(self._elapsed)]), equality(1))
