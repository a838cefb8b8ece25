"""Per-pixel object evidence for the region modality: the segmentation network, or colour histograms.

`SegnetEvidence` asks the learned network (it needs no history). `HistogramEvidence` is the
classical RBGT alternative and the tracker's `--no-segnet` ablation: foreground and background
colour histograms learned from the pixels inside and around the silhouette of the previous
estimate, so it only works once a pose is known.
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from dataclasses import dataclass
from pathlib import Path

import cv2
import numpy as np
from numpy.typing import NDArray

from maris_vision.perception.roi import Roi

UNINFORMATIVE = 0.5  # the probability of a pixel that says nothing: masked (the arm) or outside the image


@dataclass(frozen=True)
class EvidenceImage:
    """Object probability of one rectified image's region of interest; masked pixels set to 0.5."""

    probability: NDArray[np.float32]  # (h, w) of the ROI
    x0: int
    y0: int
    masked: NDArray[np.float32]  # (h, w): 1 where the arm mask excludes the pixel
    # Where this evidence puts an edge relative to the true one (px, outward positive), if its
    # provider measured it; None: the region modality's default (`RegionParams.edge_bias_px`).
    edge_bias_px: float | None = None

    @classmethod
    def of(cls, probability: NDArray[np.float32], roi: Roi, arm: NDArray[np.bool_] | None,
           edge_bias_px: float | None = None):  # fmt: skip
        """Evidence from a ROI's probability and the full image's arm mask (None: nothing masked)."""
        x0, y0, x1, y1 = roi
        p = np.array(probability, np.float32)  # a copy: the caller's array stays as it was
        if arm is None:
            return cls(p, x0, y0, np.zeros(p.shape, np.float32), edge_bias_px)
        excluded = np.asarray(arm[y0:y1, x0:x1], dtype=bool)
        p[excluded] = UNINFORMATIVE
        return cls(p, x0, y0, excluded.astype(np.float32), edge_bias_px)


class Evidence(ABC):
    """Object probability of a rectified image's region of interest."""

    needs_pose: bool = False  # True: only usable once `update` has seen an estimate
    # Where this evidence puts the object's edge relative to the true one (px, outward positive);
    # None: the region modality's default (docs/decisions.md: "Evidence edge biases").
    edge_bias_px: float | None = None
    context_px: int = 0  # how far beyond the silhouette's box `update` reads the image

    @abstractmethod
    def probability(self, side: str, rgb: NDArray[np.uint8], roi: Roi | None = None) -> NDArray[np.float32]:
        """Object probability in [0, 1] of camera `side`'s image over `roi` (whole image if None), full resolution."""

    def update(self, side: str, rgb: NDArray[np.uint8], silhouette: NDArray[np.uint8], excluded: NDArray[np.bool_] | None) -> None:
        """Learn from the silhouette of an accepted estimate (pixels in `excluded` are ignored)."""

    def reset(self) -> None:
        """Forget what `update` learned."""


class SegnetEvidence(Evidence):
    """The compact segmentation network's object channel."""

    edge_bias_px = -0.41  # it segments slightly thin (half-resolution output, upsampled; docs/decisions.md: "Evidence edge biases")

    def __init__(self, weights: str | Path | None = None):
        from maris_vision.perception.segnet import ObjectSegmenter  # torch loads only when the network is used

        self.segmenter = ObjectSegmenter(weights)
        # The first inference of each input shape is slow (allocation, kernel selection): pay it here,
        # not in the first frame's initialisation.
        blank = np.zeros((480, 640, 3), np.uint8)
        self.segmenter.probability(blank)
        self.segmenter.probability(blank, (0, 0, 64, 64))

    def probability(self, side: str, rgb: NDArray[np.uint8], roi: Roi | None = None) -> NDArray[np.float32]:
        """The network's object probability (the same network for both cameras)."""
        return self.segmenter.probability(rgb, roi)


class HistogramEvidence(Evidence):
    """Colour-histogram posteriors p_f / (p_f + p_b), per camera, blended over frames (RBGT)."""

    needs_pose = True
    # Fat at the true poses (edge pixels mix the colours, the water's haze spreads the object's), but
    # tracked, the histograms learn from the estimated silhouette (docs/decisions.md: "Evidence edge biases").
    edge_bias_px = 0.0

    def __init__(self, bins: int = 16, band_px: int = 25, learning_rate: float = 0.3):
        if bins not in (2, 4, 8, 16, 32):
            raise ValueError(f"histogram bins per channel must be a power of two up to 32, got {bins}")
        self.bins, self.band_px, self.rate = bins, band_px, learning_rate
        self._bits = int(np.log2(bins))
        self._shift = 8 - self._bits
        self._band = EllipticDilation(band_px)
        self._posterior: dict[str, NDArray[np.float32]] = {}

    @property
    def context_px(self) -> int:
        """`update` reads the band around the silhouette."""
        return self.band_px

    def probability(self, side: str, rgb: NDArray[np.uint8], roi: Roi | None = None) -> NDArray[np.float32]:
        """Posterior of that camera's histograms; 0.5 everywhere before any update."""
        x0, y0, x1, y1 = roi or (0, 0, rgb.shape[1], rgb.shape[0])
        posterior = self._posterior.get(side)
        if posterior is None:
            return np.full((y1 - y0, x1 - x0), 0.5, np.float32)
        return np.take(posterior, self._bin_index(rgb[y0:y1, x0:x1]))

    def update(self, side: str, rgb: NDArray[np.uint8], silhouette: NDArray[np.uint8], excluded: NDArray[np.bool_] | None) -> None:
        """Foreground from inside the silhouette, background from a band around it (both within its box)."""
        if cv2.countNonZero(silhouette) < 50:
            return
        h, w = silhouette.shape
        b = self.band_px
        left, top, width, height = cv2.boundingRect(silhouette)
        y0, y1, x0, x1 = max(0, top - b), min(h, top + height + b), max(0, left - b), min(w, left + width + b)
        sil = silhouette[y0:y1, x0:x1]
        band = self._band(sil).astype(bool) & ~sil.astype(bool)
        inside = sil.astype(bool)
        if excluded is not None:
            band &= ~excluded[y0:y1, x0:x1]
            inside &= ~excluded[y0:y1, x0:x1]
        if inside.sum() < 50 or band.sum() < 50:
            return
        index = self._bin_index(rgb[y0:y1, x0:x1])
        n = self.bins**3
        fg = np.bincount(index[inside], minlength=n).astype(np.float32) + 1.0
        bg = np.bincount(index[band], minlength=n).astype(np.float32) + 1.0
        fg /= fg.sum()
        bg /= bg.sum()
        posterior = fg / (fg + bg)
        old = self._posterior.get(side)
        self._posterior[side] = posterior if old is None else (1 - self.rate) * old + self.rate * posterior

    def reset(self) -> None:
        """Forget both cameras' histograms."""
        self._posterior.clear()

    def _bin_index(self, rgb: NDArray[np.uint8]) -> NDArray[np.uint16]:
        """Each pixel's colour bin, its channels' top bits side by side (bins**3 <= 2**15: uint16, the fastest)."""
        q = rgb >> self._shift
        index = q[..., 0].astype(np.uint16) << (2 * self._bits)
        index |= q[..., 1].astype(np.uint16) << self._bits
        index |= q[..., 2]
        return index


class EllipticDilation:
    """Binary dilation by OpenCV's elliptic structuring element of a radius, exact, in a few thin passes.

    The ellipse's rows are centred segments whose widths shrink away from the middle row, so it is
    the union of centred rectangles w_k x h_k (for each width w_k that occurs, the rows at least that
    wide), with h_k shrinking as w_k grows. Dilating by each and taking the maximum is exact but
    costs the sum of all their sides per pixel; chaining them, the widths grow from one rectangle to
    the next and the heights are shared (dilating by a then b rows is dilating by a + b - 1), which
    costs about one width and one height: a quarter of the time of OpenCV's dilation by the ellipse.
    """

    def __init__(self, radius: int):
        ellipse = cv2.getStructuringElement(cv2.MORPH_ELLIPSE, (2 * radius + 1,) * 2)
        row_widths = ellipse.sum(axis=1)
        widths = [int(w) for w in np.unique(row_widths)]  # narrowest (tallest rectangle) first
        heights = [int(np.count_nonzero(row_widths >= w)) for w in widths]
        self._first = _line(widths[0], 1)
        self._steps = [(_line(wider - w + 1, 1), _line(1, h - lower + 1)) for w, wider, h, lower in zip(widths, widths[1:], heights, heights[1:])]
        self._last = _line(1, heights[-1])

    def __call__(self, mask: NDArray[np.uint8]) -> NDArray[np.uint8]:
        """`mask` dilated by the ellipse (pixels beyond the image border count as empty)."""
        wide = cv2.dilate(mask, self._first)  # the narrowest rectangle's width
        tall = wide  # dilated by the current rectangle's height, `tall` would be the union of the rectangles so far
        for widen, lengthen in self._steps:
            wide = cv2.dilate(wide, widen)
            tall = np.maximum(cv2.dilate(tall, lengthen), wide)
        return cv2.dilate(tall, self._last)


def _line(width: int, height: int) -> NDArray[np.uint8]:
    """A centred rectangular structuring element (odd sides)."""
    return cv2.getStructuringElement(cv2.MORPH_RECT, (width, height))


class FusedEvidence(Evidence):
    """The network and the colour histograms as independent votes: their log-odds add (naive Bayes, prior 0.5).

    The network finds the object anywhere and knows what an arm looks like; the histograms, learned
    from this object in this water over the last frames, place its edges at full resolution. Before
    the histograms have seen an estimate their vote is 0.5 and the network decides alone.
    """

    # The two biases nearly cancel; tracked, the histograms learn from the estimated silhouette, not the
    # true one (docs/decisions.md: "Evidence edge biases").
    edge_bias_px = -0.15

    def __init__(self, segnet: SegnetEvidence, histograms: HistogramEvidence | None = None, clip: float = 0.02):
        self.segnet, self.histograms, self.clip = segnet, histograms or HistogramEvidence(), clip

    @property
    def context_px(self) -> int:
        """What the histograms' `update` reads."""
        return self.histograms.context_px

    def probability(self, side: str, rgb: NDArray[np.uint8], roi: Roi | None = None) -> NDArray[np.float32]:
        """sigmoid(logit(p_network) + logit(p_histograms))."""
        a = np.clip(self.segnet.probability(side, rgb, roi), self.clip, 1 - self.clip)
        b = np.clip(self.histograms.probability(side, rgb, roi), self.clip, 1 - self.clip)
        odds = (a / (1 - a)) * (b / (1 - b))
        return (odds / (1 + odds)).astype(np.float32, copy=False)

    def update(self, side: str, rgb: NDArray[np.uint8], silhouette: NDArray[np.uint8], excluded: NDArray[np.bool_] | None) -> None:
        """The histograms learn; the network does not."""
        self.histograms.update(side, rgb, silhouette, excluded)

    def reset(self) -> None:
        """Forget the histograms."""
        self.histograms.reset()


class CoreEvidence(Evidence):
    """Another evidence with its object level raised: probability `level` maps to 0.5 (piecewise linear).

    The network sometimes spreads a weaker object probability over the lit seabed next to the object
    (turbid water, moving light). At the usual 0.5 level the object's blob and that bleed merge;
    at a higher level only the confident core remains, which detection can lock onto.
    """

    def __init__(self, evidence: Evidence, level: float):
        if not 0.0 < level < 1.0:
            raise ValueError(f"evidence level must be in (0, 1), got {level}")
        self.evidence, self.level = evidence, level
        self.edge_bias_px = evidence.edge_bias_px

    def probability(self, side: str, rgb: NDArray[np.uint8], roi: Roi | None = None) -> NDArray[np.float32]:
        """The wrapped probability, rescaled so that `level` becomes 0.5."""
        return raise_level(self.evidence.probability(side, rgb, roi), self.level)


def raise_level(probability: NDArray[np.float32], level: float) -> NDArray[np.float32]:
    """Piecewise-linear map of [0, level, 1] onto [0, 0.5, 1] (identity for level 0.5)."""
    p = np.asarray(probability, np.float32)
    return np.where(p < level, 0.5 * p / level, 0.5 + 0.5 * (p - level) / (1.0 - level)).astype(np.float32)
