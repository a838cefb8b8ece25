"""An object's symmetries in BOP's convention, and how to find them from its mesh alone.

A symmetry is a rigid motion that maps the surface onto itself within a tolerance: as in BOP's
MSSD, a motion T is accepted when every point of T(S) lies within 1 % of the diameter of S and
every point of S within 1 % of T(S) (a symmetric maximum surface distance).

The search (`find_symmetries`) tests few candidates, chosen from the surface's second moments
about its centroid, through which every symmetry axis passes:

- three distinct principal moments: only half turns about the principal axes can be symmetries;
- two equal moments (a wheel, a square box, a cylinder): the distinct axis u carries a continuous
  symmetry or an n-fold turn, and half turns about axes perpendicular to u; their angle comes from
  the projected surface's angular harmonics, whose phase marks the mirror lines of its outline;
- three equal moments (a cube, a sphere): axes from the geometry (clustered face normals, the
  farthest points, sums of normal pairs), whose turns generate the group.

Each candidate is checked against dense deterministic surface samples (rows of points on every
face) with a KD-tree; distances near the tolerance are settled exactly against the triangles.
"""

from __future__ import annotations

import itertools
from dataclasses import dataclass, field

import numpy as np
import trimesh
from numpy.typing import NDArray
from scipy.spatial import cKDTree

from maris_vision.geometry import make_T, rotation_about_axis

# BOP's MSSD tolerance: a symmetry moves no surface point off the surface by more than this share of the diameter.
TOLERANCE_OF_DIAMETER = 0.01
# Every surface point lies within this share of the tolerance of a reference sample, unless that takes more
# than MAX_SAMPLES of them (docs/decisions.md: "Symmetry from the mesh").
REFERENCE_COVER = 0.3
MAX_SAMPLES = 200_000
# Principal moments closer than this share of the largest count as equal: a wrong "equal" costs only a few
# more candidates, a wrong "distinct" would miss a wheel's turns, so the bound is generous.
EQUAL_MOMENTS = 0.05
# The largest n-fold turn searched for about a distinguished axis (a 36-bolt flange), and about the
# geometric axes of an object with equal moments (polyhedral groups have at most 5-fold axes).
MAX_ORDER = 36
MAX_POLYHEDRAL_ORDER = 6
# Angles tried for a continuous symmetry: multiples of the golden and the silver angle, which no n-fold
# pattern of teeth matches at all of them at once.
CONTINUOUS_TEST_ANGLES = tuple(
    2 * np.pi * ((k * frac) % 1.0) for frac, count in (((3 - np.sqrt(5)) / 2, 6), (np.sqrt(2) - 1, 2)) for k in range(1, count + 1)
)
# Group elements closer than this (largest entry of the rotation matrices' difference, about radians) are one:
# they move no point of the object by more than the tolerance apart.
SAME_ROTATION = 2 * TOLERANCE_OF_DIAMETER
PROBE_POINTS = 1000  # a spread subset checked first, which rejects most wrong candidates in a millisecond
MAX_GROUP = 120  # twice the icosahedral group


@dataclass(frozen=True)
class ContinuousSymmetry:
    """Rotational symmetry about `axis` through `offset` (metres, object frame)."""

    axis: NDArray[np.float64]
    offset: NDArray[np.float64]


@dataclass(frozen=True)
class MeshSymmetries:
    """What `find_symmetries` found, in BOP's convention.

    `discrete` lists the non-identity 4x4 transforms; with a continuous axis it lists only those the
    rotations about the axis do not already give (a cylinder's one end-for-end flip). `every_axis`
    marks a sphere: symmetric about every axis through its centre, which BOP cannot express; then
    `continuous` holds the one axis (the file's z) that the metrics and the tracker can treat as free.
    """

    continuous: list[ContinuousSymmetry] = field(default_factory=list)
    discrete: list[NDArray[np.float64]] = field(default_factory=list)
    every_axis: bool = False


def find_symmetries(vertices: NDArray[np.float64], faces: NDArray[np.int64], diameter: float) -> MeshSymmetries:
    """The symmetries of a triangle mesh of the given (BOP) diameter, deterministic for a given mesh."""
    surface = _Surface(np.asarray(vertices, float), np.asarray(faces, np.int64), diameter)
    moments, axes = surface.principal_moments()
    equal = np.abs(np.diff(moments)) <= EQUAL_MOMENTS * max(moments[-1], 1e-30)
    if not equal.any():
        return MeshSymmetries(discrete=[T for T in (surface.half_turn(a) for a in axes.T) if surface.fits(T)])
    if equal.all():
        return _isotropic(surface, axes)
    unique = 0 if equal[1] else 2  # the moment that differs from the other two
    in_plane = [axes[:, i] for i in range(3) if i != unique]
    return _about_axis(surface, axes[:, unique], in_plane)


def _about_axis(surface: _Surface, u: NDArray[np.float64], in_plane: list[NDArray[np.float64]]) -> MeshSymmetries:
    """Symmetries that keep the line through the centroid along u: turns about u, half turns across it."""
    if surface.fits_continuous(u):
        # Any axis across u gives the same flip up to a turn about u: the coordinate axis most nearly across it reads best.
        across = np.eye(3)[int(np.argmin(np.abs(u)))]
        flip = surface.half_turn(across - (across @ u) * u)
        return MeshSymmetries([ContinuousSymmetry(_canonical_axis(u), surface.snapped_centroid())], [flip] if surface.fits(flip) else [])
    n = next((n for n in range(MAX_ORDER, 1, -1) if surface.fits(surface.turn(u, 2 * np.pi / n))), 1)
    turns = [surface.turn(u, 2 * np.pi * k / n) for k in range(n)]
    flips: list[NDArray[np.float64]] = []
    for e in _flip_axes(surface, u, in_plane, n):
        if surface.fits(surface.half_turn(e)):
            flips = [surface.half_turn(e) @ R for R in turns]
            break
    return MeshSymmetries(discrete=[T for T in turns[1:] + flips if surface.fits(T)])


def _flip_axes(surface: _Surface, u: NDArray[np.float64], in_plane: list[NDArray[np.float64]], n: int) -> list[NDArray[np.float64]]:
    """Candidate half-turn axes perpendicular to u for an n-fold body: the principal ones, then the mirror lines of its outline.

    The angular density f of the surface projected along u is mirror-symmetric about the projection
    of a half-turn axis at angle psi; then each harmonic c_m of f has c_m e^{i m psi} real, so psi is
    -arg(c_m) / m modulo pi / m. Only multiples of n can be non-zero; the strongest gives the phase.
    """
    b1 = in_plane[0] - (in_plane[0] @ u) * u
    b1 /= np.linalg.norm(b1)
    b2 = np.cross(u, b1)
    d = surface.points - surface.centroid
    x, y = d @ b1, d @ b2
    weight, phi = np.hypot(x, y), np.arctan2(y, x)
    orders = np.arange(n, max(MAX_ORDER, 6 * n) + 1, n)
    harmonics = np.array([np.sum(weight * np.exp(-1j * m * phi)) for m in orders])
    best = int(np.argmax(np.abs(harmonics)))
    m = int(orders[best])
    angles = [(-np.angle(harmonics[best]) + k * np.pi) / m for k in range(m // n)]
    return list(in_plane) + [np.cos(a) * b1 + np.sin(a) * b2 for a in angles]


def _isotropic(surface: _Surface, principal: NDArray[np.float64]) -> MeshSymmetries:
    """Symmetries of a body with three equal principal moments (a cube, an isotropic cylinder, a sphere)."""
    candidates = _unique_axes([*principal.T, *surface.geometric_axes()])
    continuous = list(itertools.islice((a for a in candidates if surface.fits_continuous(a)), 2))
    if len(continuous) == 2:
        z = np.array([0.0, 0.0, 1.0])
        return MeshSymmetries([ContinuousSymmetry(z, surface.snapped_centroid())], [surface.half_turn([1.0, 0.0, 0.0])], every_axis=True)
    if continuous:
        u = continuous[0]
        e1 = np.cross(u, np.eye(3)[int(np.argmin(np.abs(u)))])
        return _about_axis(surface, u, [e1 / np.linalg.norm(e1), np.cross(u, e1) / np.linalg.norm(e1)])
    generators = []
    for a in candidates:
        n = next((n for n in range(MAX_POLYHEDRAL_ORDER, 1, -1) if surface.fits(surface.turn(a, 2 * np.pi / n))), 1)
        if n > 1:
            generators.append(surface.turn(a, 2 * np.pi / n))
    return MeshSymmetries(discrete=[T for T in _closure(generators)[1:] if surface.fits(T)])


def _closure(generators: list[NDArray[np.float64]]) -> list[NDArray[np.float64]]:
    """The group the transforms generate (identity first, breadth-first order), at most MAX_GROUP elements."""
    group = [np.eye(4)]
    frontier = [np.eye(4)]
    while frontier and len(group) < MAX_GROUP:
        found = []
        for A, G in itertools.product(frontier, generators):
            T = G @ A
            if all(np.abs(T[:3, :3] - B[:3, :3]).max() > SAME_ROTATION for B in group + found):
                found.append(T)
        group += found
        frontier = found
    return group[:MAX_GROUP]


def _unique_axes(directions: list[NDArray[np.float64]], min_angle_deg: float = 3.0) -> list[NDArray[np.float64]]:
    """Unit directions without repeats, a direction and its opposite counting as one axis."""
    axes: list[NDArray[np.float64]] = []
    for d in directions:
        norm = np.linalg.norm(d)
        if norm < 1e-12:
            continue
        d = _canonical_axis(np.asarray(d, float) / norm)
        if all(abs(d @ a) < np.cos(np.radians(min_angle_deg)) for a in axes):
            axes.append(d)
    return axes


def _canonical_axis(axis: NDArray[np.float64]) -> NDArray[np.float64]:
    """The unit axis with its largest component positive and rounding noise removed, for readable models_info."""
    axis = np.where(np.abs(axis) < 1e-9, 0.0, axis)
    axis = axis / np.linalg.norm(axis)
    return axis if axis[int(np.argmax(np.abs(axis)))] > 0 else -axis


class _Surface:
    """Dense deterministic samples of a mesh's surface and the test whether a motion maps it onto itself."""

    def __init__(self, vertices: NDArray[np.float64], faces: NDArray[np.int64], diameter: float):
        self.vertices = vertices
        self.triangles = vertices[faces]
        areas = 0.5 * np.linalg.norm(np.cross(self.triangles[:, 1] - self.triangles[:, 0], self.triangles[:, 2] - self.triangles[:, 0]), axis=1)
        self.areas = areas
        self.area = float(areas.sum())
        self.diameter = diameter
        self.tolerance = TOLERANCE_OF_DIAMETER * self.diameter
        # The reference samples: a surface point is within `cover` of one on its own face, so distances to
        # them exceed those to the surface by at most `cover`; their number is capped for very large surfaces.
        spacing = max(REFERENCE_COVER * self.tolerance, np.sqrt(self.area / MAX_SAMPLES)) * 2 / np.sqrt(5)
        self.cover = spacing * np.sqrt(5) / 2
        self.samples, self.sample_face = _face_rows(self.triangles, spacing)
        self.tree = cKDTree(self.samples)
        # The points a motion moves: one reference sample per tolerance-sized cube.
        self.points = _voxel_representatives(self.samples, self.tolerance)
        centres = self.triangles.mean(axis=1)
        self.centroid = (areas @ centres) / self.area

    def principal_moments(self) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """Eigenvalues (ascending) and eigenvectors (columns) of the area-weighted second moment about the centroid."""
        d = self.triangles - self.centroid
        s = d.sum(axis=1)
        # Over a triangle with corners a, b, c: integral of x x^T dA = A/12 (a a^T + b b^T + c c^T + s s^T), s = a + b + c.
        M = np.einsum("f,fki,fkj->ij", self.areas, d, d) + np.einsum("f,fi,fj->ij", self.areas, s, s)
        return np.linalg.eigh(M / (12 * self.area))

    def snapped_centroid(self) -> NDArray[np.float64]:
        """The centroid with coordinates below a millionth of the diameter set to zero (a centred file reads 0)."""
        return np.where(np.abs(self.centroid) < 1e-6 * self.diameter, 0.0, self.centroid)

    def turn(self, axis, angle: float) -> NDArray[np.float64]:
        """4x4 rotation by `angle` about `axis` through the centroid."""
        R = _snapped(rotation_about_axis(np.asarray(axis, float) / np.linalg.norm(axis), angle))
        c = self.snapped_centroid()
        return make_T(R, c - R @ c)

    def half_turn(self, axis) -> NDArray[np.float64]:
        """4x4 half turn about `axis` through the centroid."""
        return self.turn(axis, np.pi)

    def fits_continuous(self, axis: NDArray[np.float64]) -> bool:
        """Whether turns by every test angle about `axis` fit: all on a spread subset of points, the first two on all.

        A local feature (a key on a shaft) breaks every turn and is found by the first; a ring of teeth
        breaks some angles everywhere around, which the subset finds."""
        turns = [self.turn(axis, angle) for angle in CONTINUOUS_TEST_ANGLES]
        return all(self.fits(T, probe_only=True) for T in turns) and all(self.fits(T) for T in turns[:2])

    def fits(self, T: NDArray[np.float64], probe_only: bool = False) -> bool:
        """Whether T maps the surface onto itself within the tolerance, both ways (T(S) near S and S near T(S))."""
        motions = (T,) if np.allclose(T @ T, np.eye(4), atol=1e-9) else (T, np.linalg.inv(T))
        return all(self._maps_into(M, probe_only) for M in motions)

    def _maps_into(self, T: NDArray[np.float64], probe_only: bool) -> bool:
        """Whether every point moved by T (or every one of a spread subset) lies within the tolerance of the surface."""
        moved = self.points @ T[:3, :3].T + T[:3, 3]
        # A distance to the nearest sample exceeds the one to the surface by at most `cover`: beyond
        # tolerance + cover a point is off the surface for certain, within the tolerance on it for certain.
        bound = self.tolerance + self.cover
        probe = moved[:: max(1, len(moved) // PROBE_POINTS)]
        if np.isinf(self.tree.query(probe, distance_upper_bound=bound)[0]).any():
            return False
        if probe_only:
            return True
        distance = self.tree.query(moved, distance_upper_bound=bound)[0]
        if np.isinf(distance).any():
            return False
        unsure = distance > self.tolerance
        return not unsure.any() or bool(np.all(self._surface_distance(moved[unsure], distance[unsure]) <= self.tolerance))

    def _surface_distance(self, points: NDArray[np.float64], sample_distance: NDArray[np.float64]) -> NDArray[np.float64]:
        """Exact distances to the surface: the nearest triangle has a sample within sample_distance + cover."""
        pairs_point, pairs_face = [], []
        for i, near in enumerate(self.tree.query_ball_point(points, sample_distance + self.cover)):
            faces = np.unique(self.sample_face[near])
            pairs_point.append(np.full(len(faces), i))
            pairs_face.append(faces)
        p, f = np.concatenate(pairs_point), np.concatenate(pairs_face)
        closest = trimesh.triangles.closest_point(self.triangles[f], points[p])
        distance = np.full(len(points), np.inf)
        np.minimum.at(distance, p, np.linalg.norm(closest - points[p], axis=1))
        return distance

    def geometric_axes(self) -> list[NDArray[np.float64]]:
        """Candidate axes for a body with equal moments: main face-normal directions, farthest points, and normal pairs' sums."""
        normals = np.cross(self.triangles[:, 1] - self.triangles[:, 0], self.triangles[:, 2] - self.triangles[:, 0])
        valid = self.areas > 0
        n = normals[valid] / (2 * self.areas[valid, None])
        n = n * np.where(n[np.arange(len(n)), np.argmax(np.abs(n), axis=1)] < 0, -1.0, 1.0)[:, None]
        keys, inverse = np.unique(np.round(n, 2), axis=0, return_inverse=True)
        cluster_area = np.bincount(inverse.ravel(), weights=self.areas[valid], minlength=len(keys))
        main = [keys[i] for i in np.argsort(-cluster_area, kind="stable")[:6]]
        d = self.vertices - self.centroid
        far = d[np.argsort(-np.linalg.norm(d, axis=1), kind="stable")[:64]]
        pairs = [a + s * b for a, b in itertools.combinations(main, 2) for s in (1.0, -1.0)]
        return _unique_axes([*main, *_unique_axes(list(far))[:8], *pairs])


def _face_rows(triangles: NDArray[np.float64], spacing: float) -> tuple[NDArray[np.float64], NDArray[np.int64]]:
    """Points on every triangle in rows parallel to its longest edge, no gap longer than `spacing`, and each point's face.

    Rows run at most `spacing` apart from the longest edge to the opposite corner, points along each
    row at most `spacing` apart. The angles at the longest edge are acute, so a point of the triangle
    projects onto the row below it inside that row: it lies within sqrt(5)/2 spacing of a point of
    its own face. Unlike a barycentric grid, a long thin triangle gets few rows.
    """
    edges = np.linalg.norm(np.roll(triangles, -1, axis=1) - triangles, axis=2)  # edge i runs from corner i to i+1
    first = np.argmax(edges, axis=1)
    f = np.arange(len(triangles))
    a, b, c = (triangles[f, (first + k) % 3] for k in range(3))
    length = edges[f, first]
    height = np.linalg.norm(np.cross(b - a, c - a), axis=1) / np.maximum(length, 1e-300)
    n_rows = np.maximum(1, np.ceil(height / spacing)).astype(int)
    row_face = np.repeat(f, n_rows + 1)
    t = (np.arange(len(row_face)) - np.repeat(np.cumsum(n_rows + 1) - (n_rows + 1), n_rows + 1)) / n_rows[row_face]
    start = a[row_face] + t[:, None] * (c - a)[row_face]
    end = b[row_face] + t[:, None] * (c - b)[row_face]
    n_points = np.ceil(length[row_face] * (1 - t) / spacing).astype(int) + 1
    point_row = np.repeat(np.arange(len(row_face)), n_points)
    s = (np.arange(len(point_row)) - np.repeat(np.cumsum(n_points) - n_points, n_points)) / np.maximum(n_points - 1, 1)[point_row]
    points = start[point_row] + s[:, None] * (end - start)[point_row]
    return points, row_face[point_row]


def _voxel_representatives(points: NDArray[np.float64], size: float) -> NDArray[np.float64]:
    """The first point in each cube of the given size (a deterministic, evenly spread subset)."""
    cells = np.floor((points - points.min(axis=0)) / size).astype(np.int64)
    span = cells.max(axis=0) + 1
    keys = (cells[:, 0] * span[1] + cells[:, 1]) * span[2] + cells[:, 2]
    return points[np.sort(np.unique(keys, return_index=True)[1])]


def _snapped(R: NDArray[np.float64]) -> NDArray[np.float64]:
    """A rotation matrix with entries within 1e-12 of 0 or +-1 set to them (exact half turns stay exact)."""
    for value in (0.0, 1.0, -1.0):
        R = np.where(np.abs(R - value) < 1e-12, value, R)
    return R
