"""The MP4 of a grasp trial: an external view of the vehicle and object beside the tracker's view.

The tracker's view is the left camera's rectified image with the outline of the object where the
filter believes it is (green while vision is accepted, orange when it is not), or, while the hand
holds the object (state `held`: the filter's resting estimate no longer applies), where the tracker
puts it; the action and the vision verdict written on top.
"""

from __future__ import annotations

from pathlib import Path

import cv2
import mujoco
import numpy as np

from maris_vision.errors import MarisError
from maris_vision.geometry import invert_T
from maris_vision.perception.body import Body
from maris_vision.perception.overlay import draw_outline, estimate_colour
from maris_vision.perception.rectify import Rectifier

EXTERNAL_SIZE = (640, 480)


class TrialVideo:
    """Writes one frame per camera tick."""

    def __init__(self, trial, path: Path, fps: float = 10.0):
        """Open the writer and an external free camera looking at the workspace."""
        self.trial = trial
        path.parent.mkdir(parents=True, exist_ok=True)
        w, h = trial.rig.size
        self.writer = cv2.VideoWriter(str(path), cv2.VideoWriter.fourcc(*"mp4v"), fps, (EXTERNAL_SIZE[0] + w, max(h, EXTERNAL_SIZE[1])))
        if not self.writer.isOpened():
            raise MarisError("cannot open an MP4 writer (OpenCV without a video backend?)", path)
        self.external = mujoco.Renderer(trial.mj, EXTERNAL_SIZE[1], EXTERNAL_SIZE[0])
        self.camera = mujoco.MjvCamera()
        self.camera.lookat[:] = 0.5 * (trial.T_world_obj_true()[:3, 3] + trial.T_world_vehicle_true()[:3, 3])
        self.camera.distance, self.camera.azimuth, self.camera.elevation = 4.0, 135.0, -25.0
        self.body = Body(trial.model_obj)
        self.rectifier = Rectifier(trial.rig)
        self.T_rect_cam = trial.rig.T_rect_cam_left

    def add(self, frame, answer, output) -> None:
        """One video frame from this camera tick."""
        self.external.update_scene(self.trial.data, self.camera)
        outside = self.external.render()
        view = self.rectifier.image("left", frame.rgb["left"])
        estimate = self.trial.filter.T_world_obj
        T_cam_obj = None if estimate is None else invert_T(frame.T_world_vehicle_nav @ self.trial.rig.T_vehicle_cam_left) @ estimate
        if answer.state == "held" and answer.T_cam_left_obj is not None:
            T_cam_obj = answer.T_cam_left_obj
        if T_cam_obj is not None:
            draw_outline(view, self.body, self.T_rect_cam @ T_cam_obj, self.trial.rig.P1, estimate_colour(answer.state, answer.confidence), 2)
        action = "" if output is None else output.action
        text = f"t {self.trial.data.time:5.1f} s  {action}  vision {answer.state} {answer.confidence:.2f}"
        cv2.putText(view, text, (10, 24), cv2.FONT_HERSHEY_SIMPLEX, 0.55, (255, 255, 255), 2, cv2.LINE_AA)
        canvas = np.zeros((max(view.shape[0], outside.shape[0]), view.shape[1] + outside.shape[1], 3), np.uint8)
        canvas[: outside.shape[0], : outside.shape[1]] = outside
        canvas[: view.shape[0], outside.shape[1] :] = view
        self.writer.write(cv2.cvtColor(canvas, cv2.COLOR_RGB2BGR))

    def close(self) -> None:
        """Finish the file."""
        self.writer.release()
        self.external.close()
