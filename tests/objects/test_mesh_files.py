"""Bad mesh files: open, degenerate, in millimetres, implausibly sized, empty; each message names the file."""

import numpy as np
import pytest
import trimesh

from maris_vision.errors import MarisError
from maris_vision.objects.meshing import mesh_diameter
from maris_vision.objects.model import load_object


def _write(tmp_path, mesh: trimesh.Trimesh, name: str):
    path = tmp_path / name
    mesh.export(path)
    return path


def test_an_open_mesh_warns_that_its_mass_comes_from_the_convex_hull(tmp_path, caplog):
    sphere = trimesh.creation.icosphere(subdivisions=2, radius=0.1)
    path = _write(tmp_path, trimesh.Trimesh(sphere.vertices, sphere.faces[:-10]), "open.stl")
    with caplog.at_level("WARNING"):
        m = load_object(path)
    assert str(path) in caplog.text and "convex hull" in caplog.text
    assert m.mass_kg == pytest.approx(1200 * sphere.convex_hull.volume, rel=0.05)


def test_degenerate_faces_are_removed_with_a_warning_naming_the_file_and_the_count(tmp_path, caplog):
    box = trimesh.creation.box(extents=(0.2, 0.1, 0.05))
    # Two slivers: the midpoint of an edge joined to that edge's ends (zero area), a fold no renderer can shade.
    a, b = box.edges_unique[0]
    vertices = np.vstack([box.vertices, (box.vertices[a] + box.vertices[b]) / 2])
    mid = len(vertices) - 1
    faces = np.vstack([box.faces, [[a, b, mid], [b, a, mid]]])
    path = tmp_path / "slivers.obj"
    path.write_text("".join(f"v {x} {y} {z}\n" for x, y, z in vertices) + "".join(f"f {i + 1} {j + 1} {k + 1}\n" for i, j, k in faces))
    with caplog.at_level("WARNING"):
        m = load_object(path)
    assert f"{path}: removed 2 degenerate" in caplog.text
    assert len(m.faces) == 12 and len(m.vertices) == 8
    assert m.mass_kg == pytest.approx(1200 * 0.2 * 0.1 * 0.05, rel=1e-6)  # closed again: mass from its volume
    assert len(m.symmetries_discrete) == 3


def test_a_mesh_of_only_degenerate_faces_is_an_error_naming_the_file(tmp_path):
    path = tmp_path / "flat.obj"
    path.write_text("v 0 0 0\nv 0.1 0 0\nv 0.2 0 0\nf 1 2 3\n")
    with pytest.raises(MarisError, match="degenerate") as err:
        load_object(path)
    assert err.value.path == path


def test_a_mesh_in_millimetres_is_scaled_with_a_warning(tmp_path, caplog):
    path = _write(tmp_path, trimesh.creation.box(extents=(200.0, 100.0, 50.0)), "part_mm.ply")
    with caplog.at_level("WARNING"):
        m = load_object(path)
    assert str(path) in caplog.text and "millimetres assumed" in caplog.text
    assert m.diameter_m == pytest.approx(np.linalg.norm([0.2, 0.1, 0.05]), rel=1e-9)
    assert m.mass_kg == pytest.approx(1200 * 0.2 * 0.1 * 0.05, rel=1e-6)


@pytest.mark.parametrize("size", [5.0, 0.004, 5000.0])  # 5 m or 5 mm; 4 mm or 4 um; 5 km or 5 m
def test_an_implausible_size_in_either_unit_is_an_error_naming_file_diameter_and_option(tmp_path, size):
    path = _write(tmp_path, trimesh.creation.box(extents=(size, size, size)), "odd.stl")
    with pytest.raises(MarisError) as err:
        load_object(path)
    message = str(err.value)
    assert str(path) in message and "mesh_unit_m" in message and f"{np.sqrt(3) * size:.4g}" in message


def test_an_explicit_unit_disables_the_guess(tmp_path):
    path = _write(tmp_path, trimesh.creation.box(extents=(5.0, 2.0, 1.0)), "hull_section.obj")
    assert load_object(path, mesh_unit_m=1.0).diameter_m == pytest.approx(np.sqrt(30))
    cm = _write(tmp_path, trimesh.creation.box(extents=(20.0, 10.0, 5.0)), "part_cm.obj")
    assert load_object(cm).diameter_m == pytest.approx(np.linalg.norm([0.02, 0.01, 0.005]))  # the guess: millimetres
    assert load_object(cm, mesh_unit_m=0.01).diameter_m == pytest.approx(np.linalg.norm([0.2, 0.1, 0.05]))


@pytest.mark.parametrize("text", ["# nothing\n", "v 0 0 0\nv 1 0 0\nv 0 1 0\n"])
def test_a_mesh_without_faces_is_an_error_naming_the_file(tmp_path, text):
    path = tmp_path / "empty.obj"
    path.write_text(text)
    with pytest.raises(MarisError, match="no triangles") as err:
        load_object(path)
    assert err.value.path == path and str(path) in str(err.value)


def test_the_diameter_is_the_largest_vertex_distance_for_solid_flat_and_straight_vertex_sets():
    """On the hull of a solid, in the plane of a flat set (50 000 vertices, no 3-D hull), along a line, and for one point."""
    assert mesh_diameter(trimesh.creation.box((0.1, 0.2, 0.3)).vertices) == pytest.approx(np.linalg.norm([0.1, 0.2, 0.3]))
    corners = np.array([[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [1.0, 1.0, 0.0]])
    inside = np.c_[np.random.default_rng(0).uniform(0.1, 0.9, (50_000, 2)), np.zeros(50_000)]
    assert mesh_diameter(np.vstack([inside, corners])) == pytest.approx(np.sqrt(2))
    assert mesh_diameter(np.c_[np.linspace(0, 2, 1000), np.zeros((1000, 2))]) == pytest.approx(2.0)
    assert mesh_diameter(corners[:3]) == pytest.approx(np.sqrt(2)) and mesh_diameter(np.zeros((5, 3))) == 0.0
