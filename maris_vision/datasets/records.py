"""One evaluated frame (what `maris eval` keeps per frame, frames.json's rows) and the thresholds its figures use."""

from __future__ import annotations

from dataclasses import dataclass, field

from maris_vision.datasets.metrics import WRONG_ERROR_M, FrameErrors

GRASP_RANGE_M = 1.2  # the grasp-ready figure of the acceptance tables counts frames within this range
CONFIDENT = 0.5  # a frame whose confidence reaches this and whose error exceeds 5 cm is "confident but wrong"
LOCK_FRAMES = 5  # "locked from nothing within 5 frames"


@dataclass
class FrameRecord:
    """One evaluated frame: conditions, ground truth, the method's answer and its errors."""

    scene_id: int
    im_id: int
    obj_id: int
    water: str
    lighting: str
    time_s: float
    distance_m: float
    occlusion: float
    estimated: bool
    state: str
    confidence: float
    time_ms: float
    errors: FrameErrors | None
    T_est: list[list[float]] | None
    cues: dict[str, float] = field(default_factory=dict)  # what the confidence was computed from (`PoseEstimate.cues`)

    @classmethod
    def from_json(cls, row: dict) -> FrameRecord:
        """A record as frames.json stores it."""
        errors = row["errors"]
        return cls(**{**row, "errors": None if errors is None else FrameErrors(**errors)})

    @property
    def right(self) -> bool:
        """Within 5 cm / 5 deg of the truth (a frame without an estimate is not)."""
        return self.errors is not None and self.errors.rbot_success

    @property
    def confident_wrong(self) -> bool:
        """Confidence at or above CONFIDENT while the position is off by more than 5 cm (or there is none)."""
        return self.confidence >= CONFIDENT and not (self.errors is not None and self.errors.translation_m <= WRONG_ERROR_M)
