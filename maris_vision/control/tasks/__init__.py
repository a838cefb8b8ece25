"""Control objectives, one per module (inequalities first, then equalities and motion minimality)."""

from maris_vision.control.tasks.arm_motion_minimality import ArmMotionMinimality
from maris_vision.control.tasks.camera_centering import CameraCentering
from maris_vision.control.tasks.camera_distance import CameraDistance
from maris_vision.control.tasks.camera_height import CameraHeight
from maris_vision.control.tasks.ee_approach import EEApproach, EEPoseHold
from maris_vision.control.tasks.horizontal_attitude import HorizontalAttitude
from maris_vision.control.tasks.joint_limits import JointLimits
from maris_vision.control.tasks.manipulability import (
    Manipulability,
    manipulability_and_gradient,
)
from maris_vision.control.tasks.vehicle_motion_minimality import VehicleMotionMinimality
from maris_vision.control.tasks.vehicle_yaw_rate import VehicleYawRate

__all__ = [
    "ArmMotionMinimality",
    "CameraCentering",
    "CameraDistance",
    "CameraHeight",
    "EEApproach",
    "EEPoseHold",
    "HorizontalAttitude",
    "JointLimits",
    "Manipulability",
    "VehicleMotionMinimality",
    "VehicleYawRate",
    "manipulability_and_gradient",
]
