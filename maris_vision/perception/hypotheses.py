"""Competing pose hypotheses: which poses differ, the few best distinct ones, and how decisively one wins.

An elongated or lathe-turned body's outline fits more than one pose nearly as well: its long axis
turned end over end (the same line, the ends swapped) and its axis tilted the other way in depth
(the same image direction, mirrored about the plane square to the line of sight). In haze the
outline cannot tell them apart; the stereo and a closer look at the silhouette can. The detector
keeps the few best distinct hypotheses and lets their scores decide, and the tracker's confidence
says how decisively they did (docs/decisions.md: "Competing hypotheses").
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from maris_vision.geometry import make_T, rotation_about_axis
from maris_vision.objects.model import symmetry_transforms
from maris_vision.perception.body import Body
from maris_vision.perception.optimizer import Refinement
from maris_vision.perception.quality import ramp


@dataclass(frozen=True)
class Hypothesis:
    """A refined pose and its detection score (silhouette IoU scaled by the stereo's agreement)."""

    refinement: Refinement
    score: float


class PoseDistance:
    """How far apart two poses of a body are, its symmetries discounted: the largest move of a hull vertex (m)."""

    def __init__(self, body: Body, spin_steps: int = 36, points: int = 48):
        """`points`: how many hull vertices to measure with (every k-th: the distance is needed to centimetres only)."""
        self._points = body.hull_vertices[:: max(1, len(body.hull_vertices) // points)]
        self._symmetries = np.stack(symmetry_transforms(body.model, spin_steps))  # (K, 4, 4)

    def __call__(self, T_a: NDArray[np.float64], T_b: NDArray[np.float64]) -> float:
        """min over the symmetries S of max |T_a S p - T_b p| over the hull vertices p."""
        at_b = self._points @ T_b[:3, :3].T + T_b[:3, 3]
        moved = T_a @ self._symmetries  # (K, 4, 4)
        at_a = np.einsum("kij,nj->kni", moved[:, :3, :3], self._points) + moved[:, None, :3, 3]
        return float(np.min(np.max(np.linalg.norm(at_a - at_b, axis=2), axis=1)))


def half_turns(body: Body, T_rect_obj: NDArray[np.float64]) -> list[NDArray[np.float64]]:
    """The pose turned a half turn about each of the body's principal axes through its centre: the twins an outline
    fits nearly as well (end over end, upside down, both)."""
    R, t = T_rect_obj[:3, :3], T_rect_obj[:3, 3]
    centre = R @ body.centre + t
    turned = []
    for axis in body.principal_axes:
        R_turned = R @ rotation_about_axis(axis, np.pi)
        turned.append(make_T(R_turned, centre - R_turned @ body.centre))
    return turned


def ranked(hypotheses: list[Hypothesis], keep: int, distinct) -> list[Hypothesis]:
    """The best `keep` hypotheses by score, best first, each `distinct(T_a, T_b)` from every better one kept."""
    kept: list[Hypothesis] = []
    for h in sorted(hypotheses, key=lambda h: -h.score):
        if len(kept) == keep:
            break
        if all(distinct(h.refinement.T_rect_obj, k.refinement.T_rect_obj) for k in kept):
            kept.append(h)
    return kept


def decisiveness(best: float, rival: float | None, tie_margin: float) -> float:
    """In [0, 1]: how clearly the best score beats its best distinct rival's; 0 on a tie, 1 from `tie_margin` up (or without a rival)."""
    if rival is None:
        return 1.0
    return ramp(best - rival, 0.0, tie_margin)
