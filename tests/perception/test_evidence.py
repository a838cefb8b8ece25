"""Colour-histogram evidence: what it learns from a silhouette, and the band dilation it learns the background from."""

import cv2
import numpy as np
import pytest

from maris_vision.perception.evidence import EllipticDilation, HistogramEvidence

RED, BLUE, GREEN = (200, 30, 30), (30, 30, 200), (30, 200, 30)


@pytest.mark.parametrize("radius", [1, 2, 3, 7, 25, 40])
def test_band_dilation_equals_opencvs_elliptic_dilation(radius):
    rng = np.random.default_rng(radius)
    mask = (rng.random((150, 210)) < 0.005).astype(np.uint8)
    mask[0, 50], mask[100, -1], mask[-1, 0] = 1, 1, 1  # at the borders, where the two could differ
    ellipse = cv2.getStructuringElement(cv2.MORPH_ELLIPSE, (2 * radius + 1,) * 2)
    np.testing.assert_array_equal(EllipticDilation(radius)(mask), cv2.dilate(mask, ellipse))


def test_histograms_learn_object_and_band_colours_but_not_excluded_pixels():
    image = np.zeros((120, 160, 3), np.uint8)
    image[:] = BLUE
    silhouette = np.zeros((120, 160), np.uint8)
    silhouette[40:80, 50:110] = 1
    image[silhouette > 0] = RED
    image[40:80, 115:125] = GREEN  # in the band, but excluded (the arm)
    excluded = np.zeros((120, 160), bool)
    excluded[:, 112:] = True
    evidence = HistogramEvidence(band_px=10)
    assert np.all(evidence.probability("left", image) == 0.5)  # nothing learned yet
    evidence.update("left", image, silhouette, excluded)
    p = evidence.probability("left", image)
    assert p[60, 80] > 0.95  # the object's colour
    assert p[20, 80] < 0.05  # the band's colour
    assert 0.3 < p[60, 120] < 0.7  # the excluded colour was never seen (only the +1 counts of either histogram)
    assert np.all(evidence.probability("right", image) == 0.5)  # each camera learns on its own


@pytest.mark.parametrize("bins", [2, 16, 32])
def test_colour_bins_are_the_channels_quantised_and_combined(bins):
    rgb = np.random.default_rng(bins).integers(0, 256, (40, 50, 3), dtype=np.uint8)
    q = rgb.astype(np.int64) // (256 // bins)
    expected = (q[..., 0] * bins + q[..., 1]) * bins + q[..., 2]
    np.testing.assert_array_equal(HistogramEvidence(bins=bins)._bin_index(rgb), expected)


def test_histograms_refuse_bins_their_index_cannot_hold():
    with pytest.raises(ValueError, match="power of two"):
        HistogramEvidence(bins=64)
