"""Arm motion minimality: the arm joint rates toward zero (holds the arm while the vehicle searches)."""

from __future__ import annotations

from maris_vision.control.objective import MotionMinimality
from maris_vision.control.system import ARM


class ArmMotionMinimality(MotionMinimality):
    """x = the arm part of ẏ, J selects it, ẋ̄ = 0."""

    def __init__(self, name: str = "arm_motion_minimality") -> None:
        super().__init__(name, ARM)
