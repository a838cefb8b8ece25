"""One stereo frame as the tracker's parts read it: the rectified pair, the arm masks, and the object
evidence and ROI stereo drawn from them on demand."""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from maris_vision.perception.evidence import Evidence, EvidenceImage
from maris_vision.perception.preprocess import Preprocessor
from maris_vision.perception.roi import Roi, RoiGeometry, covering
from maris_vision.perception.roi_stereo import DisparityImage, ObjectStereo


class FrameView:
    """A frame's rectified images (whole or regions) and arm masks (None: nothing masked)."""

    def __init__(self, rectified: dict[str, NDArray[np.uint8]], masks: dict[str, NDArray[np.bool_]] | None,
                 geometry: RoiGeometry, stereo: ObjectStereo | None, preprocessor: Preprocessor | None = None):  # fmt: skip
        """`stereo` None: no depth from this frame; `preprocessor` runs on each ROI before the evidence reads it."""
        self.rectified, self.masks = rectified, masks
        self.geometry, self.stereo, self.preprocessor = geometry, stereo, preprocessor

    def evidence(self, rois: dict[str, Roi], provider: Evidence) -> dict[str, EvidenceImage]:
        """Object probability of each camera's ROI from `provider`, arm pixels masked."""
        return {side: EvidenceImage.of(self.probability(side, roi, provider), roi, None if self.masks is None else self.masks[side],
                                       provider.edge_bias_px) for side, roi in rois.items()}  # fmt: skip

    def probability(self, side: str, roi: Roi, provider: Evidence) -> NDArray[np.float32]:
        """Object probability of one camera's ROI from `provider`, the ROI preprocessed first if the view says so."""
        image = self.rectified[side]
        if self.preprocessor is not None:
            image = image.copy()
            x0, y0, x1, y1 = roi
            image[y0:y1, x0:x1] = self.preprocessor(np.ascontiguousarray(image[y0:y1, x0:x1]))
        return provider.probability(side, image, roi)

    def disparity(self, evidence: dict[str, EvidenceImage], roi: Roi, span: tuple[float, float]) -> DisparityImage | None:
        """The stereo of the left ROI's object pixels over a depth span (None without stereo)."""
        if self.stereo is None:
            return None
        return self.stereo.disparity(self.rectified, self.masks, evidence, roi, span)

    def disparity_of_poses(self, poses: list[NDArray[np.float64]], evidence: dict[str, EvidenceImage]) -> DisparityImage | None:
        """One disparity image covering every pose's left ROI and depth span (None without stereo)."""
        P = self.geometry.projections["left"]
        roi = covering(self.geometry.roi(T, P) for T in poses)
        return self.disparity(evidence, roi, self.geometry.depth_span_of(poses))
