"""`maris track`: run the tracker over one dataset scene and write a video of what it saw and concluded.

Each video frame shows both rectified images side by side: the arm mask tinted blue, the estimated
model outline (green while tracking with confidence >= 0.5, orange when unsure, none before the
first lock) and, thin and white, the ground-truth outline the dataset records, with the state,
confidence and translation error written on top.
"""

from __future__ import annotations

import logging
from pathlib import Path

import cv2
import numpy as np
from tqdm import tqdm

from maris_vision.datasets.bop import BopStereoDataset
from maris_vision.datasets.evaluate import one_split
from maris_vision.errors import MarisError
from maris_vision.perception.overlay import draw_outline, estimate_colour, tint_mask
from maris_vision.perception.rectify import Rectifier
from maris_vision.perception.tracker import Tracker, TrackerConfig
from maris_vision.rig import SIDES

log = logging.getLogger(__name__)


def track_scene(dataset_dir: str | Path, scene: int, video: str | Path, config: TrackerConfig = TrackerConfig()) -> list[dict]:
    """Track scene `scene` of a dataset, write the MP4 `video`, return one summary dict per frame."""
    dataset_dir = Path(dataset_dir)
    dataset = BopStereoDataset(dataset_dir, one_split(dataset_dir))
    if scene not in dataset.scenes():
        raise MarisError(f"scene {scene} not in the dataset (scenes {dataset.scenes()})", dataset_dir)
    rig = dataset.rig()
    frames = list(dataset.frames(scene))
    model = dataset.model(frames[0].gt["left"][0].obj_id)
    tracker = Tracker(rig, model, config=config)
    T_rect_cam = rig.T_rect_cam_left
    w, h = rig.size
    rectifier = Rectifier(rig)
    Path(video).parent.mkdir(parents=True, exist_ok=True)
    writer = cv2.VideoWriter(str(video), cv2.VideoWriter.fourcc(*"mp4v"), 10.0, (2 * w, h))
    if not writer.isOpened():
        raise MarisError("cannot open an MP4 writer (OpenCV without a video backend?)", video)
    records = []
    try:
        for sample in tqdm(frames, desc=f"track scene {scene}", unit="frame"):
            frame = sample.live_frame()
            estimate = tracker.process(frame)
            T_true = sample.gt["left"][0].T_cam_obj
            error_mm = None if estimate.T_cam_left_obj is None else 1e3 * float(np.linalg.norm(estimate.T_cam_left_obj[:3, 3] - T_true[:3, 3]))
            records.append({"im_id": sample.im_id, "state": estimate.state, "confidence": estimate.confidence,
                            "translation_error_mm": error_mm, "time_ms": estimate.timings_ms.get("total")})  # fmt: skip
            masks = tracker.masker.masks(frame.joint_names, frame.joint_angles) if tracker.masker else None
            panels = []
            for side in SIDES:
                image = rectifier.image(side, sample.rgb[side])
                P = rig.P1 if side == "left" else rig.P2
                if masks is not None:
                    tint_mask(image, masks[side])
                draw_outline(image, tracker.body, T_rect_cam @ T_true, P, (255, 255, 255), 1)
                if estimate.T_cam_left_obj is not None:
                    colour = estimate_colour(estimate.state, estimate.confidence)
                    draw_outline(image, tracker.body, T_rect_cam @ estimate.T_cam_left_obj, P, colour, 2)
                panels.append(image)
            canvas = np.hstack(panels)
            text = f"frame {sample.im_id}  {estimate.state}  confidence {estimate.confidence:.2f}"
            text += "" if error_mm is None else f"  error {error_mm:.1f} mm"
            cv2.putText(canvas, text, (10, 24), cv2.FONT_HERSHEY_SIMPLEX, 0.6, (255, 255, 255), 2, cv2.LINE_AA)
            writer.write(cv2.cvtColor(canvas, cv2.COLOR_RGB2BGR))
    finally:
        writer.release()
    return records

