"""Region modality: where along each contour normal the object's probability steps from inside to outside.

As in RBGT/SRT3D (Stoiber et al.), a correspondence line runs through each projected contour point
along its outward normal. The pixel-wise object probability p (from the segmentation network or
colour histograms) is sampled along it, and a smoothed step (tanh, slope `slope_px`) is slid over
the samples: the posterior over the step's offset d, from prod_j [h(s_j - d) p_j + (1 - h)(1 - p_j)],
gives the contour's displacement (its mean) and an uncertainty (its variance) that weights the
line. Masked pixels (the arm) carry p = 0.5 and so no evidence; lines mostly masked are dropped.

Where the object crosses the image border its outline is cut, not ended: it may go on outside, and
a line whose samples inside the image are all object says only that the edge lies somewhere beyond
them. Fitted as if the outside samples were merely uninformative, its step would pin the outline at
the border with a confident variance. So a line's posterior is judged on the edge offsets the image
can test: a line whose edge may well lie off the image is dropped (M3T drops every line that leaves
the image; that also loses the edges seen just inside the border), the others are fitted over the
offsets in view.

A thin part (a wheel's rim, a spoke, the gap between two spokes) is crossed by a coarse line from
edge to edge: a single step fits neither edge, and the line pulls the outline into the part. So a
line whose contour point has a short run of silhouette inside it or of background outside it (the
contour's runs, measured on the silhouette at the pose) slides that profile instead of a step: the
part's far edge, and the next part beyond the gap, move with the near one (docs/decisions.md:
"Lines across thin parts").
"""

from __future__ import annotations

from dataclasses import dataclass

import cv2
import numpy as np
from numpy.typing import NDArray

from maris_vision.perception.body import projection
from maris_vision.perception.evidence import UNINFORMATIVE, EvidenceImage
from maris_vision.perception.modalities.base import Iteration, Measurements, Modality, NormalEquations, twist_rows

_SMALLEST_LIKELIHOOD = 10 * float(np.finfo(np.float32).tiny)  # a line's likelihood stays a normal float32 (the defaults: 0.02**21 = 2e-36)


@dataclass(frozen=True)
class RegionParams:
    """Line sampling and the step model (pixels)."""

    samples: int = 21  # per correspondence line (odd)
    offset_margin: int = 3  # samples at each end the step's offset may not enter
    slope_px: float = 0.7
    probability_clip: float = 0.02  # no pixel is ever certain: bounds one pixel's vote
    variance_floor_px2: float = 0.25
    max_masked_fraction: float = 0.4
    # A line is dropped when its posterior puts more than this share on edge offsets off the image:
    # the edge may lie anywhere beyond the border (docs/decisions.md: "Lines at the image border").
    max_unseen_share: float = 0.1
    # Robust (Huber) weights: a line whose edge lies farther than this many samples from the contour
    # counts as if it lay there. What no pose can explain (an arm's shadow the network calls
    # background, a notch the mask's margin leaves) would otherwise pull like any other edge.
    huber_samples: float = 2.0
    # Where the evidence puts an edge relative to the true one (px, outward positive), for evidence
    # that does not state its own (`EvidenceImage.edge_bias_px`): the network segments slightly thin.
    # Left uncorrected, it reads as scale, i.e. depth (docs/decisions.md: "Evidence edge biases").
    edge_bias_px: float = -0.35


@dataclass(frozen=True)
class LineFit:
    """Per contour point: the estimated displacement of the edge along the normal and its variance (px)."""

    index: NDArray[np.int64]  # contour points with a usable line
    displacement: NDArray[np.float64]
    variance: NDArray[np.float64]


class RegionModality(Modality):
    """Correspondence lines on one camera's evidence (`side`, rectified projection `P`, image `size` (w, h)), and their normal equations."""

    def __init__(self, side: str, P: NDArray[np.float64], size: tuple[int, int], params: RegionParams = RegionParams()):
        if params.probability_clip**params.samples < _SMALLEST_LIKELIHOOD:
            raise ValueError(f"a line's likelihood would underflow float32: probability_clip {params.probability_clip} "
                             f"to the power of {params.samples} samples is below {_SMALLEST_LIKELIHOOD:.0e}")  # fmt: skip
        self.side, self.P, self.size, self.params = side, P, size, params
        n = params.samples
        self._steps = np.arange(n) - (n - 1) / 2.0
        self._offsets = np.arange(params.offset_margin, n - params.offset_margin)
        self._step_models: dict[float, NDArray[np.float32]] = {}

    def fit_lines(self, uv: NDArray[np.float64], normals: NDArray[np.float64], evidence: EvidenceImage, step_px: float,
                  runs_px: tuple[NDArray[np.float64], NDArray[np.float64]] | None = None) -> LineFit:  # fmt: skip
        """Fit the step (or a thin part's profile) on the lines through `uv` along `normals`, samples `step_px` apart.

        `runs_px`: per line, how far the silhouette stays inside along the inward normal and outside
        along the outward one (`Contour.inside_run_px`, `outside_run_px`); a line with a short run is
        fitted with that profile instead of a step."""
        p = self.params
        if len(uv) == 0:  # the body projects outside the image: no lines
            return LineFit(np.zeros(0, np.int64), np.zeros(0), np.zeros(0))
        along = self._steps * step_px  # each sample's distance from the contour point
        u = uv[:, :1] + along * normals[:, :1]
        v = uv[:, 1:] + along * normals[:, 1:]
        w, h_img = self.size
        on_image = (u >= 0.0) & (u <= w - 1.0) & (v >= 0.0) & (v <= h_img - 1.0)  # (lines, samples), pixel centres
        mapx, mapy = (u - evidence.x0).astype(np.float32), (v - evidence.y0).astype(np.float32)
        # A sample off the image, or off the evidence's region of interest, counts as masked; off the
        # image it reads p = 0.5 (no vote), and the edge offsets there are judged below.
        prob = cv2.remap(evidence.probability, mapx, mapy, cv2.INTER_LINEAR, borderMode=cv2.BORDER_CONSTANT, borderValue=UNINFORMATIVE)
        masked = cv2.remap(evidence.masked, mapx, mapy, cv2.INTER_NEAREST, borderMode=cv2.BORDER_CONSTANT, borderValue=1.0)
        prob[~on_image] = UNINFORMATIVE
        centre = (p.samples - 1) // 2
        usable = on_image[:, centre] & (masked.mean(axis=1) <= p.max_masked_fraction)
        prob = np.clip(prob[usable], p.probability_clip, 1.0 - p.probability_clip)
        h = self._step_model(step_px)
        # The (lines x samples x offsets) likelihoods are the modality's largest cost, so float32 and
        # their product taken directly, without logarithms: every factor lies between p and 1 - p, so
        # (up to rounding) at least `probability_clip`, and the product cannot underflow (checked at
        # construction; docs/decisions.md: "Line fits in float32, without logarithms").
        thin = np.zeros(len(prob), bool)
        if runs_px is not None:
            inside, outside = (r[usable] / step_px for r in runs_px)
            thin = np.minimum(inside, outside) < self._reach(step_px)
        likelihood = np.empty((len(prob), len(self._offsets)))
        if not thin.all():
            likelihood[~thin] = _line_likelihood(prob[~thin], h[None])
        if thin.any():
            likelihood[thin] = _line_likelihood(prob[thin], self._profile_model(step_px, inside[thin], outside[thin]))
        # An edge offset off the image is one the samples cannot test: where the posterior puts much of
        # its mass there, the line says only that the edge lies somewhere beyond the border (the object's
        # outline is cut there, not ended) and is dropped; otherwise its fit is over the offsets in view.
        seen = on_image[usable][:, self._offsets]
        posterior = likelihood / likelihood.sum(axis=1, keepdims=True)
        in_view = (posterior * ~seen).sum(axis=1) <= p.max_unseen_share
        posterior = posterior[in_view] * seen[in_view]
        posterior /= posterior.sum(axis=1, keepdims=True)
        d = self._steps[self._offsets] * step_px
        mean = posterior @ d
        variance = posterior @ d**2 - mean**2 + p.variance_floor_px2
        bias = p.edge_bias_px if evidence.edge_bias_px is None else evidence.edge_bias_px
        return LineFit(np.flatnonzero(usable)[in_view], mean - bias, variance)

    def _step_model(self, step_px: float) -> NDArray[np.float32]:
        """h[sample, offset]: the smoothed step's object probability share at each sample for each edge offset."""
        h = self._step_models.get(step_px)
        if h is None:
            h = _before_step(self._steps[:, None] - self._steps[self._offsets][None, :], self._slope(step_px)).astype(np.float32)
            self._step_models[step_px] = h
        return h

    def _slope(self, step_px: float) -> float:
        """The smoothed step's slope in samples: a coarse line cannot place the edge finer than a sample."""
        return max(self.params.slope_px / step_px, 0.5)

    def _reach(self, step_px: float) -> float:
        """The run (in samples) from which a line keeps the step: the line's half length from its contour
        point, and the smoothed step's tail (a far edge beyond it matters only at large offsets)."""
        return float(self._steps[-1]) + 2.0 * self._slope(step_px)

    def _profile_model(self, step_px: float, inside: NDArray[np.float64], outside: NDArray[np.float64]) -> NDArray[np.float32]:
        """h[line, sample, offset] for lines whose silhouette is `inside` samples thick behind the edge and
        `outside` samples wide in front of it: object from the far edge to the edge, background to the next part."""
        slope = self._slope(step_px)
        y = (self._steps[:, None] - self._steps[self._offsets][None, :])[None]  # sample's position past the edge
        a, b = inside[:, None, None], outside[:, None, None]  # infinite: no far edge
        h = _before_step(y, slope) - _before_step(y + a, slope) + 1.0 - _before_step(y - b, slope)
        return np.clip(h, 0.0, 1.0).astype(np.float32)

    def equations(self, T_rect_obj: NDArray[np.float64], measurements: Measurements, iteration: Iteration) -> NormalEquations:
        """Normal equations that move each contour point of this camera, projected at T_rect_obj, onto its line's edge."""
        P, contour = self.P, iteration.contours[self.side]
        R, t = T_rect_obj[:3, :3], T_rect_obj[:3, 3]
        X = contour.points_obj @ R.T + t
        uv = projection(P, X)
        runs = (contour.inside_run_px, contour.outside_run_px)
        lines = self.fit_lines(uv, contour.normals_uv, measurements.evidence[self.side], iteration.step_px, runs)
        if len(lines.index) == 0:
            return NormalEquations.zero()
        i = lines.index
        n, Z, ez = contour.normals_uv[i], X[i, 2:3], np.array([0.0, 0.0, 1.0])
        # d(n . uv)/dX for the rectified pinhole u = (P0 . X + P03) / Z, v = (P1 . X) / Z.
        grad = (n[:, :1] * (P[0, :3] - uv[i, :1] * ez) + n[:, 1:] * (P[1, :3] - uv[i, 1:] * ez)) / Z
        J = twist_rows(contour.points_obj[i], grad @ R)
        w = 1.0 / lines.variance
        if self.params.huber_samples > 0:
            step_px = iteration.step_px
            w = w * np.minimum(1.0, self.params.huber_samples * step_px / np.maximum(np.abs(lines.displacement), 1e-9))
        return NormalEquations.from_rows(J, lines.displacement, w)


def region_modalities(projections: dict[str, NDArray[np.float64]], size: tuple[int, int], params: RegionParams = RegionParams()) -> list[RegionModality]:
    """One region modality per rectified camera (side -> 3x4 P) of images `size` (w, h)."""
    return [RegionModality(side, P, size, params) for side, P in projections.items()]


def _line_likelihood(prob: NDArray[np.float32], model: NDArray[np.float32]) -> NDArray[np.float32]:
    """(lines, offsets): each line's likelihood of its samples' probabilities `prob` (lines, samples) for every
    edge offset, given `model`, the object share of each sample per offset ((1 or lines), samples, offsets)."""
    like = (2.0 * prob - 1.0)[:, :, None] * model
    like += (1.0 - prob)[:, :, None]
    return _product_over_samples(like)


def _product_over_samples(like: NDArray[np.float32]) -> NDArray[np.float32]:
    """(lines, samples, offsets) -> (lines, offsets): the product over the samples.

    One in-place multiply per sample: nearly twice as fast as `prod(axis=1)` here, which strides across the samples."""
    product = like[:, 0].copy()
    for sample in range(1, like.shape[1]):
        product *= like[:, sample]
    return product


def _before_step(x: NDArray[np.float64], slope: float) -> NDArray[np.float64]:
    """The smoothed step (slope in samples): 1 well before x = 0, 0 well after it, 0.5 at it; exact at +-inf."""
    return 0.5 - 0.5 * np.tanh(x / (2.0 * slope))
