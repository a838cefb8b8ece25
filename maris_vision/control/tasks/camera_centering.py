"""Camera centering: the object stays near the optical axis, so it stays in both cameras' view (inequality).

x is the angle between the left camera's optical axis and the direction from the camera to the object
estimate (the rig's baseline, 0.12 m, is small against the working range, so one axis serves both).
"""

from __future__ import annotations

import math

import numpy as np

from maris_vision.control.linalg import clip_scalar, cross, norm
from maris_vision.control.objective import InequalityObjective, ObjectiveTerms
from maris_vision.control.state import ControlState

_CAMERA = "cam_left"  # site of the MuJoCo camera: looks along its −z (the optical +z)


class CameraCentering(InequalityObjective):
    """Angle(optical axis, object direction) <= max_angle; inactive without an object estimate."""

    dim = 1

    def __init__(self, max_angle: float = np.deg2rad(26.0), band: float = np.deg2rad(8.0), gain: float = 0.8, max_rate: float = 0.3) -> None:
        super().__init__("camera_centering", -np.inf, max_angle, band, gain, max_rate)

    def compute(self, state: ControlState) -> ObjectiveTerms:
        """x = angle (rad); J from the camera's linear and angular velocity, object static."""
        if state.T_world_obj is None:
            return ObjectiveTerms.inactive(1)
        T_cam = state.configuration.T_world(_CAMERA)
        axis = -T_cam[:3, 2]  # optical axis in the world
        d = state.T_world_obj[:3, 3] - T_cam[:3, 3]
        dist = norm(d)
        u = d / dist
        cos = clip_scalar(float(axis @ u), -1.0, 1.0)
        angle = float(np.arccos(cos))
        sin = math.sqrt(max(1.0 - cos * cos, 0.0))
        Jc = state.configuration.jacobian(_CAMERA)
        if sin < 1e-9:
            # On the axis the angle's gradient is undefined; its activation is zero there anyway.
            return self.terms(np.array([angle]), np.zeros((1, Jc.shape[1])))
        # d(cos)/dt = (ω × axis)·u + axis·(I − u uᵀ)(−ṗ_cam)/dist ; d(angle) = −d(cos)/sin
        dcos_dw = cross(axis, u)  # (ω × axis)·u = ω·(axis × u)
        dcos_dp = -(axis - cos * u) / dist
        J = -(dcos_dp @ Jc[:3] + dcos_dw @ Jc[3:]) / sin
        return self.terms(np.array([angle]), J[None, :])

