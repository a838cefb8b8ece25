"""Object library and mesh loading: dimensions, mass properties, symmetries, bad inputs."""

import shutil

import numpy as np
import pytest
import trimesh
import yaml
from scipy.spatial import cKDTree

from maris_vision.errors import MarisError
from maris_vision.objects.library import generate
from maris_vision.objects.model import list_objects, load_object, symmetry_transforms
from maris_vision.paths import OBJECTS_DIR

LIBRARY = ["amphora", "box", "can", "pipe_grey", "pipe_orange", "t_junction", "valve_wheel"]


def _max_pairwise(v):
    return max(np.linalg.norm(v - p, axis=1).max() for p in v)


def test_library_is_listed():
    assert set(LIBRARY) <= set(list_objects())


@pytest.mark.parametrize("name", LIBRARY)
def test_library_object_loads_consistently(name):
    m = load_object(name)
    assert m.source == "library" and m.name == name
    assert m.vertices.shape[1] == 3 and len(m.faces) <= 5000
    # Diameter (BOP): the largest distance between any two vertices.
    assert m.diameter_m == pytest.approx(_max_pairwise(m.vertices), abs=1e-5)
    assert np.allclose(m.extents_m, np.ptp(m.vertices, axis=0), atol=1e-5)
    assert np.all(np.linalg.eigvalsh(m.inertia) > 0) and np.allclose(m.inertia, m.inertia.T)
    mesh = trimesh.Trimesh(m.vertices, m.faces)
    assert mesh.is_watertight
    # Frame at the centre of mass; mass matches the volume at the stated density.
    assert np.abs(mesh.center_mass).max() < 1e-3
    density = yaml.safe_load((OBJECTS_DIR / name / "object.yaml").read_text())["density_kg_m3"]
    assert m.mass_kg == pytest.approx(density * mesh.volume, rel=1e-4)  # the mesh file rounds vertices
    assert len(m.rgba) == 4
    for T in m.symmetries_discrete:
        assert np.allclose(T[:3, :3] @ T[:3, :3].T, np.eye(3), atol=1e-6)


def test_pipe_dimensions():
    pipe = load_object("pipe_orange")
    outer_d = 2 * np.linalg.norm(pipe.vertices[:, :2], axis=1).max()
    assert outer_d == pytest.approx(0.1, rel=0.02)
    assert np.ptp(pipe.vertices[:, 2]) == pytest.approx(1.0, rel=0.02)
    inner_r = np.linalg.norm(pipe.vertices[:, :2], axis=1).min()
    assert 0.006 <= 0.05 - inner_r <= 0.008  # wall thickness: a hollow tube
    grey = load_object("pipe_grey")
    assert np.array_equal(grey.vertices, pipe.vertices) and grey.rgba != pipe.rgba


@pytest.mark.parametrize("name", ["pipe_orange", "can", "box", "amphora", "valve_wheel", "t_junction"])
def test_symmetries_map_the_vertex_set_onto_itself(name):
    m = load_object(name)
    transforms = symmetry_transforms(m, n_continuous=36)
    assert np.allclose(transforms[0], np.eye(4))
    tree = cKDTree(m.vertices)
    # The tessellations are regular with angular steps dividing 10 degrees: the map is exact.
    tol = 1e-4
    for T in transforms:
        dist, _ = tree.query(m.vertices @ T[:3, :3].T + T[:3, 3])
        assert dist.max() < tol


def test_symmetry_counts():
    assert len(symmetry_transforms(load_object("pipe_orange"), 36)) == 72  # 36 rotations x flip
    assert len(symmetry_transforms(load_object("box"))) == 4
    assert len(symmetry_transforms(load_object("valve_wheel"))) == 8
    assert len(symmetry_transforms(load_object("amphora"), 12)) == 12


def test_generator_reproduces_committed_library(tmp_path):
    """`python -m maris_vision.objects.library` regenerates the committed files byte for byte."""
    for folder in generate(tmp_path):
        for path in folder.iterdir():
            assert path.read_bytes() == (OBJECTS_DIR / folder.name / path.name).read_bytes(), path


@pytest.mark.parametrize("suffix", [".ply", ".stl", ".obj"])
def test_new_mesh_file_loads(tmp_path, suffix):
    mesh = trimesh.creation.box(extents=[0.2, 0.1, 0.05])
    mesh.apply_translation([0.3, 0.0, 0.0])  # a file frame away from the centre of mass
    path = tmp_path / f"part{suffix}"
    mesh.export(path)
    m = load_object(path)
    assert m.source == "mesh" and m.name == "part"
    assert m.diameter_m == pytest.approx(np.linalg.norm([0.2, 0.1, 0.05]), rel=1e-6)
    assert np.allclose(m.extents_m, [0.2, 0.1, 0.05])
    assert m.mass_kg == pytest.approx(1200 * 0.2 * 0.1 * 0.05, rel=1e-6)
    assert np.allclose(m.center_of_mass, [0.3, 0, 0], atol=1e-9)
    assert np.all(np.linalg.eigvalsh(m.inertia) > 0)
    # Its symmetries are found from the mesh: a box's three half turns, about its centre, not the file origin.
    transforms = symmetry_transforms(m)
    assert len(transforms) == 4 and all(np.allclose(T[:3, :3] @ [0.3, 0, 0] + T[:3, 3], [0.3, 0, 0]) for T in transforms)
    # Its resting pose lies it on its largest face.
    assert abs(abs(m.R_rest[2] @ [0, 0, 1]) - 1) < 1e-6


def test_open_mesh_falls_back_to_hull(tmp_path):
    sphere = trimesh.creation.icosphere(subdivisions=2, radius=0.1)
    open_mesh = trimesh.Trimesh(sphere.vertices, sphere.faces[:-10])
    path = tmp_path / "open.stl"
    open_mesh.export(path)
    m = load_object(path)
    assert m.mass_kg == pytest.approx(1200 * sphere.convex_hull.volume, rel=0.05)


def test_bad_inputs_raise_maris_error(tmp_path):
    with pytest.raises(MarisError, match="unknown object 'no_such_thing'"):
        load_object("no_such_thing")
    with pytest.raises(MarisError, match="no such file") as err:
        load_object(tmp_path / "missing.obj")
    assert err.value.path == tmp_path / "missing.obj"
    empty = tmp_path / "empty.obj"
    empty.write_text("# nothing\n")
    with pytest.raises(MarisError) as err:
        load_object(empty)
    assert str(empty) in str(err.value)
    garbage = tmp_path / "garbage.stl"
    garbage.write_bytes(b"\x00\x01 definitely not an stl")
    with pytest.raises(MarisError) as err:
        load_object(garbage)
    assert str(garbage) in str(err.value)
    with pytest.raises(MarisError, match="not an object file"):
        (tmp_path / "notes.txt").write_text("x")
        load_object(tmp_path / "notes.txt")


def test_bad_object_yaml_raises_maris_error(tmp_path):
    folder = tmp_path / "broken"
    folder.mkdir()
    (folder / "mesh.obj").write_text((OBJECTS_DIR / "box" / "mesh.obj").read_text())
    (folder / "object.yaml").write_text("name: broken\nmesh: mesh.obj\nrgba: [1, 0, 0]\n")
    with pytest.raises(MarisError, match="bad object description: rgba: expected 4 finite numbers") as err:
        load_object(folder)
    assert err.value.path == folder / "object.yaml"


def _set(key, value):
    """An edit of a parsed object.yaml that sets a (dotted, indexed) key to a value."""

    def edit(info):
        *parents, last = key.replace("[", ".").replace("]", "").split(".")
        for part in parents:
            info = info[int(part)] if part.isdigit() else info[part]
        info[last] = value

    return edit


# Each mistake in the pipe's object.yaml, and the key its error must name.
BROKEN_YAML = {
    "material.shinyness": _set("material.shinyness", 0.4),  # a typo MjSpec would refuse
    "material.specular": _set("material.specular", "shiny"),
    "rest_quat_xyzw": _set("rest_quat_xyzw", [0, 0, 0, 0]),
    "collision[2].quat_xyzw": _set("collision[2].quat_xyzw", [0, 0, 0, 0]),
    "collision[0].size": _set("collision[0].size", [0.01, 0.5]),  # a box takes 3 numbers
    "collision[1].type": _set("collision[1].type", "cone"),
    "symmetries_continuous[0].axis": _set("symmetries_continuous[0].axis", [0, 0, 0]),
    "mass_kg": _set("mass_kg", "heavy"),
    "extents_m": _set("extents_m", [0.1, 0.1]),
}


@pytest.mark.parametrize("key", BROKEN_YAML)
def test_object_yaml_mistakes_name_the_file_and_key(tmp_path, key):
    info = yaml.safe_load((OBJECTS_DIR / "pipe_orange" / "object.yaml").read_text())
    BROKEN_YAML[key](info)
    shutil.copy(OBJECTS_DIR / "pipe_orange" / "mesh.obj", tmp_path / "mesh.obj")
    path = tmp_path / "object.yaml"
    path.write_text(yaml.safe_dump(info))
    with pytest.raises(MarisError, match="bad object description") as err:
        load_object(path)
    assert err.value.path == path and f"{key}:" in str(err.value)
