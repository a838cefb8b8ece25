"""Seeded terrain and clutter: what a world file's `world/generator` adds from the seed.

The seabed generator fills the floor's height field and scatters rocks; the harbour generator
lays tyres, concrete blocks, a chain, a rope and debris on its floor; the pool has none. Clutter
is scattered near the vehicle but outside a keep-out box under the vehicle, the arm and the
objects, and each clutter step returns the footprints (convex polygons seen from above, world
x, y) of what it added, so that objects can be placed clear of it.
"""

from __future__ import annotations

import itertools
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path

import mujoco
import numpy as np
from numpy.typing import NDArray
from scipy.ndimage import map_coordinates

from maris_vision.errors import MarisError
from maris_vision.geometry import quat_wxyz_from_matrix, rotation_about_axis
from maris_vision.render.geom_groups import CLUTTER_GROUP
from maris_vision.render.placement import FloorProbe, heading_frame, hull_xy

GENERATOR_TEXT = "world/generator"  # the custom text of a world file that names its generator
# Clutter stays out of this box (heading frame): under the vehicle, the arm and the objects.
KEEP_OUT_X_M = (-1.3, 2.0)
KEEP_OUT_Y_M = (-1.0, 1.0)
CLUTTER_RADIUS_M = 7.0  # clutter is scattered within this distance of the vehicle
# A chain or rope ends where the floor departs more than this from its start height: beyond is a
# wall or a pile, which it would otherwise climb.
PATH_STEP_M = 0.3


@dataclass(frozen=True)
class SceneryGenerator:
    """What a world adds from its seed: terrain (before the floor is probed), then clutter."""

    terrain: Callable[[mujoco.MjSpec, np.random.Generator], None]
    clutter: Callable[[mujoco.MjSpec, np.random.Generator, FloorProbe, NDArray], list[NDArray]]


def _no_terrain(_spec: mujoco.MjSpec, _rng: np.random.Generator) -> None:
    """A terrain step that adds nothing."""


def _no_clutter(
    _spec: mujoco.MjSpec, _rng: np.random.Generator, _floor: FloorProbe, _T_wv: NDArray
) -> list[NDArray]:
    """A clutter step that adds nothing."""
    return []


def generator_for(spec: mujoco.MjSpec, path: Path) -> SceneryGenerator:
    """The generator a world file names in its `world/generator` custom text (none: nothing)."""
    text = next((t for t in spec.texts if t.name == GENERATOR_TEXT), None)
    if text is None:
        return SceneryGenerator(_no_terrain, _no_clutter)
    if text.data not in GENERATORS:
        raise MarisError(f"unknown {GENERATOR_TEXT} '{text.data}'; known: {', '.join(GENERATORS)}", path)
    return GENERATORS[text.data]


def _value_noise(rng: np.random.Generator, shape: tuple[int, int], cells: int) -> NDArray[np.float64]:
    """Smooth noise of about unit amplitude: a random (cells+1)^2 grid, cubic-spline interpolated."""
    coarse = rng.uniform(-1.0, 1.0, (cells + 1, cells + 1))
    rows, cols = np.meshgrid(np.linspace(0, cells, shape[0]), np.linspace(0, cells, shape[1]), indexing="ij")
    return map_coordinates(coarse, [rows, cols], order=3, mode="nearest")


def _seabed_terrain(spec: mujoco.MjSpec, rng: np.random.Generator) -> None:
    """Fill the floor's height field: a 2-5 degree slope, dunes, bumps and sand ripples."""
    geom = spec.geom("floor")
    if geom is None or geom.type != mujoco.mjtGeom.mjGEOM_HFIELD:
        raise ValueError("the seabed generator needs a height-field geom named 'floor'")
    hf = spec.hfield(geom.hfieldname)
    rx, ry = hf.size[0], hf.size[1]
    X, Y = np.meshgrid(np.linspace(-rx, rx, hf.ncol), np.linspace(-ry, ry, hf.nrow))
    slope, heading = np.deg2rad(rng.uniform(2.0, 5.0)), rng.uniform(0.0, 2 * np.pi)
    h = np.tan(slope) * (np.cos(heading) * X + np.sin(heading) * Y)
    for cells, amplitude in ((4, 0.25), (12, 0.08), (40, 0.02)):
        h += amplitude * _value_noise(rng, X.shape, cells)
    crest = rng.uniform(0.0, np.pi)  # ripples run across the (random) current
    phase = (np.cos(crest) * X + np.sin(crest) * Y) * 2 * np.pi / rng.uniform(0.45, 0.7)
    h += (
        0.025
        * np.sin(phase + 2.0 * _value_noise(rng, X.shape, 8))
        * (0.6 + 0.4 * _value_noise(rng, X.shape, 6))
    )
    h -= h[hf.nrow // 2, hf.ncol // 2]  # the world origin lies on the seabed
    lo, hi = float(h.min()), float(h.max())
    hf.size = [rx, ry, hi - lo, hf.size[3]]
    hf.userdata = ((h - lo) / (hi - lo)).ravel().tolist()  # rows run from -y to +y
    geom.pos = [0.0, 0.0, lo]


def _in_keep_out(xy: NDArray, T_world_vehicle: NDArray, margin: float) -> bool:
    """Whether a floor point lies in the keep-out box grown by `margin` on every side."""
    _, R = heading_frame(T_world_vehicle)
    x, y = R.T @ (np.asarray(xy) - T_world_vehicle[:2, 3])
    inside_x = KEEP_OUT_X_M[0] - margin < x < KEEP_OUT_X_M[1] + margin
    return inside_x and KEEP_OUT_Y_M[0] - margin < y < KEEP_OUT_Y_M[1] + margin


def _clutter_sites(
    rng: np.random.Generator, reaches: Sequence[float], floor: FloorProbe, T_world_vehicle: NDArray
) -> list[NDArray[np.float64]]:
    """Seeded floor points (x, y, z) near the vehicle, one per reach, away from walls and piles.

    The i-th site is at least `reaches[i]` (how far its piece extends from it) outside the keep-out
    box. A world of walls may give fewer sites than asked: the attempts are bounded.
    """
    origin = T_world_vehicle[:2, 3]
    z_ref = floor.height(*origin)
    sites: list[NDArray[np.float64]] = []
    for _ in range(20 * len(reaches)):
        if len(sites) == len(reaches):
            break
        # Radius uniform in [0, R]: denser near the vehicle, where the cameras look.
        angle, radius = rng.uniform(-np.pi, np.pi), rng.uniform(0.0, CLUTTER_RADIUS_M)
        xy = origin + radius * np.array([np.cos(angle), np.sin(angle)])
        if _in_keep_out(xy, T_world_vehicle, reaches[len(sites)]):
            continue
        z = floor.height(*xy)
        if np.isfinite(z) and abs(z - z_ref) < 1.0:  # not on top of a wall or pile
            sites.append(np.array([xy[0], xy[1], z]))
    return sites


def _random_rotation(rng: np.random.Generator, tilt_deg: float) -> NDArray[np.float64]:
    """Random yaw, then a tilt of up to `tilt_deg` about a random horizontal axis."""
    axis = rotation_about_axis([0, 0, 1], rng.uniform(0, 2 * np.pi))[:, 0]
    tilt = rotation_about_axis(axis, np.deg2rad(rng.uniform(0, tilt_deg)))
    return tilt @ rotation_about_axis([0, 0, 1], rng.uniform(-np.pi, np.pi))


def _box_corners(half: Sequence[float]) -> NDArray[np.float64]:
    """The 8 corners of a box with half-sizes `half`, about its centre."""
    return np.array(list(itertools.product(*((-h, h) for h in half))), dtype=float)


def _mesh_points(mesh: mujoco.MjsMesh) -> NDArray[np.float64]:
    """A spec mesh's vertices, scaled, in its geom's frame."""
    return np.reshape(mesh.uservert, (-1, 3)) * np.asarray(mesh.scale)


def _reach(points: NDArray) -> float:
    """How far points lie from their frame's origin: a bound on their horizontal distance in any pose."""
    return float(np.linalg.norm(points, axis=1).max())


def _static_geom(
    spec: mujoco.MjSpec, name: str, R: NDArray, pos: NDArray, points: NDArray, **kwargs
) -> NDArray[np.float64]:
    """A clutter geom fixed to the world; returns its footprint, the hull of `points` (geom frame)."""
    spec.worldbody.add_geom(name=name, pos=pos, quat=quat_wxyz_from_matrix(R), group=CLUTTER_GROUP, **kwargs)
    return hull_xy(points @ np.asarray(R).T + pos)


ROCK_RADIUS_M = (0.04, 0.6)
ROCK_JITTER = (0.8, 1.1)  # radial scale of a rock's points about its ellipsoid


def _seabed_rocks(
    spec: mujoco.MjSpec, rng: np.random.Generator, floor: FloorProbe, T_wv: NDArray
) -> list[NDArray]:
    """Scatter half-buried rocks: convex hulls of jittered ellipsoid points, mostly small."""
    reach = ROCK_RADIUS_M[1] * ROCK_JITTER[1]  # the farthest a rock's point lies from its site
    footprints = []
    for i, site in enumerate(_clutter_sites(rng, [reach] * int(rng.integers(60, 80)), floor, T_wv)):
        radius = float(np.clip(rng.lognormal(np.log(0.12), 0.6), *ROCK_RADIUS_M))
        axes = radius * np.array([1.0, rng.uniform(0.6, 1.0), rng.uniform(0.35, 0.7)])
        dirs = rng.normal(size=(28, 3))
        unit = dirs / np.linalg.norm(dirs, axis=1, keepdims=True)
        points = unit * axes * rng.uniform(*ROCK_JITTER, (28, 1))
        spec.add_mesh(name=f"rock_{i}", uservert=points.ravel().tolist())  # MuJoCo takes the hull
        shade = rng.uniform(0.7, 1.2)
        footprint = _static_geom(
            spec,
            f"clutter_rock_{i}",
            _random_rotation(rng, 25),
            site + [0.0, 0.0, -0.4 * axes[2]],
            points,
            type=mujoco.mjtGeom.mjGEOM_MESH,
            meshname=f"rock_{i}",
            material="rock",
            rgba=[0.55 * shade, 0.52 * shade, 0.47 * shade, 1.0],
        )
        footprints.append(footprint)
    return footprints


def _floor_path(
    rng: np.random.Generator,
    site: NDArray,
    n: int,
    step: float,
    reach: float,
    floor: FloorProbe,
    T_world_vehicle: NDArray,
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Up to n points (x, y) of a smoothly wandering path from `site`, `step` apart, and their floor heights.

    The path ends before its first point off the floor, more than PATH_STEP_M above or below the
    site, or within `reach` + step/2 of the keep-out box: every point of a kept segment, being
    within step/2 of one of its ends, is then at least `reach` outside the box.
    """
    heading = rng.uniform(0, 2 * np.pi) + np.cumsum(rng.normal(0, 0.25, n))
    xy = site[:2] + np.cumsum(step * np.column_stack([np.cos(heading), np.sin(heading)]), axis=0)
    z = floor.heights(xy)
    kept = np.abs(z - site[2]) <= PATH_STEP_M  # False where there is no floor (NaN)
    kept &= [not _in_keep_out(p, T_world_vehicle, reach + step / 2) for p in xy]
    end = n if kept.all() else int(np.argmin(kept))
    return xy[:end], z[:end]


def _harbour_chain(
    spec: mujoco.MjSpec, rng: np.random.Generator, site: NDArray, floor: FloorProbe, T_wv: NDArray, name: str
) -> list[NDArray]:
    """A mooring chain: torus links along a wandering path, alternately flat and on edge."""
    link = spec.add_mesh(name="chain_link", scale=[0.055, 0.035, 0.035])
    link.make_supertorus(16, 0.3, 1.0, 1.0)
    points = _mesh_points(link)
    xy, z = _floor_path(rng, site, int(rng.integers(30, 50)), 0.075, _reach(points), floor, T_wv)
    footprints = []
    for j in range(len(xy) - 1):
        a, b = xy[j], xy[j + 1]
        R = rotation_about_axis([0, 0, 1], np.arctan2(*(b - a)[::-1])) @ rotation_about_axis(
            [1, 0, 0], np.pi / 2 * (j % 2)
        )
        lift = 0.035 * 1.3 if j % 2 else 0.035 * 0.3
        pos = np.array([*(a + b) / 2, (z[j] + z[j + 1]) / 2 + lift])
        footprints.append(
            _static_geom(
                spec,
                f"{name}_{j}",
                R,
                pos,
                points,
                type=mujoco.mjtGeom.mjGEOM_MESH,
                meshname="chain_link",
                material="rust",
            )
        )
    return footprints


def _harbour_rope(
    spec: mujoco.MjSpec, rng: np.random.Generator, site: NDArray, floor: FloorProbe, T_wv: NDArray, name: str
) -> list[NDArray]:
    """A lost rope: capsules along a wandering path on the floor."""
    r = 0.015
    corners = _box_corners([r, r, r])  # about each end: a capsule's bounding box reaches this far
    xy, z = _floor_path(rng, site, int(rng.integers(25, 45)), 0.1, _reach(corners), floor, T_wv)
    ends = np.column_stack([xy, z + r])
    return [
        _static_geom(
            spec,
            f"{name}_{j}",
            np.eye(3),
            np.zeros(3),
            np.vstack([a + corners, b + corners]),
            type=mujoco.mjtGeom.mjGEOM_CAPSULE,
            fromto=[*a, *b],
            size=[r, 0, 0],
            material="rope",
        )
        for j, (a, b) in enumerate(itertools.pairwise(ends))
    ]


# Debris: name -> (geom type, size, material, height of its centre above the floor when lying).
_DEBRIS = {
    "brick": (mujoco.mjtGeom.mjGEOM_BOX, [0.11, 0.055, 0.035], "concrete", 0.035),
    "plank": (mujoco.mjtGeom.mjGEOM_BOX, [0.6, 0.08, 0.015], "wood", 0.015),
    "bottle": (mujoco.mjtGeom.mjGEOM_CAPSULE, [0.035, 0.09, 0], "plastic", 0.035),
    "crate": (mujoco.mjtGeom.mjGEOM_BOX, [0.2, 0.15, 0.12], "wood", 0.12),
}
BLOCK_HALF_M = ((0.2, 0.2, 0.15), (0.6, 0.4, 0.35))  # range of a concrete block's half-sizes


def _debris_corners(gtype: mujoco.mjtGeom, size: Sequence[float]) -> NDArray[np.float64]:
    """Corners of the box bounding a debris box or capsule (MuJoCo's size convention)."""
    return _box_corners(size if gtype == mujoco.mjtGeom.mjGEOM_BOX else [size[0], size[0], size[0] + size[1]])


def _harbour_tyre(spec: mujoco.MjSpec, rng: np.random.Generator, site: NDArray, name: str) -> NDArray:
    """A tyre lying flat, slightly tilted and sunk into the silt."""
    return _static_geom(
        spec,
        name,
        _random_rotation(rng, 12),
        site + [0, 0, 0.08],
        _mesh_points(spec.mesh("tyre")),
        type=mujoco.mjtGeom.mjGEOM_MESH,
        meshname="tyre",
        material="rubber",
    )


def _harbour_block(spec: mujoco.MjSpec, rng: np.random.Generator, site: NDArray, name: str) -> NDArray:
    """A concrete block, tilted a little and partly sunk."""
    half = rng.uniform(*BLOCK_HALF_M)
    return _static_geom(
        spec,
        name,
        _random_rotation(rng, 10),
        site + [0, 0, half[2] * 0.85],
        _box_corners(half),
        type=mujoco.mjtGeom.mjGEOM_BOX,
        size=half,
        material="concrete",
    )


def _harbour_debris(spec: mujoco.MjSpec, rng: np.random.Generator, site: NDArray, name: str) -> NDArray:
    """A brick, plank, bottle or crate lying on the floor."""
    kind = list(_DEBRIS)[int(rng.integers(len(_DEBRIS)))]
    gtype, size, material, lift = _DEBRIS[kind]
    R = rotation_about_axis([0, 0, 1], rng.uniform(-np.pi, np.pi))
    if gtype == mujoco.mjtGeom.mjGEOM_CAPSULE:
        R = R @ rotation_about_axis([0, 1, 0], np.pi / 2)  # bottles lie on their side
    corners = _debris_corners(gtype, size)
    pos = site + [0, 0, lift]
    return _static_geom(spec, f"{name}_{kind}", R, pos, corners, type=gtype, size=size, material=material)


def _harbour_clutter(
    spec: mujoco.MjSpec, rng: np.random.Generator, floor: FloorProbe, T_wv: NDArray
) -> list[NDArray]:
    """Tyres, concrete blocks, a chain, a rope and debris on the harbour floor."""
    # A tyre: squarish-section supertorus, 0.6 m across and 0.18 m wide.
    tyre = spec.add_mesh(name="tyre", scale=[0.21, 0.21, 0.21])
    tyre.make_supertorus(24, 0.42, 0.5, 1.0)
    # How far each kind extends from its site; a chain or rope is cut at the keep-out box instead.
    reach = {
        "tyre": _reach(_mesh_points(tyre)),
        "block": float(np.linalg.norm(BLOCK_HALF_M[1])),
        "debris": max(_reach(_debris_corners(gtype, size)) for gtype, size, _, _ in _DEBRIS.values()),
        "chain": 0.0,
        "rope": 0.0,
    }
    plan = ["tyre"] * 5 + ["block"] * 6 + ["chain", "rope"] + ["debris"] * 16
    sites = _clutter_sites(rng, [reach[kind] for kind in plan], floor, T_wv)  # fewer if walled in
    footprints = []
    for i, (kind, site) in enumerate(zip(plan, sites, strict=False)):
        name = f"clutter_{kind}_{i}"
        if kind in _HARBOUR_PATHS:
            footprints += _HARBOUR_PATHS[kind](spec, rng, site, floor, T_wv, name)
        else:
            footprints.append(_HARBOUR_PIECES[kind](spec, rng, site, name))
    return footprints


_HARBOUR_PIECES = {"tyre": _harbour_tyre, "block": _harbour_block, "debris": _harbour_debris}
_HARBOUR_PATHS = {"chain": _harbour_chain, "rope": _harbour_rope}


GENERATORS: dict[str, SceneryGenerator] = {
    "pool": SceneryGenerator(_no_terrain, _no_clutter),
    "seabed": SceneryGenerator(_seabed_terrain, _seabed_rocks),
    "harbour": SceneryGenerator(_no_terrain, _harbour_clutter),
}

