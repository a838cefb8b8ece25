"""The acceptance figures of one group of frames (a matrix cell, or a water class), each with its 95 % Wilson interval.

Each figure says which frames (or scenes) it counts and how many, so that a reader can tell a
figure from an indication: a group whose 5 cm / 5 deg figure counts fewer than 600 frames
(MIN_FRAMES) or 10 scenes (MIN_SCENES) is marked too small to tell. The interval is the 95 % Wilson score interval.

- 5 cm / 5 deg: the frames within 5 cm and 5 deg of the truth (a frame without a pose is a miss).
- grasp-ready: within 10 mm and 5 deg, over the frames within 1.2 m of the object (GRASP_RANGE_M).
- locked within 5 frames: the scenes tracking and within 5 cm / 5 deg at one of their first 5 frames.
- confident but wrong: the frames with confidence >= 0.5 and a position error above 5 cm (or no pose), over all frames.
- In extreme water (ACCURACY_RANGE_M: the object fades into the backscatter about 1 m away) the
  first three count only the frames within 0.8 m of the object (the lock: a scene's first 5 frames
  within it); confident but wrong still counts every frame, where the method must say it cannot see.
"""

from __future__ import annotations

from collections.abc import Sequence

import msgspec
import numpy as np

from maris_vision.datasets.calibration import reliability
from maris_vision.datasets.proportion import Proportion
from maris_vision.datasets.records import GRASP_RANGE_M, LOCK_FRAMES, FrameRecord

MIN_FRAMES, MIN_SCENES = 600, 10  # the least a reported cell counts
ACCURACY_RANGE_M = {"extreme": 0.8}  # water class -> the range within which its accuracy figures count frames
# (key, title, unit) of each figure with an interval, in report order
FIGURES = (
    ("rbot_5cm_5deg", "5 cm / 5 deg", "frames"),
    ("grasp_ready", "grasp-ready 10 mm / 5 deg", "frames"),
    ("locked_within_5_frames", "locked within 5 frames", "scenes"),
    ("confident_wrong", "confident but wrong", "frames"),
)


def accuracy_range_m(water: str) -> float | None:
    """The range within which a water class's accuracy figures count frames (None: every frame)."""
    return ACCURACY_RANGE_M.get(water)


def cell_figures(records: Sequence[FrameRecord], water: str) -> dict:
    """The figures of frames of one water class, with intervals, counts, timing and the reliability diagram."""
    reach = accuracy_range_m(water)
    counted = [r for r in records if reach is None or r.distance_m <= reach]
    grasp_reach = GRASP_RANGE_M if reach is None else min(GRASP_RANGE_M, reach)
    near = [r for r in records if r.distance_m <= grasp_reach]
    scenes = _by_scene(counted)
    times = [r.time_ms for r in records]
    figures = {
        "rbot_5cm_5deg": Proportion.of(sum(r.right for r in counted), len(counted)),
        "grasp_ready": Proportion.of(sum(bool(r.errors and r.errors.grasp_ready) for r in near), len(near)),
        "locked_within_5_frames": Proportion.of(sum(_locked(frames) for frames in scenes.values()), len(scenes)),
        "confident_wrong": Proportion.of(sum(r.confident_wrong for r in records), len(records)),
    }
    return {
        "water": water,
        "frames": len(records),
        "scenes": len(_by_scene(records)),
        "accuracy_range_m": reach,
        "grasp_range_m": grasp_reach,
        "counted_frames": len(counted),
        "counted_scenes": len(scenes),
        "too_small": len(counted) < MIN_FRAMES or len(scenes) < MIN_SCENES,
        "figures": {key: msgspec.to_builtins(p) for key, p in figures.items()},
        "time_ms": {"mean": float(np.mean(times)), "p95": float(np.percentile(times, 95))} if times else None,
        "calibration": msgspec.to_builtins(reliability([r.confidence for r in records], [r.right for r in records])),
    }


def _by_scene(records: Sequence[FrameRecord]) -> dict[int, list[FrameRecord]]:
    scenes: dict[int, list[FrameRecord]] = {}
    for r in records:
        scenes.setdefault(r.scene_id, []).append(r)
    return scenes


def _locked(frames: Sequence[FrameRecord]) -> bool:
    first = sorted(frames, key=lambda r: r.im_id)[:LOCK_FRAMES]
    return any(r.state == "tracking" and r.right for r in first)


def by_water(records: Sequence[FrameRecord]) -> dict[str, dict]:
    """`cell_figures` per water class of the records, sorted by name."""
    waters: dict[str, list[FrameRecord]] = {}
    for r in records:
        waters.setdefault(r.water, []).append(r)
    return {w: cell_figures(waters[w], w) for w in sorted(waters)}
