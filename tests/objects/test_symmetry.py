"""Symmetries found from mesh files: known groups, the 1 % tolerance, the library, and their use downstream."""

import json

import numpy as np
import pytest
import trimesh
from shapes import box, cylinder, near_square_box, rock, stepped_cylinder, wheel

from maris_vision.datasets.bop import BopStereoDataset, write_models
from maris_vision.datasets.metrics import Symmetry, pose_error
from maris_vision.geometry import make_T, rotation_about_axis
from maris_vision.objects.model import ObjectModel, list_objects, load_object
from maris_vision.objects.symmetry import find_symmetries
from maris_vision.perception.body import Body
from maris_vision.perception.quality import UNCONSTRAINED_ROTATION_VAR, covariance_cam

Z = np.array([0.0, 0.0, 1.0])


def _file(tmp_path, mesh: trimesh.Trimesh, name: str) -> ObjectModel:
    path = tmp_path / name
    mesh.export(path)
    return load_object(path)


def _turn_angle_about(R, axis) -> float | None:
    """The angle of R in degrees if it is a turn about `axis`, else None."""
    if not np.allclose(R @ axis, axis, atol=1e-6):
        return None
    return float(np.degrees(np.arccos(np.clip((np.trace(R) - 1) / 2, -1, 1))))


def _fixes(T, point) -> bool:
    return bool(np.allclose(T[:3, :3] @ point + T[:3, 3], point, atol=1e-6))


def test_a_cylinder_turns_freely_about_its_axis_and_flips_end_for_end(tmp_path):
    m = _file(tmp_path, cylinder(), "cylinder.ply")
    assert len(m.symmetries_continuous) == 1
    assert np.allclose(m.symmetries_continuous[0].axis, Z) and np.allclose(m.symmetries_continuous[0].offset, 0, atol=1e-9)
    (flip,) = m.symmetries_discrete
    assert np.allclose(flip[:3, :3] @ Z, -Z) and _fixes(flip, np.zeros(3))


def test_a_box_with_three_different_sides_has_three_half_turns_about_its_centre(tmp_path):
    m = _file(tmp_path, box(), "box.obj")
    assert m.symmetries_continuous == []
    rotations = sorted(tuple(np.diag(T[:3, :3]).round(9)) for T in m.symmetries_discrete)
    assert rotations == [(-1, -1, 1), (-1, 1, -1), (1, -1, -1)]
    assert all(_fixes(T, [0.1, -0.03, 0.02]) for T in m.symmetries_discrete)  # its centre, not the file origin


def test_a_five_spoke_wheel_has_its_five_fold_turns_and_five_flips(tmp_path):
    m = _file(tmp_path, wheel(5), "wheel.ply")
    assert m.symmetries_continuous == []
    angles = sorted(a for T in m.symmetries_discrete if (a := _turn_angle_about(T[:3, :3], Z)) is not None)
    assert angles == pytest.approx([72, 72, 144, 144])  # +-72 and +-144 degrees
    flips = [T for T in m.symmetries_discrete if np.allclose(T[:3, :3] @ Z, -Z)]
    assert len(flips) == 5 and len(m.symmetries_discrete) == 9
    spokes = [rotation_about_axis(Z, 2 * np.pi * k / 5)[:, 0] for k in range(5)]
    for T in flips:  # each flip axis runs along one spoke (odd n: and between the opposite two)
        axis = np.linalg.eigh(T[:3, :3])[1][:, -1]
        assert max(abs(axis @ s) for s in spokes) == pytest.approx(1.0, abs=1e-6)


def test_a_four_spoke_wheel_finds_the_library_wheels_group(tmp_path):
    m = _file(tmp_path, wheel(4), "wheel4.stl")
    assert len(m.symmetries_discrete) == 7 and m.symmetries_continuous == []


def test_an_asymmetric_rock_has_no_symmetry(tmp_path):
    m = _file(tmp_path, rock(), "rock.ply")
    assert m.symmetries_continuous == [] and m.symmetries_discrete == []


@pytest.mark.parametrize(("step_m", "flips"), [(0.0003, 1), (0.01, 0)])  # 0.1 % and 3.2 % of the 0.32 m diameter
def test_an_end_for_end_flip_is_accepted_within_one_percent_of_the_diameter_only(tmp_path, step_m, flips):
    m = _file(tmp_path, stepped_cylinder(step_m), "stepped.ply")
    assert len(m.symmetries_continuous) == 1 and np.allclose(m.symmetries_continuous[0].axis, Z)
    assert len(m.symmetries_discrete) == flips


@pytest.mark.parametrize(("difference_m", "count"), [(0.001, 7), (0.008, 3)])  # 0.4 % and 3.3 % of the diameter
def test_a_bar_is_four_fold_when_its_section_is_square_within_tolerance(tmp_path, difference_m, count):
    m = _file(tmp_path, near_square_box(difference_m), "bar.obj")
    assert len(m.symmetries_discrete) == count
    X = np.array([1.0, 0.0, 0.0])
    quarter_turns = [T for T in m.symmetries_discrete if _turn_angle_about(T[:3, :3], X) == pytest.approx(90)]
    assert len(quarter_turns) == (2 if count == 7 else 0)


def test_a_cube_has_the_octahedral_group():
    cube = trimesh.creation.box(extents=(0.1, 0.1, 0.1))
    found = find_symmetries(np.asarray(cube.vertices), np.asarray(cube.faces), np.sqrt(3) * 0.1)
    assert found.continuous == [] and len(found.discrete) == 23


def test_a_sphere_is_symmetric_about_every_axis_and_reports_one(tmp_path, caplog):
    with caplog.at_level("WARNING"):
        m = _file(tmp_path, trimesh.creation.icosphere(subdivisions=3, radius=0.1), "ball.ply")
    assert len(m.symmetries_continuous) == 1 and np.allclose(m.symmetries_continuous[0].axis, Z)
    assert "every axis" in caplog.text and "ball.ply" in caplog.text


def test_symmetries_are_logged_naming_the_file(tmp_path, caplog):
    with caplog.at_level("INFO", logger="maris_vision.objects.model"):
        _file(tmp_path, cylinder(sections=48), "logged.obj")
    assert "logged.obj" in caplog.text and "continuous axis [0.0, 0.0, 1.0]" in caplog.text


def _same_group(a: ObjectModel, b: ObjectModel) -> bool:
    """Whether two models' symmetries are the same motions (axes as lines; flips up to a turn about the axis)."""
    if len(a.symmetries_continuous) != len(b.symmetries_continuous) or len(a.symmetries_discrete) != len(b.symmetries_discrete):
        return False
    for s, t in zip(a.symmetries_continuous, b.symmetries_continuous, strict=True):
        d = s.offset - t.offset
        if abs(abs(s.axis @ t.axis) - 1) > 1e-6 or np.linalg.norm(d - (d @ s.axis) * s.axis) > 1e-4:
            return False
    axis = a.symmetries_continuous[0].axis if a.symmetries_continuous else None
    for T in a.symmetries_discrete:
        def same(U, T=T):
            if axis is None:
                return np.allclose(T, U, atol=1e-4)
            return _turn_angle_about(T[:3, :3].T @ U[:3, :3], axis) is not None
        if not any(same(U) for U in b.symmetries_discrete):
            return False
    return True


@pytest.mark.parametrize("name", list_objects())
def test_the_library_meshes_give_the_symmetries_object_yaml_records(name):
    recorded = load_object(name)
    found = load_object(recorded.mesh_path)  # the same mesh as a file of its own
    assert _same_group(recorded, found), (recorded.symmetries_continuous, found.symmetries_continuous, len(found.symmetries_discrete))


def test_a_mesh_files_symmetry_reaches_models_info_and_the_metrics(tmp_path):
    m = _file(tmp_path, cylinder(), "lathe.ply")
    write_models(tmp_path / "ds", [m])
    info = json.loads((tmp_path / "ds" / "models" / "models_info.json").read_text())["1"]
    assert info["symmetries_continuous"] == [{"axis": [0.0, 0.0, 1.0], "offset": [0.0, 0.0, 0.0]}]
    assert len(info["symmetries_discrete"]) == 1
    stored = BopStereoDataset(tmp_path / "ds", "test").model(1)
    T_gt = make_T(rotation_about_axis([1, 0, 0], 0.4), [0.1, 0.0, 1.2])
    spun = T_gt @ make_T(rotation_about_axis(Z, 1.1), np.zeros(3))
    rotation_deg, translation_m = pose_error(spun, T_gt, Symmetry.of(stored))
    assert rotation_deg == pytest.approx(0, abs=1e-6) and translation_m == pytest.approx(0, abs=1e-9)
    assert pose_error(spun, T_gt)[0] == pytest.approx(np.degrees(1.1))  # without the symmetry the spin counts


def test_the_tracker_reports_a_found_spin_as_unconstrained(tmp_path):
    body = Body(_file(tmp_path, cylinder(), "spinner.ply"))
    assert len(body.symmetry_axes) == 1 and np.allclose(body.symmetry_axes[0], Z)
    # Information about every direction, the spin included (what a faceted mesh would claim).
    A = np.random.default_rng(0).normal(size=(6, 6))
    H = 1e6 * (A @ A.T + np.eye(6))
    R_cam_obj = rotation_about_axis([1, 1, 0], 0.7)
    cov = covariance_cam(H, R_cam_obj, 1.0, body.symmetry_axes)
    spin_cam = R_cam_obj @ Z
    assert spin_cam @ cov[3:, 3:] @ spin_cam > 0.5 * UNCONSTRAINED_ROTATION_VAR
    across = R_cam_obj @ [1.0, 0.0, 0.0]
    assert across @ cov[3:, 3:] @ across < 1e-5  # the other rotations stay as well known as H says
