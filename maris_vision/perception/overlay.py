"""Drawing what the tracker concluded over a rectified image: the model's outline and the arm mask."""

from __future__ import annotations

import cv2
import numpy as np
from numpy.typing import NDArray

from maris_vision.perception.body import Body

ARM_TINT = np.array([40, 90, 255])
CONFIDENT = (60, 220, 60)
UNSURE = (255, 150, 0)


def tint_mask(image: NDArray[np.uint8], mask: NDArray[np.bool_], colour: NDArray = ARM_TINT) -> None:
    """Tint the masked pixels of an RGB image in place."""
    image[mask] = (0.6 * image[mask] + 0.4 * colour).astype(np.uint8)


def draw_outline(image: NDArray[np.uint8], body: Body, T_rect_obj: NDArray[np.float64], P: NDArray[np.float64], colour, thickness: int) -> None:
    """Draw the outer outline of the body's silhouette at a pose, in place."""
    h, w = image.shape[:2]
    silhouette = body.silhouette(T_rect_obj, P, (w, h))
    contours, _ = cv2.findContours(silhouette, cv2.RETR_EXTERNAL, cv2.CHAIN_APPROX_NONE)
    cv2.drawContours(image, contours, -1, colour, thickness, cv2.LINE_AA)


def estimate_colour(state: str, confidence: float) -> tuple[int, int, int]:
    """Green for a confident pose (tracked, or held in the hand), orange otherwise."""
    return CONFIDENT if state in ("tracking", "held") and confidence >= 0.5 else UNSURE
