"""The tracked body: the object's mesh prepared for the modalities (silhouette edges, surface samples).

The contour the region modality needs is computed exactly for the current pose, not from a sparse
set of pre-rendered views: the mesh's silhouette edges (edges between a face turned towards the
camera and one turned away) are projected, the silhouette is filled from them, and only the edges
on its outer boundary are kept (a hollow pipe's bore is not part of the outline). Sample points on
those edges, with their outward image normals, are the contour points of this frame.
"""

from __future__ import annotations

from dataclasses import dataclass

import cv2
import numpy as np
import trimesh
from numpy.typing import NDArray

from maris_vision.errors import MarisError
from maris_vision.objects.model import ObjectModel

_OUTSIDE_TEST_PX = 2.0  # how far off the edge the filled silhouette is probed to tell outer edges
FIXED_POINT_LIMIT = 2.0**30  # outline vertices beyond this (1/16 px units) are not drawn: int32 would wrap them
RUN_CAP_PX = 96.0  # the contour's inside and outside runs are measured up to this far (the reach of an 8 px line)
RUN_SAMPLES_PX = np.r_[np.arange(1.0, 25.0), np.arange(26.0, 49.0, 2.0), np.arange(52.0, RUN_CAP_PX + 1.0, 4.0)]


@dataclass(frozen=True)
class Contour:
    """Contour points of the body seen by one camera: object-frame 3-D points and image normals."""

    points_obj: NDArray[np.float64]  # (N,3) on the mesh, object frame
    uv: NDArray[np.float64]  # (N,2) their projections at the pose they were computed for
    normals_uv: NDArray[np.float64]  # (N,2) unit outward normals of the silhouette, image plane
    silhouette: NDArray[np.uint8]  # (H,W) filled silhouette at that pose, 1 inside
    # How far (px; infinite beyond RUN_CAP_PX) the silhouette stays inside from each point along its inward
    # normal, and outside along its outward one: a wheel's rim or a spoke is a few pixels thick, and a
    # correspondence line longer than that crosses both of its edges (`RegionModality`).
    inside_run_px: NDArray[np.float64]
    outside_run_px: NDArray[np.float64]

    def subset(self, index: NDArray[np.int64] | slice) -> Contour:
        """The contour points `index` selects, on the same silhouette."""
        return Contour(self.points_obj[index], self.uv[index], self.normals_uv[index], self.silhouette,
                       self.inside_run_px[index], self.outside_run_px[index])  # fmt: skip


def projection(P: NDArray[np.float64], X: NDArray[np.float64]) -> NDArray[np.float64]:
    """Pixels of (N,3) points in the rectified left frame seen by the rectified camera with 3x4 matrix P."""
    uvw = X @ P[:, :3].T + P[:, 3]
    return uvw[:, :2] / uvw[:, 2:3]


def in_image(uv: NDArray[np.float64], size: tuple[int, int]) -> NDArray[np.bool_]:
    """Which (N,2) pixel coordinates lie within an image of `size` (w, h): between its first and last pixel centres."""
    w, h = size
    return (uv[:, 0] >= 0) & (uv[:, 0] <= w - 1) & (uv[:, 1] >= 0) & (uv[:, 1] <= h - 1)


def camera_centre(P: NDArray[np.float64]) -> NDArray[np.float64]:
    """The optical centre of a rectified camera in the rectified left frame (the right one sits at +B on x)."""
    return np.array([-P[0, 3] / P[0, 0], -P[1, 3] / P[1, 1], 0.0])


class Body:
    """An object model with the mesh topology and samples the modalities use."""

    def __init__(self, model: ObjectModel, surface_points: int = 800, seed: int = 0):
        """Check the mesh (watertight and consistently wound, so its silhouette is well defined) and precompute edges and samples."""
        mesh = trimesh.Trimesh(np.asarray(model.vertices, float), np.asarray(model.faces, np.int64), process=False)
        if not mesh.is_watertight:
            raise MarisError(f"the mesh of {model.name!r} is not watertight, so its outline is undefined", model.mesh_path)
        if not mesh.is_winding_consistent:
            raise MarisError(f"the faces of {model.name!r} are not consistently oriented, so its outline is undefined", model.mesh_path)
        self.model = model
        self.vertices = np.asarray(mesh.vertices, float)
        self.faces = np.asarray(mesh.faces, np.int64)
        self.face_normals = np.asarray(mesh.face_normals, float)
        self.face_centres = self.vertices[self.faces].mean(axis=1)
        self._face_offsets = np.einsum("ij,ij->i", self.face_normals, self.face_centres)  # a face is seen from the front where n . eye > this
        edges = np.sort(mesh.edges, axis=1)  # one row per face edge, face order (3 per face)
        unique, inverse = np.unique(edges, axis=0, return_inverse=True)
        order = np.argsort(inverse.ravel(), kind="stable")
        self.edges = unique  # (E,2) vertex indices
        self.edge_faces = (order // 3).reshape(-1, 2)  # the two faces of each edge (watertight: exactly two)
        # Whether each of those faces runs along the edge from edges[:, 0] to edges[:, 1]: the direction
        # a silhouette edge takes from its front face, which lets the outline's winding fill the silhouette.
        self.edge_forward = (mesh.edges[:, 0] < mesh.edges[:, 1])[order].reshape(-1, 2)
        self._mesh = mesh
        self.face_areas = np.asarray(mesh.area_faces, float)
        self.surface_points, self.surface_normals = self.sample_surface(surface_points, seed)
        lo, hi = self.vertices.min(axis=0), self.vertices.max(axis=0)
        self.centre = 0.5 * (lo + hi)
        self.corners = np.array([[x, y, z] for x in (lo[0], hi[0]) for y in (lo[1], hi[1]) for z in (lo[2], hi[2])])  # bounding box
        # The extremes of the vertices' image coordinates and depths, at any pose in front of the camera,
        # lie on their convex hull: the ROI and the depth span need only its vertices (a fraction of a mesh's).
        self.hull_vertices = np.asarray(mesh.convex_hull.vertices, float)
        self.diameter_m = float(model.diameter_m)
        # The body's principal axes (rows, longest first): the singular vectors of its vertices about their mean.
        _, _, self.principal_axes = np.linalg.svd(self.vertices - self.vertices.mean(axis=0), full_matrices=False)
        self.symmetry_axes = [np.asarray(s.axis, float) / np.linalg.norm(s.axis) for s in model.symmetries_continuous]

    def sample_surface(self, count: int, seed: int) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """`count` points spread over the surface by area (seeded), and their faces' outward normals."""
        points, faces = trimesh.sample.sample_surface(self._mesh, count, seed=seed)
        return np.asarray(points, float), self.face_normals[faces]

    def outer_surface(self, tolerance_m: float = 0.001) -> NDArray[np.bool_]:
        """Which surface samples lie on the convex hull (within `tolerance_m`).

        A sample inside it (a pipe's bore, a vessel's inner wall) faces the camera but is hidden by
        the outer wall, so stereo sees that wall there, not the sample: such a partner is always wrong."""
        hull = self._mesh.convex_hull
        normals = np.asarray(hull.face_normals)
        offsets = np.einsum("ij,ij->i", normals, np.asarray(hull.triangles)[:, 0])
        depth_inside = np.min(offsets[None, :] - self.surface_points @ normals.T, axis=1)  # to the nearest hull plane
        return depth_inside <= tolerance_m

    def nearest_depth(self, T_rect_obj: NDArray[np.float64]) -> float:
        """A lower bound on the depth of the body's nearest point (its bounding box's nearest corner)."""
        return float(np.min(self.corners @ T_rect_obj[2, :3] + T_rect_obj[2, 3]))

    def contour(
        self, T_rect_obj: NDArray[np.float64], P: NDArray[np.float64], size: tuple[int, int],
        spacing_px: float = 4.0, max_points: int = 200,
    ) -> Contour:  # fmt: skip
        """The outer silhouette contour seen by camera P at pose T_rect_obj, sampled every `spacing_px` px."""
        front, uv_vertices = self._front_faces(T_rect_obj, P)
        on_outline, starts, ends = self._silhouette_edges(front)
        silhouette = outline_mask(uv_vertices[starts], uv_vertices[ends], size)
        outline = self.edges[on_outline]
        a, b = uv_vertices[outline[:, 0]], uv_vertices[outline[:, 1]]
        lengths = np.nan_to_num(np.linalg.norm(b - a, axis=1), nan=0.0)
        # An edge passing near the camera plane projects enormous (or infinite): sampling it every
        # `spacing_px` would allocate without bound. No edge needs more samples than the image's perimeter.
        counts = np.clip(np.round(lengths / spacing_px), 1, 2 * sum(size) / spacing_px).astype(int)
        edge = np.repeat(np.arange(len(outline)), counts)
        frac = (np.arange(len(edge)) - np.repeat(np.cumsum(counts) - counts, counts) + 0.5) / counts[edge]
        uv = a[edge] + frac[:, None] * (b - a)[edge]
        direction = (b - a)[edge] / np.maximum(lengths[edge], 1e-9)[:, None]
        normal = np.stack([direction[:, 1], -direction[:, 0]], axis=1)
        out_pos = _inside(silhouette, uv + _OUTSIDE_TEST_PX * normal)
        out_neg = _inside(silhouette, uv - _OUTSIDE_TEST_PX * normal)
        keep = (out_pos >= 0) & (out_neg >= 0) & (out_pos != out_neg)  # one side inside, one outside: outer
        keep &= in_image(uv, size)
        normal = np.where(out_pos[:, None] == 1, -normal, normal)  # point from inside to outside
        idx = np.flatnonzero(keep)
        if len(idx) > max_points:
            idx = idx[np.linspace(0, len(idx) - 1, max_points).astype(int)]
        e = outline[edge[idx]]
        points = self.vertices[e[:, 0]] + frac[idx, None] * (self.vertices[e[:, 1]] - self.vertices[e[:, 0]])
        inside, outside = run_lengths(silhouette, uv[idx], normal[idx])
        return Contour(points, uv[idx], normal[idx], silhouette, inside, outside)


    def silhouette(self, T_rect_obj: NDArray[np.float64], P: NDArray[np.float64], size: tuple[int, int]) -> NDArray[np.uint8]:
        """The body's filled silhouette (1 inside) seen by camera P at pose T_rect_obj."""
        front, uv_vertices = self._front_faces(T_rect_obj, P)
        _, starts, ends = self._silhouette_edges(front)
        return outline_mask(uv_vertices[starts], uv_vertices[ends], size)

    def coverage(self, T_rect_obj: NDArray[np.float64], P: NDArray[np.float64], size: tuple[int, int], supersample: int = 8) -> NDArray[np.float32]:
        """(H,W) share of each pixel the body covers: the silhouette drawn `supersample` times finer and averaged
        down, so without the silhouette's growth by the pixels its outline crosses (synthetic evidence, tests)."""
        fine = np.diag([supersample, supersample, 1.0]) @ P
        fine[:2, 2] += (supersample - 1) / 2  # pixel centres: u_fine = s u + (s - 1) / 2
        w, h = size
        mask = self.silhouette(T_rect_obj, fine, (supersample * w, supersample * h)).astype(np.float32)
        return cv2.resize(mask, (w, h), interpolation=cv2.INTER_AREA)

    def _front_faces(self, T_rect_obj: NDArray[np.float64], P: NDArray[np.float64]) -> tuple[NDArray[np.bool_], NDArray[np.float64]]:
        """Which faces camera P sees from the front at pose T_rect_obj, and the vertices' pixels."""
        R, t = T_rect_obj[:3, :3], T_rect_obj[:3, 3]
        eye_obj = R.T @ (camera_centre(P) - t)
        front = self.face_normals @ eye_obj > self._face_offsets
        return front, projection(P, self.vertices @ R.T + t)

    def _silhouette_edges(self, front: NDArray[np.bool_]) -> tuple[NDArray[np.bool_], NDArray[np.int64], NDArray[np.int64]]:
        """Which edges part a front face from a back face, and their vertices in the front face's direction."""
        first_is_front = front[self.edge_faces[:, 0]]
        on_outline = first_is_front != front[self.edge_faces[:, 1]]
        forward = np.where(first_is_front, self.edge_forward[:, 0], self.edge_forward[:, 1])[on_outline]
        edges = self.edges[on_outline]
        return on_outline, np.where(forward, edges[:, 0], edges[:, 1]), np.where(forward, edges[:, 1], edges[:, 0])


def outline_mask(starts: NDArray[np.float64], ends: NDArray[np.float64], size: tuple[int, int]) -> NDArray[np.uint8]:
    """(H,W) mask: the closed, oriented image outline starts -> ends filled, and the pixels its edges cross.

    The crossed pixels keep the silhouette as wide as the per-triangle fill it replaces, which the
    evidence's learned edge bias and the IoU check were measured with (docs/decisions.md: "Silhouette
    fill includes the crossed pixels").
    """
    mask = fill_outline(starts, ends, size)
    segments = np.round(np.stack([starts, ends], axis=1) * 16)  # 1/16 px fixed point (shift=4)
    drawable = np.all(np.abs(segments) < FIXED_POINT_LIMIT, axis=(1, 2))  # NaN, or beyond what int32 holds
    cv2.polylines(mask, list(segments[drawable].astype(np.int32)), False, 1, lineType=cv2.LINE_8, shift=4)
    return mask


def fill_outline(starts: NDArray[np.float64], ends: NDArray[np.float64], size: tuple[int, int]) -> NDArray[np.uint8]:
    """(H,W) mask, 1 where the closed, oriented image edges starts -> ends wind around a pixel's centre.

    The silhouette edges of a closed, consistently wound mesh, each directed as its front face runs
    along it, wind around a pixel once for every front face that covers it. So their winding number
    is non-zero exactly on the union of the front faces, the silhouette, and a vessel's inside seen
    through its mouth (two front layers) does not punch a hole as an even-odd fill would. Each edge
    adds its +1 / -1 crossing on every row it spans, and a cumulative sum along the rows counts them.
    """
    w, h = size
    mask = np.zeros((h, w), np.uint8)
    # An edge reaching the camera plane projects to NaN or infinity and is dropped. The outline is then
    # open and its rows may fill wrongly, but such a pose is refused before refinement (`min_depth_m`).
    finite = np.isfinite(starts).all(axis=1) & np.isfinite(ends).all(axis=1)
    starts, ends = starts[finite], ends[finite]
    y_low, y_high = np.minimum(starts[:, 1], ends[:, 1]), np.maximum(starts[:, 1], ends[:, 1])
    # Rows whose centre y satisfies y_low <= y < y_high: half open, so a vertex two edges share counts once.
    top = np.clip(np.ceil(y_low), 0, h).astype(np.int64)
    bottom = np.clip(np.ceil(y_high) - 1, -1, h - 1).astype(np.int64)
    rows_spanned = np.maximum(bottom - top + 1, 0)
    if not rows_spanned.any():
        return mask
    edge = np.repeat(np.arange(len(starts)), rows_spanned)
    row = np.arange(len(edge)) - np.repeat(np.cumsum(rows_spanned) - rows_spanned, rows_spanned) + top[edge]
    s, e = starts[edge], ends[edge]
    x = s[:, 0] + (row - s[:, 1]) / (e[:, 1] - s[:, 1]) * (e[:, 0] - s[:, 0])
    column = np.clip(np.ceil(x), 0, w).astype(np.int64)  # the first pixel whose centre lies right of the crossing
    downward = e[:, 1] > s[:, 1]
    r0, r1 = int(row.min()), int(row.max()) + 1
    c0, c1 = int(column.min()), int(column.max())
    if c0 == c1:
        return mask
    cell = (row - r0) * (c1 - c0 + 1) + column - c0
    cells = (r1 - r0) * (c1 - c0 + 1)
    # Integer counts of the +1 and -1 crossings: a third of the time of one weighted (float) bincount and its float cumsum.
    steps = np.bincount(cell[downward], minlength=cells) - np.bincount(cell[~downward], minlength=cells)
    winding = np.cumsum(steps.reshape(r1 - r0, c1 - c0 + 1)[:, : c1 - c0], axis=1)
    mask[r0:r1, c0:c1] = winding != 0
    return mask


def run_lengths(silhouette: NDArray[np.uint8], uv: NDArray[np.float64], normals: NDArray[np.float64]) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """For outline points `uv` with outward `normals`: how many pixels the silhouette stays 1 along the
    inward normal and 0 along the outward one (off the image a run goes on, since the outline there is
    cut, not ended); infinite where it does not end within RUN_CAP_PX. Sampled pixel by pixel near the
    point, where a thin part's width matters, then coarser (a run matters only to within a line's sample
    spacing, and long runs only to the coarse lines); a run ends midway between its last sample and the next."""
    runs = []
    for sign, value in ((-1.0, 1), (1.0, 0)):
        samples = uv[:, None, :] + sign * RUN_SAMPLES_PX[None, :, None] * normals[:, None, :]
        state = _inside(silhouette, samples.reshape(-1, 2)).reshape(len(uv), len(RUN_SAMPLES_PX))
        ended = (state >= 0) & (state != value)
        ended[:, 0] = False  # a pixel off the point may still be one its own edge crosses (drawn into the silhouette)
        first = np.argmax(ended, axis=1)  # at least 1 where the run ends: the first column never does
        midway = 0.5 * (RUN_SAMPLES_PX[first - 1] + RUN_SAMPLES_PX[first])
        runs.append(np.where(ended.any(axis=1), midway, np.inf))
    return runs[0], runs[1]


def _inside(mask: NDArray[np.uint8], uv: NDArray[np.float64]) -> NDArray[np.int64]:
    """1 where the (rounded) pixel is inside the mask, 0 elsewhere, -1 outside the image."""
    h, w = mask.shape
    x, y = np.round(uv[:, 0]).astype(int), np.round(uv[:, 1]).astype(int)
    valid = (x >= 0) & (x < w) & (y >= 0) & (y < h)
    result = np.full(len(uv), -1, np.int64)
    result[valid] = mask[y[valid], x[valid]]
    return result
