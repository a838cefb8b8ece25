"""ROI stereo: what the matcher reads on a textureless body, with and without the background blanked."""

import cv2
import numpy as np

from maris_vision.perception.evidence import EvidenceImage
from maris_vision.perception.roi_stereo import RoiStereo, object_only

H, W = 240, 320
BACKGROUND_DISPARITY, DISC_DISPARITY = 18, 30
SEABED = cv2.GaussianBlur(np.random.default_rng(1).random((H, W + 64)).astype(np.float32) * 255, (0, 0), 1.2)
ROWS, COLUMNS = np.mgrid[0:H, 0:W]


def _view(background_shift: int, disc_centre_x: int) -> tuple[np.ndarray, np.ndarray]:
    """A textured seabed with a plain, faintly shaded disc in front; the image and the disc's mask."""
    image = SEABED[:, background_shift : background_shift + W].copy()
    disc = (COLUMNS - disc_centre_x) ** 2 + (ROWS - 120) ** 2 < 50**2
    image[disc] = 110 + 0.4 * (COLUMNS[disc] - disc_centre_x)
    return np.clip(image, 0, 255).astype(np.uint8), disc


def test_blanking_the_background_lets_a_plain_body_keep_its_own_disparity():
    """The seabed's texture claims a plain body's pixels unless only the body's pixels are matched."""
    left, disc_left = _view(0, 200)
    right, disc_right = _view(BACKGROUND_DISPARITY, 200 - DISC_DISPARITY)
    roi, search = (130, 60, 270, 180), (14.0, 34.0)
    interior = cv2.erode(disc_left.astype(np.uint8), np.ones((9, 9), np.uint8)).astype(bool)[60:180, 130:270]
    stereo = RoiStereo()

    def share_right(disparity: np.ndarray) -> float:
        return float(np.mean(np.abs(disparity[interior] - DISC_DISPARITY) < 1.0))  # NaN counts as wrong

    evidence = {side: EvidenceImage.of(mask[40:200, 100:300].astype(np.float32), (100, 40, 300, 200), None)
                for side, mask in (("left", disc_left), ("right", disc_right))}  # fmt: skip
    whole = (0, 0, W, H)
    blanked = stereo.compute(object_only(left, evidence["left"], whole), object_only(right, evidence["right"], whole), roi, search)
    assert share_right(stereo.compute(left, right, roi, search).disparity) < 0.8  # the failure this guards against
    assert share_right(blanked.disparity) > 0.95


def test_object_only_blanks_outside_the_evidence_and_its_roi():
    """Pixels the evidence calls object keep their value; the rest of the crop, inside its ROI or not, is black."""
    grey = np.full((10, 20), 200, np.uint8)
    probability = np.zeros((4, 6), np.float32)
    probability[1:3, 2:5] = 0.9
    evidence = EvidenceImage.of(probability, (8, 3, 14, 7), None)
    out = object_only(grey, evidence, (5, 1, 25, 11))  # the crop starts at column 5, row 1
    assert out.sum() == 200 * 6
    assert np.all(out[3:5, 5:8] == 200)
