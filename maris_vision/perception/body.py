"""The tracked body: the object's mesh prepared for the modalities (silhouette edges, surface samples).

The contour the region modality needs is computed exactly for the current pose, not from a sparse
set of pre-rendered views: the mesh's silhouette edges (edges between a face turned towards the
camera and one turned away) are projected, the silhouette is filled, and only the edges on its
outer boundary are kept (a hollow pipe's bore is not part of the outline). Sample points on those
edges, with their outward image normals, are the contour points of this frame.
"""

from __future__ import annotations

from dataclasses import dataclass

import cv2
import numpy as np
import trimesh
from numpy.typing import NDArray

from maris_vision.errors import MarisError
from maris_vision.objects import ObjectModel

_OUTSIDE_TEST_PX = 2.0  # how far off the edge the filled silhouette is probed to tell outer edges
FILL_TRIANGLES = 1000  # the silhouette is filled from a mesh decimated to this size (one draw call each)
FIXED_POINT_LIMIT = 2.0**30  # silhouette vertices beyond this (1/16 px units) are not drawn: int32 would wrap them


@dataclass(frozen=True)
class Contour:
    """Contour points of the body seen by one camera: object-frame 3-D points and image normals."""

    points_obj: NDArray[np.float64]  # (N,3) on the mesh, object frame
    uv: NDArray[np.float64]  # (N,2) their projections at the pose they were computed for
    normals_uv: NDArray[np.float64]  # (N,2) unit outward normals of the silhouette, image plane
    silhouette: NDArray[np.uint8]  # (H,W) filled silhouette at that pose, 1 inside


def projection(P: NDArray[np.float64], X: NDArray[np.float64]) -> NDArray[np.float64]:
    """Pixels of (N,3) points in the rectified left frame seen by the rectified camera with 3x4 matrix P."""
    uvw = X @ P[:, :3].T + P[:, 3]
    return uvw[:, :2] / uvw[:, 2:3]


def camera_centre(P: NDArray[np.float64]) -> NDArray[np.float64]:
    """The optical centre of a rectified camera in the rectified left frame (the right one sits at +B on x)."""
    return np.array([-P[0, 3] / P[0, 0], -P[1, 3] / P[1, 1], 0.0])


class Body:
    """An object model with the mesh topology and samples the modalities use."""

    def __init__(self, model: ObjectModel, surface_points: int = 800, seed: int = 0):
        """Check the mesh (watertight, so its silhouette is well defined) and precompute edges and samples."""
        mesh = trimesh.Trimesh(np.asarray(model.vertices, float), np.asarray(model.faces, np.int64), process=False)
        if not mesh.is_watertight:
            raise MarisError(f"the mesh of {model.name!r} is not watertight, so its outline is undefined", model.mesh_path)
        self.model = model
        self.vertices = np.asarray(mesh.vertices, float)
        self.faces = np.asarray(mesh.faces, np.int64)
        self.face_normals = np.asarray(mesh.face_normals, float)
        self.face_centres = self.vertices[self.faces].mean(axis=1)
        edges = np.sort(mesh.edges, axis=1)  # one row per face edge, face order (3 per face)
        unique, inverse = np.unique(edges, axis=0, return_inverse=True)
        order = np.argsort(inverse.ravel(), kind="stable")
        self.edges = unique  # (E,2) vertex indices
        self.edge_faces = (order // 3).reshape(-1, 2)  # the two faces of each edge (watertight: exactly two)
        points, faces = trimesh.sample.sample_surface(mesh, surface_points, seed=seed)
        self.surface_points = np.asarray(points, float)
        self.surface_normals = self.face_normals[faces]
        self._fill = _decimated(self.vertices, self.faces, FILL_TRIANGLES)
        lo, hi = self.vertices.min(axis=0), self.vertices.max(axis=0)
        self.centre = 0.5 * (lo + hi)
        self.corners = np.array([[x, y, z] for x in (lo[0], hi[0]) for y in (lo[1], hi[1]) for z in (lo[2], hi[2])])  # bounding box
        self.diameter_m = float(model.diameter_m)
        self.symmetry_axes = [np.asarray(s.axis, float) / np.linalg.norm(s.axis) for s in model.symmetries_continuous]

    def outer_surface(self, tolerance_m: float = 0.001) -> NDArray[np.bool_]:
        """Which surface samples lie on the convex hull (within `tolerance_m`).

        A sample inside it (a pipe's bore, a vessel's inner wall) faces the camera but is hidden by
        the outer wall, so stereo sees that wall there, not the sample: such a partner is always wrong."""
        hull = trimesh.Trimesh(self.vertices, self.faces, process=False).convex_hull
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
        R, t = T_rect_obj[:3, :3], T_rect_obj[:3, 3]
        eye_obj = R.T @ (camera_centre(P) - t)
        front = np.einsum("ij,ij->i", self.face_normals, eye_obj - self.face_centres) > 0
        uv_vertices = projection(P, self.vertices @ R.T + t)
        silhouette = self.silhouette(T_rect_obj, P, size)
        outline = self.edges[front[self.edge_faces[:, 0]] != front[self.edge_faces[:, 1]]]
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
        w, h = size
        keep &= (uv[:, 0] >= 0) & (uv[:, 0] <= w - 1) & (uv[:, 1] >= 0) & (uv[:, 1] <= h - 1)
        normal = np.where(out_pos[:, None] == 1, -normal, normal)  # point from inside to outside
        idx = np.flatnonzero(keep)
        if len(idx) > max_points:
            idx = idx[np.linspace(0, len(idx) - 1, max_points).astype(int)]
        e = outline[edge[idx]]
        points = self.vertices[e[:, 0]] + frac[idx, None] * (self.vertices[e[:, 1]] - self.vertices[e[:, 0]])
        return Contour(points, uv[idx], normal[idx], silhouette)


    def silhouette(self, T_rect_obj: NDArray[np.float64], P: NDArray[np.float64], size: tuple[int, int]) -> NDArray[np.uint8]:
        """The body's filled silhouette (1 inside) seen by camera P, from the decimated fill mesh."""
        vertices, faces, normals, centres = self._fill
        R, t = T_rect_obj[:3, :3], T_rect_obj[:3, 3]
        front = np.einsum("ij,ij->i", normals, R.T @ (camera_centre(P) - t) - centres) > 0
        uv = projection(P, vertices @ R.T + t)
        w, h = size
        mask = np.zeros((h, w), np.uint8)
        # One call per triangle: fillPoly on a list uses the even-odd rule, and overlapping faces
        # (a vessel's inside seen through its mouth) would punch holes into the silhouette.
        triangles = np.round(uv[faces[front]] * 16)  # 1/16 px fixed point (shift=4)
        # A triangle reaching the camera plane projects to coordinates int32 cannot hold (or NaN):
        # cast, they would become arbitrary vertices. Such a pose is refused before refinement
        # anyway (`min_depth_m`); its other triangles still draw.
        drawable = np.all(np.abs(triangles) < FIXED_POINT_LIMIT, axis=(1, 2))
        for triangle in triangles[drawable].astype(np.int32):
            cv2.fillConvexPoly(mask, triangle, 1, lineType=cv2.LINE_8, shift=4)
        return mask


def _decimated(vertices: NDArray[np.float64], faces: NDArray[np.int64], triangles: int) -> tuple[NDArray, NDArray, NDArray, NDArray]:
    """(vertices, faces, face normals, face centres) of the mesh reduced to about `triangles` faces (quadric decimation)."""
    if len(faces) > triangles:
        import open3d as o3d  # only for the decimation, once per body

        mesh = o3d.geometry.TriangleMesh(o3d.utility.Vector3dVector(np.array(vertices)), o3d.utility.Vector3iVector(np.array(faces, np.int32)))
        mesh = mesh.simplify_quadric_decimation(target_number_of_triangles=triangles)
        vertices, faces = np.asarray(mesh.vertices, float), np.asarray(mesh.triangles, np.int64)
    tri = vertices[faces]
    normals = np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0])
    normals /= np.maximum(np.linalg.norm(normals, axis=1, keepdims=True), 1e-15)
    return vertices, faces, normals, tri.mean(axis=1)


def _inside(mask: NDArray[np.uint8], uv: NDArray[np.float64]) -> NDArray[np.int64]:
    """1 where the (rounded) pixel is inside the mask, 0 elsewhere, -1 outside the image."""
    h, w = mask.shape
    x, y = np.round(uv[:, 0]).astype(int), np.round(uv[:, 1]).astype(int)
    valid = (x >= 0) & (x < w) & (y >= 0) & (y < h)
    result = np.full(len(uv), -1, np.int64)
    result[valid] = mask[y[valid], x[valid]]
    return result
