"""What went wrong in a scene, in words, from its frame records, and which scenes of a cell went worst.

A frame is right when its estimate is within 5 cm / 5 deg. A scene's failures, each said once:
- never locked: no frame was tracking and right;
- locked wrong: a run of at least WRONG_RUN frames tracking but not right, told by its median error
  (axis flipped end over end: rotation error near 180 deg; tilted: a large rotation error; off in
  position: rotation fine, position not);
- lost after frame k: right at frame k (after a lock), never right again over the WRONG_RUN or more
  frames that follow;
- confident but wrong for k frames: confidence >= 0.5 with a position error above 5 cm (or no pose);
- otherwise, where some frames missed: k of n frames not within 5 cm / 5 deg (a slow lock, short slips).
The worst scenes of a cell are those with the fewest right frames, then the most confident, wrong
ones; a scene right in every frame is never listed.
"""

from __future__ import annotations

from collections.abc import Sequence

import msgspec
import numpy as np

from maris_vision.datasets.records import FrameRecord

WRONG_RUN = 5  # consecutive frames that make a wrong lock, or a loss, rather than a glitch
FLIPPED_DEG = 150.0  # a rotation error above this is the axis turned end over end
WORST_SCENES = 3  # scenes listed per cell


class SceneDiagnosis(msgspec.Struct, frozen=True):
    """One scene's figures and what went wrong in it (an empty list: nothing)."""

    scene_id: int
    obj_id: int
    water: str
    frames: int
    right_fraction: float
    confident_wrong_frames: int
    first_lock_frame: int | None  # im_id of the first frame tracking and right
    problems: list[str]

    def text(self) -> str:
        """The problems in words, or 'no failure'."""
        return "; ".join(self.problems) or "no failure"


def diagnose(records: Sequence[FrameRecord]) -> SceneDiagnosis:
    """What went wrong in one scene (its records, any order)."""
    if not records:
        raise ValueError("a scene without frames")
    frames = sorted(records, key=lambda r: r.im_id)
    right = [r.right for r in frames]
    locked = [r.state == "tracking" and r.right for r in frames]
    first_lock = next((i for i, ok in enumerate(locked) if ok), None)
    problems = []
    if first_lock is None:
        problems.append("never locked")
    run = _longest_wrong_run(frames)
    if len(run) >= WRONG_RUN:
        problems.append(f"locked wrong from frame {run[0].im_id} for {len(run)} frames: {_how_wrong(run)}")
    if first_lock is not None:
        last_right = max(i for i, ok in enumerate(right) if ok)
        if len(frames) - 1 - last_right >= WRONG_RUN:
            problems.append(f"lost after frame {frames[last_right].im_id}")
    confident_wrong = sum(r.confident_wrong for r in frames)
    if confident_wrong:
        problems.append(f"confident but wrong for {confident_wrong} frames")
    missed = len(frames) - sum(right)
    if missed and not problems:
        problems.append(f"{missed} of {len(frames)} frames not within 5 cm / 5 deg")
    return SceneDiagnosis(
        scene_id=frames[0].scene_id,
        obj_id=frames[0].obj_id,
        water=frames[0].water,
        frames=len(frames),
        right_fraction=float(np.mean(right)),
        confident_wrong_frames=confident_wrong,
        first_lock_frame=None if first_lock is None else frames[first_lock].im_id,
        problems=problems,
    )


def _longest_wrong_run(frames: Sequence[FrameRecord]) -> list[FrameRecord]:
    """The longest run of consecutive frames reported as tracking with a pose that is not right."""
    best: list[FrameRecord] = []
    current: list[FrameRecord] = []
    for r in frames:
        if r.state == "tracking" and r.errors is not None and not r.right:
            current.append(r)
            if len(current) > len(best):
                best = list(current)
        else:
            current = []
    return best


def _how_wrong(run: Sequence[FrameRecord]) -> str:
    """A wrong lock in words, from its median rotation and translation errors."""
    rotation = float(np.median([r.errors.rotation_deg for r in run]))
    translation_mm = 1000 * float(np.median([r.errors.translation_m for r in run]))
    if rotation >= FLIPPED_DEG:
        return f"axis flipped end over end (rotation error {rotation:.0f} deg, position {translation_mm:.0f} mm)"
    if rotation > 5.0:
        return f"tilted by {rotation:.0f} deg (position {translation_mm:.0f} mm)"
    return f"off in position by {translation_mm:.0f} mm (rotation {rotation:.1f} deg)"


def worst_scenes(records: Sequence[FrameRecord], count: int = WORST_SCENES) -> list[SceneDiagnosis]:
    """The `count` scenes that went worst and went wrong at all, worst first."""
    scenes: dict[int, list[FrameRecord]] = {}
    for r in records:
        scenes.setdefault(r.scene_id, []).append(r)
    diagnoses = [diagnose(frames) for frames in scenes.values()]
    failed = [d for d in diagnoses if d.problems]
    return sorted(failed, key=lambda d: (d.right_fraction, -d.confident_wrong_frames, d.scene_id))[:count]
