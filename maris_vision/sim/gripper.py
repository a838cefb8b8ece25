"""Grasp targets for the 3-finger gripper: finger servo set-points for an object under the palm.

A small geometric grasp planner. The hand is read from the robot MJCF (finger bases, segment lengths,
pads, joint ranges), so the plan follows the model. Everything is in the link7 (palm) frame: z out of
the palm, finger a on +x, fingers b and c side by side on -x at +-y, each finger closing in its
own plane about its local -y axis (finger a closes between b and c: the fingers interlace).

Two grasps:

* power grasp of a cylinder lying along y (`power_grasp_targets`): the cylinder sits as close to the
  palm as lets every finger wrap it (proximal first, then the distal curling onto its far side);
  a thin cylinder (at most `PINCH_MAX_DIAMETER`) has no far side to wrap, so it is pinched between
  the distal pads, held parallel, further from the palm;
* precision (tripod) grasp of a small sphere or cube (`precision_grasp_targets`): pinched between the
  three distal pads near the fingertips, finger a opposing b and c.

Each finger is swept kinematically to the angle at which it first meets the object; the servo is then
asked for a little more (`SQUEEZE_*`). Servo stiffness times that overshoot is the grip preload, kept
below the actuator force limit so the servo still has stiffness left to resist a disturbance.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from functools import lru_cache
from pathlib import Path

import mujoco
import numpy as np
from numpy.typing import NDArray

from maris_vision.paths import UVMS_XML

FINGERS = ("a", "b", "c")
PINCH_MAX_DIAMETER = 0.04  # m: thinner cylinders are pinched between the distal pads
PALM_GAP = 0.005  # m: power grasp, the closest the cylinder comes to the palm face
WRAP_J2 = 0.9  # rad: power grasp, every distal must meet the cylinder by this angle
PAD_FRACTION = 0.6  # pinch and tripod: the object centre this far along the distal segment
# Overshoot past first contact (rad) for fingers b and c; with the 150 N m/rad servos (render/uvms.xml)
# 0.08 rad is a 12 N m preload, a third of the proximal's 42 N m limit (finger a: twice, see below).
SQUEEZE_WRAP = (0.08, 0.06)  # power wrap (proximal, distal)
SQUEEZE_PINCH = 0.08  # thin-cylinder pinch, proximal (the distal is held parallel)
SQUEEZE_PRECISION = 0.03  # tripod, proximal: a light grip for a small object
# Finger a opposes b and c together: it is asked for twice their overshoot, so the preloads balance
# and the object stays where it was planned instead of being pushed onto finger a.
SQUEEZE_SHARE = {"a": 2.0, "b": 1.0, "c": 1.0}
OPEN_MARGIN = 0.45  # rad: the pre-shape is this far open of first contact
_STEP = 0.002  # rad, sweep resolution

# Signed distance (m) from points (..., 3) in the palm frame to the object, given its centre's z.
Gap = Callable[[NDArray[np.float64], float], NDArray[np.float64]]


@dataclass(frozen=True)
class Segment:
    """A finger segment: capsule radius and length, inner pad (offset from the axis, half-width, span)."""

    length: float
    radius: float
    pad_offset: float
    pad_half_width: float
    pad_span: tuple[float, float]

    def surface(self, origin, u, n, lateral) -> NDArray[np.float64]:
        """Points on the inner side: a grid over the pad face and the capsule's inner line, (..., k, 3)."""
        t = np.linspace(*self.pad_span, 25)
        w = np.linspace(-self.pad_half_width, self.pad_half_width, 5)
        pad = (origin[..., None, None, :] + t[:, None, None] * u[..., None, None, :]
               + w[None, :, None] * lateral + self.pad_offset * n[..., None, None, :])  # fmt: skip
        pad = pad.reshape(*pad.shape[:-3], -1, 3)
        s = np.linspace(0.0, self.length, 25)[:, None]
        line = origin[..., None, :] + s * u[..., None, :] + self.radius * n[..., None, :]
        return np.concatenate([pad, line], axis=-2)


@dataclass(frozen=True)
class Finger:
    """One finger in the palm frame: base, closing plane, segments and joint ranges."""

    name: str
    base: NDArray[np.float64]
    R: NDArray[np.float64]  # palm <- proximal body rotation at zero joint angles
    proximal: Segment
    distal: Segment
    j1_range: tuple[float, float]
    j2_range: tuple[float, float]

    def _axes(self, q):
        # Rotation by q about the local -y axis: z -> (-sin q, 0, cos q), inner side -x -> -(cos q, 0, sin q).
        zero = np.zeros_like(q)
        u = np.stack([-np.sin(q), zero, np.cos(q)], -1) @ self.R.T
        n = -np.stack([np.cos(q), zero, np.sin(q)], -1) @ self.R.T
        return u, n

    def surface(self, j1, j2, distal_only: bool = False) -> NDArray[np.float64]:
        """Inner-side points of the finger at joint angles (j1, j2), shape (len, k, 3)."""
        j1, j2 = np.broadcast_arrays(np.atleast_1d(np.asarray(j1, float)), np.atleast_1d(np.asarray(j2, float)))
        lateral = self.R[:, 1]
        u1, n1 = self._axes(j1)
        u2, n2 = self._axes(j1 + j2)
        knuckle = self.base + self.proximal.length * u1
        parts = [] if distal_only else [self.proximal.surface(np.broadcast_to(self.base, u1.shape), u1, n1, lateral)]
        parts.append(self.distal.surface(knuckle, u2, n2, lateral))
        return np.concatenate(parts, axis=-2)


@dataclass(frozen=True)
class Hand:
    fingers: dict[str, Finger]
    palm_face_z: float  # palm frame z of the palm face


@dataclass(frozen=True)
class GraspPlan:
    """Servo targets (rad, keyed by finger joint name) and where the object's centre sits."""

    open: dict[str, float]  # pre-shape, before the object is placed
    close: dict[str, float]
    object_depth: float  # m, object centre below the palm face, on the palm axis


def hand_from_model(model: mujoco.MjModel) -> Hand:
    """The gripper geometry from a compiled model of render/uvms.xml."""

    def segment(capsule: str, pad: str, length: float) -> Segment:
        c, p = model.geom(capsule), model.geom(pad)
        return Segment(
            length=length,
            radius=float(c.size[0]),
            pad_offset=float(-p.pos[0] + p.size[0]),
            pad_half_width=float(p.size[1]),
            pad_span=(float(p.pos[2] - p.size[2]), float(p.pos[2] + p.size[2])),
        )

    fingers = {}
    for f in FINGERS:
        prox, dist = model.body(f"finger_{f}_proximal"), model.body(f"finger_{f}_distal")
        R = np.zeros(9)
        mujoco.mju_quat2Mat(R, prox.quat)
        L1 = float(dist.pos[2])
        L2 = float(model.site(f"finger_{f}_tip").pos[2])
        fingers[f] = Finger(
            name=f,
            base=prox.pos.copy(),
            R=R.reshape(3, 3),
            proximal=segment(f"finger_{f}_proximal_geom", f"finger_{f}_proximal_pad", L1),
            distal=segment(f"finger_{f}_distal_geom", f"finger_{f}_pad", L2),
            j1_range=tuple(float(v) for v in model.joint(f"finger_{f}_j1").range),
            j2_range=tuple(float(v) for v in model.joint(f"finger_{f}_j2").range),
        )
    palm = model.geom("palm_geom")
    return Hand(fingers=fingers, palm_face_z=float(palm.pos[2] + palm.size[1]))


@lru_cache(maxsize=4)
def load_hand(xml_path: Path = UVMS_XML) -> Hand:
    return hand_from_model(mujoco.MjModel.from_xml_path(str(xml_path)))


def cylinder_gap(radius: float) -> Gap:
    """A cylinder along the palm y axis (long: its ends are not modelled)."""
    return lambda p, z: np.hypot(p[..., 0], p[..., 2] - z) - radius


def sphere_gap(radius: float) -> Gap:
    return lambda p, z: np.linalg.norm(p - np.array([0.0, 0.0, z]), axis=-1) - radius


def cube_gap(half: float, yaw: float) -> Gap:
    """A cube with faces along the palm axes, turned `yaw` about the palm z axis."""
    c, s = np.cos(yaw), np.sin(yaw)

    def gap(p, z):
        x, y = c * p[..., 0] + s * p[..., 1], -s * p[..., 0] + c * p[..., 1]
        d = np.abs(np.stack([x, y, p[..., 2] - z], -1)) - half
        return np.linalg.norm(np.maximum(d, 0.0), axis=-1) + np.minimum(d.max(-1), 0.0)

    return gap


def _sweep(gaps: Callable[[NDArray[np.float64]], NDArray[np.float64]], lo: float, hi: float) -> float | None:
    """First angle in [lo, hi) at which gaps(angles) (one row of point gaps per angle) reaches zero."""
    coarse = np.arange(lo, hi, 20 * _STEP)
    hit = np.nonzero(gaps(coarse).min(axis=-1) <= 0.0)[0]
    if not hit.size:
        return None
    if hit[0] == 0:
        return float(coarse[0])
    fine = np.arange(coarse[hit[0] - 1], coarse[hit[0]] + _STEP, _STEP)
    return float(fine[np.nonzero(gaps(fine).min(axis=-1) <= 0.0)[0][0]])


def _pinch_angle(finger: Finger, gap: Gap, z: float) -> float:
    """Proximal angle at which the finger, distal held parallel to the palm axis (j2 = -j1), meets the object."""
    lo = max(finger.j1_range[0], -finger.j2_range[1])
    hi = min(finger.j1_range[1], -finger.j2_range[0])
    hit = _sweep(lambda j1: gap(finger.surface(j1, -j1), z), lo, hi)
    if hit is None:
        raise ValueError(f"finger {finger.name}'s distal pad cannot reach the object")
    return hit


def _pinch_plan(hand: Hand, gap: Gap, squeeze: float) -> GraspPlan:
    a = hand.fingers["a"]
    j1 = 0.0
    for _ in range(3):  # the object centre PAD_FRACTION along finger a's distal (its depth depends on j1)
        depth = a.proximal.length * np.cos(j1) + PAD_FRACTION * a.distal.length
        j1 = _pinch_angle(a, gap, hand.palm_face_z + depth)
    openp, close = {}, {}
    for f, finger in hand.fingers.items():
        j1 = _pinch_angle(finger, gap, hand.palm_face_z + depth)
        openp[f"finger_{f}_j1"] = max(j1 - OPEN_MARGIN, finger.j1_range[0])
        openp[f"finger_{f}_j2"] = -j1
        close[f"finger_{f}_j1"] = min(j1 + SQUEEZE_SHARE[f] * squeeze, finger.j1_range[1])
        close[f"finger_{f}_j2"] = -j1
    return GraspPlan(open=openp, close=close, object_depth=float(depth))


def _wrap_contact(finger: Finger, gap: Gap, z: float) -> tuple[float, float | None] | None:
    """(j1, j2) at first contact: the straight finger closing on the object, then its distal curling."""
    j1 = _sweep(lambda j1: gap(finger.surface(j1, 0.0), z), *finger.j1_range)
    if j1 is None:
        return None
    lo2 = max(finger.j2_range[0], 0.0)
    return j1, _sweep(lambda j2: gap(finger.surface(j1, j2, distal_only=True), z), lo2, finger.j2_range[1])


def power_grasp_targets(diameter: float, hand: Hand | None = None) -> GraspPlan:
    """Servo targets to power-grasp a cylinder of `diameter` (m) lying along the palm y axis.

    A cylinder up to `PINCH_MAX_DIAMETER` is pinched between the parallel distal pads. A thicker one
    sits as close to the palm (at least `PALM_GAP`) as lets every distal reach its far side by
    `WRAP_J2`: the proximal closes onto it first, then the distal curls round it.
    """
    hand = hand or load_hand()
    radius = diameter / 2
    gap = cylinder_gap(radius)
    if diameter <= PINCH_MAX_DIAMETER:
        return _pinch_plan(hand, gap, SQUEEZE_PINCH)

    def wrap(clearance: float) -> dict[str, tuple[float, float]] | None:
        z = hand.palm_face_z + radius + clearance
        contacts = {f: _wrap_contact(finger, gap, z) for f, finger in hand.fingers.items()}
        ok = all(c is not None and c[1] is not None and c[1] <= WRAP_J2 for c in contacts.values())
        return contacts if ok else None

    # Bisect (to 1 mm) for the smallest clearance that wraps: the deeper the cylinder, the sooner it wraps.
    lo, hi = PALM_GAP, 0.2
    if wrap(lo) is None:
        if wrap(hi) is None:
            raise ValueError(f"the fingers cannot wrap a {diameter * 1000:.0f} mm cylinder")
        while hi - lo > 0.001:
            mid = (lo + hi) / 2
            lo, hi = (lo, mid) if wrap(mid) is not None else (mid, hi)
        lo = hi
    contacts = wrap(lo)
    openp, close = {}, {}
    for f, finger in hand.fingers.items():
        j1, j2 = contacts[f]
        openp[f"finger_{f}_j1"] = max(j1 - OPEN_MARGIN, finger.j1_range[0])
        openp[f"finger_{f}_j2"] = max(finger.j2_range[0], 0.0)
        close[f"finger_{f}_j1"] = min(j1 + SQUEEZE_SHARE[f] * SQUEEZE_WRAP[0], finger.j1_range[1])
        close[f"finger_{f}_j2"] = min(j2 + SQUEEZE_SHARE[f] * SQUEEZE_WRAP[1], finger.j2_range[1])
    return GraspPlan(open=openp, close=close, object_depth=float(radius + lo))


CUBE_YAW = np.pi / 4  # a cube is approached edge-on to finger a: b and c then bear on its two far faces


def precision_grasp_targets(size: float, shape: str = "sphere", hand: Hand | None = None) -> GraspPlan:
    """Servo targets for a tripod pinch of a small sphere (diameter `size`) or cube (edge `size`).

    The cube is planned turned `CUBE_YAW` about the palm axis: fingers b and c sit side by side, too
    far apart to both reach a face of a small cube square-on, but they meet its two faces either side
    of a vertical edge while finger a presses the opposite edge.
    """
    if shape == "sphere":
        gap = sphere_gap(size / 2)
    elif shape == "cube":
        gap = cube_gap(size / 2, CUBE_YAW)
    else:
        raise ValueError(f"unknown shape {shape!r}: sphere or cube")
    return _pinch_plan(hand or load_hand(), gap, SQUEEZE_PRECISION)
