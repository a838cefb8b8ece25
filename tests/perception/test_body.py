"""The body's silhouette: filled from its oriented outline edges, holes only where the body has one."""

import cv2
import numpy as np
import pytest
import trimesh

from maris_vision.errors import MarisError
from maris_vision.geometry import make_T, rotation_about_axis
from maris_vision.objects.model import load_object
from maris_vision.paths import DEFAULT_RIG
from maris_vision.perception.body import Body, camera_centre, fill_outline, projection
from maris_vision.rig import StereoRig

RIG = StereoRig.load(DEFAULT_RIG)


def _square(x0: float, y0: float, x1: float, y1: float, clockwise: bool = False) -> tuple[np.ndarray, np.ndarray]:
    """The four directed edges (starts, ends) of an axis-aligned square."""
    corners = np.array([[x0, y0], [x1, y0], [x1, y1], [x0, y1]], float)
    if clockwise:
        corners = corners[::-1]
    return corners, np.roll(corners, -1, axis=0)


def _union_of_front_faces(body: Body, T: np.ndarray) -> np.ndarray:
    """The reference: every front face drawn on its own (slow, but a union by construction)."""
    R, t = T[:3, :3], T[:3, 3]
    front = np.einsum("ij,ij->i", body.face_normals, R.T @ (camera_centre(RIG.P1) - t) - body.face_centres) > 0
    uv = projection(RIG.P1, body.vertices @ R.T + t)
    mask = np.zeros((RIG.size[1], RIG.size[0]), np.uint8)
    for triangle in np.round(uv[body.faces[front]] * 16).astype(np.int32):
        cv2.fillConvexPoly(mask, triangle, 1, lineType=cv2.LINE_8, shift=4)
    return mask.astype(bool)


def test_an_outline_fills_the_pixels_whose_centres_it_encloses():
    mask = fill_outline(*_square(10.2, 20.2, 30.7, 40.7), (64, 48))
    expected = np.zeros((48, 64), bool)
    expected[21:41, 11:31] = True
    np.testing.assert_array_equal(mask.astype(bool), expected)
    np.testing.assert_array_equal(fill_outline(*_square(10.2, 20.2, 30.7, 40.7, clockwise=True), (64, 48)), mask)


def test_overlapping_layers_do_not_punch_holes_and_a_reversed_loop_does():
    (a0, a1), (b0, b1) = _square(5, 5, 30, 30), _square(15, 15, 40, 40)
    union = fill_outline(np.r_[a0, b0], np.r_[a1, b1], (48, 48)).astype(bool)
    assert union[20, 20] and union[10, 10] and union[35, 35] and not union[10, 35]
    (h0, h1) = _square(12, 12, 22, 22, clockwise=True)
    ring = fill_outline(np.r_[a0, h0], np.r_[a1, h1], (48, 48)).astype(bool)
    assert ring[8, 8] and not ring[17, 17]


def test_an_outline_beyond_the_image_fills_the_part_inside():
    mask = fill_outline(*_square(-100.0, -50.0, 20.5, 1e6), (64, 48)).astype(bool)
    assert mask[:, :21].all() and not mask[:, 21:].any()


@pytest.mark.parametrize(("name", "R"), [
    ("amphora", rotation_about_axis([1.0, 0.0, 0.0], 2.4)),  # looking into the mouth: its inside is a second layer
    ("pipe_orange", rotation_about_axis([1.0, 0.0, 0.0], 0.15)),  # nearly down the bore: a real hole
])  # fmt: skip
def test_the_silhouette_is_the_union_of_the_front_faces(name, R):
    body = Body(load_object(name))
    T = make_T(R, [0.02, -0.01, 0.9])
    reference = _union_of_front_faces(body, T)
    silhouette = body.silhouette(T, RIG.P1, RIG.size).astype(bool)
    iou = np.count_nonzero(silhouette & reference) / np.count_nonzero(silhouette | reference)
    assert iou > 0.98
    # Nothing the reference covers is missing beyond its edge pixels (no hole punched by a second layer).
    inner = cv2.erode(reference.astype(np.uint8), np.ones((3, 3), np.uint8)).astype(bool)
    assert np.count_nonzero(inner & ~silhouette) == 0


def test_the_pipe_seen_down_its_bore_has_a_hole():
    body = Body(load_object("pipe_orange"))
    T = make_T(np.eye(3), [0.0, 0.0, 0.9])  # the pipe's axis is the object's z: along the line of sight
    silhouette = body.silhouette(T, RIG.P1, RIG.size)
    u, v = projection(RIG.P1, T[:3, 3][None])[0].round().astype(int)
    assert silhouette[v, u] == 0 and silhouette[v, u + 45] == 1  # the bore's radius is 43 mm, ~40 px here


def test_an_inconsistently_wound_mesh_is_refused(tmp_path):
    box = trimesh.creation.box([0.1, 0.1, 0.1])
    faces = box.faces.copy()
    faces[0] = faces[0, ::-1]  # one face turned inside out: still watertight
    path = tmp_path / "flipped_box.obj"
    trimesh.Trimesh(box.vertices, faces, process=False).export(path)
    with pytest.raises(MarisError, match="consistently oriented"):
        Body(load_object(path))


@pytest.mark.parametrize("name", ["pipe_orange", "amphora"])
def test_the_hull_vertices_span_the_same_image_box_and_depths_as_all_vertices(name):
    body = Body(load_object(name))
    assert len(body.hull_vertices) < len(body.vertices) / 3
    rng = np.random.default_rng(1)
    for _ in range(50):
        T = make_T(rotation_about_axis(rng.normal(size=3), rng.uniform(0, np.pi)), [*rng.normal(0, 0.2, 2), rng.uniform(0.5, 3.0)])
        every, hull = (points @ T[:3, :3].T + T[:3, 3] for points in (body.vertices, body.hull_vertices))
        uv_hull, uv_every = projection(RIG.P1, hull), projection(RIG.P1, every)
        np.testing.assert_array_equal(uv_hull.min(axis=0), uv_every.min(axis=0))
        np.testing.assert_array_equal(uv_hull.max(axis=0), uv_every.max(axis=0))
        assert (hull[:, 2].min(), hull[:, 2].max()) == (every[:, 2].min(), every[:, 2].max())
