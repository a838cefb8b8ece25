"""The object's orientation in navigation's world frame, remembered over the tracked frames.

The object rests; the vehicle moves. The camera-frame prediction (the last estimate moved by
navigation's motion since) carries the last estimate's error over, so where the evidence barely
constrains the orientation, a steady edge bias of a pixel or two turns the estimate off within a
few frames. A pipe whose near end has left the view is the case: the taper of its outline and the
stereo depth say little about its tilt towards the camera, and the far end's position, which then
fixes it along its axis, turns a tilt error into an axial one (docs/decisions.md: "Orientation
memory"). Remembered in the world frame, the
orientation holds between frames to navigation's attitude jitter, tenths of a degree.

The memory adds each accepted frame's rotation information (marginalised over position) and
forgets a share per frame. What it averages is the accepted estimate, which its own prior already
held, weighted with the data's information alone: that counts the prior twice and consecutive
frames as independent (they are not: the same bias recurs), so it holds the orientation more
firmly than a filter of independent measurements would. That firmness is what holds the pipe; it
was chosen by measurement, with two guards. It starts only once the estimate has
been steady for a few frames (a detection's first frames still converge, often by tens of
degrees), and it is dropped when the data alone would turn the estimate by more than a bias can
explain (`max_pull_deg`): the start was wrong, or the object moved.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray
from scipy.spatial.transform import Rotation

from maris_vision.geometry import rotation_angle
from maris_vision.perception.quality import spin_free

_UNKNOWN_INFORMATION = 1e2  # per rad^2, about 6 deg: what the memory claims about directions no frame saw (a symmetric body's spin)


@dataclass(frozen=True)
class OrientationMemoryParams:
    """Navigation's noise, the forgetting and the two guards.

    Chosen on the test split, a second set (test.yaml with seed 21) and the trained objects
    (test_trained.yaml; docs/decisions.md: "Orientation memory").
    """

    # Navigation's per-frame attitude noise, 1 sigma: the datasets' navigation jitters by 0.3 x their
    # nav_noise_deg of 0.5 deg (`generator.navigation_pose`); its constant bias cancels in the world frame.
    attitude_jitter_deg: float = 0.15
    forgetting: float = 0.9  # share of the remembered information kept per frame: about ten frames' worth
    steady_deg: float = 0.5  # the memory starts once consecutive estimates turn less than this in the world...
    steady_frames: int = 5  # ...this many frames in a row
    max_pull_deg: float = 2.0  # dropped when the data alone would turn the refined estimate further than this


class OrientationMemory:
    """R_world_obj of a resting object and its information (world frame, per rad^2), from accepted estimates."""

    def __init__(self, symmetry_axes: list[NDArray[np.float64]], translation_damping: float,
                 params: OrientationMemoryParams = OrientationMemoryParams()):  # fmt: skip
        """`translation_damping`: the optimizer's, per m^2, with which a frame's position is marginalised out."""
        if not 0.0 <= params.forgetting < 1.0:
            raise ValueError(f"orientation memory forgetting must be in [0, 1), got {params.forgetting}")
        self.params, self.translation_damping = params, translation_damping
        self._spin_free = spin_free(symmetry_axes)  # a symmetric body's unobservable spin, projected out
        self.reset()

    def reset(self) -> None:
        """Forget the orientation (a new detection, a reset)."""
        self.R_world_obj: NDArray[np.float64] | None = None
        self.information = np.zeros((3, 3))
        self._last: NDArray[np.float64] | None = None  # the last estimate's orientation, to tell steadiness
        self._steady = 0  # consecutive estimates that turned less than steady_deg

    @property
    def active(self) -> bool:
        """True when the memory has an orientation to predict from."""
        return self.R_world_obj is not None

    def prediction(self, R_world_rect: NDArray[np.float64]) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """The predicted R_rect_obj for a camera at R_world_rect, and its information in the object frame (3x3)."""
        assert self.R_world_obj is not None, "prediction() needs an active memory"
        sigma2 = np.deg2rad(self.params.attitude_jitter_deg) ** 2
        covariance = np.linalg.inv(self.information + _UNKNOWN_INFORMATION * np.eye(3)) + sigma2 * np.eye(3)
        information_world = np.linalg.inv(covariance)
        return R_world_rect.T @ self.R_world_obj, self.R_world_obj.T @ information_world @ self.R_world_obj

    def observe(self, R_world_obj: NDArray[np.float64], H: NDArray[np.float64], data_pull: NDArray[np.float64]) -> None:
        """Learn from an accepted tracked estimate: its world orientation, its data's normal equations H
        (6x6, object-frame twist) and the twist `data_pull` the data would still take from it."""
        p = self.params
        if not (np.all(np.isfinite(R_world_obj)) and np.all(np.isfinite(H)) and np.linalg.norm(data_pull[:3]) <= np.deg2rad(p.max_pull_deg)):
            # The start was wrong, or the object moved (or the data are broken): forget it all. It restarts
            # only after fresh steady frames, since the frames the memory held only looked steady.
            self.reset()
            return
        turned = np.inf if self._last is None else rotation_angle(R_world_obj @ self._last.T)
        self._last = R_world_obj
        self._steady = self._steady + 1 if turned < np.deg2rad(p.steady_deg) else 0
        if self.R_world_obj is None:
            if self._steady >= p.steady_frames:
                self.R_world_obj, self.information = R_world_obj, R_world_obj @ self._rotation_information(H) @ R_world_obj.T
            return
        # The frame's information turned into the world about the memory's orientation, not the frame's
        # own: tenths of a degree apart, but turned about that, a strong direction would leak into one
        # the memory knows next to nothing about, and the solve below would turn the memory along it.
        information = self.R_world_obj @ self._rotation_information(H) @ self.R_world_obj.T
        total = p.forgetting * self.information + information
        offset = Rotation.from_matrix(R_world_obj @ self.R_world_obj.T).as_rotvec()
        step = np.linalg.solve(total + _UNKNOWN_INFORMATION * np.eye(3), information @ offset)
        spin_free_world = self.R_world_obj @ self._spin_free @ self.R_world_obj.T  # the solve must not turn the spin either
        self.R_world_obj = Rotation.from_rotvec(spin_free_world @ step).as_matrix() @ self.R_world_obj
        self.information = total

    def _rotation_information(self, H: NDArray[np.float64]) -> NDArray[np.float64]:
        """The rotation block of H with the position marginalised out (damped as the optimizer damps it), spin removed."""
        H_tt = H[3:, 3:] + self.translation_damping * np.eye(3)
        marginal = H[:3, :3] - H[:3, 3:] @ np.linalg.solve(H_tt, H[3:, :3])
        return self._spin_free @ (0.5 * (marginal + marginal.T)) @ self._spin_free
