"""Vehicle motion minimality: the vehicle's velocity toward zero, the lowest priority.

Whatever freedom the objectives above leave is spent keeping the vehicle still, so the arm does the
fine motion (the vehicle is the slow, imprecise part of the system).
"""

from __future__ import annotations

from maris_vision.control.objective import MotionMinimality
from maris_vision.control.system import VEHICLE


class VehicleMotionMinimality(MotionMinimality):
    """x = the vehicle part of ẏ, J selects it, ẋ̄ = 0."""

    def __init__(self, name: str = "vehicle_motion_minimality") -> None:
        super().__init__(name, VEHICLE)
