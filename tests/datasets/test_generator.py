"""Dataset generation on the smoke spec: exact ground truth, resumable, deterministic across workers."""

import json

import cv2
import numpy as np
import pytest

from maris_vision.datasets.bop import BopStereoDataset
from maris_vision.datasets.check import check_dataset
from maris_vision.datasets.generator import generate
from maris_vision.errors import MarisError
from maris_vision.geometry import transform_points
from maris_vision.objects.model import load_object
from maris_vision.rig import SIDES


def _files(root):
    return {p.relative_to(root): p.read_bytes() for p in sorted(root.rglob("*")) if p.is_file()}


def test_ground_truth_projects_onto_the_visible_mask_in_every_frame(smoke):
    dataset = BopStereoDataset(smoke, "test")
    rig = dataset.rig()
    model = load_object("pipe_orange")
    checked = 0
    for scene_id in dataset.scenes():
        for sample in dataset.frames(scene_id):
            for side in SIDES:
                gt = sample.gt[side][0]
                p_cam = transform_points(gt.T_cam_obj, model.vertices)
                uv, _ = cv2.projectPoints(p_cam, np.zeros(3), np.zeros(3), sample.K[side], rig.D(side))
                uv = np.round(uv.reshape(-1, 2)).astype(int)
                inside = (uv[:, 0] >= 0) & (uv[:, 0] < rig.image_width) & (uv[:, 1] >= 0) & (uv[:, 1] < rig.image_height)
                u, v, z = uv[inside, 0], uv[inside, 1], p_cam[inside, 2]
                visible = np.abs(sample.depth[side][v, u] - z) < 0.002
                assert visible.sum() > 50
                assert sample.mask_visib[side][0][v, u][visible].mean() > 0.99, (scene_id, sample.im_id, side)
                checked += 1
    assert checked == 2 * 2 * 3


def test_robot_state_has_navigation_noise_and_the_truth_kept_apart(smoke):
    robot = json.loads((smoke / "test" / "000000" / "scene_robot.json").read_text())
    first = robot["images"]["0"]
    nav, true = np.array(first["T_world_vehicle_nav"]).reshape(4, 4), np.array(first["T_world_vehicle_true"]).reshape(4, 4)
    offset = np.linalg.norm(nav[:3, 3] - true[:3, 3])
    assert 0 < offset < 0.2
    assert len(first["joint_angles"]) == len(first["joint_names"]) == 13
    assert robot["water"]["name"] == "coastal"


def test_check_summarises_and_rerun_resumes_without_rendering(smoke):
    summary = check_dataset(smoke)
    assert summary.scenes == 2 and summary.frames == 6
    assert dict(summary.frames_per_water) == {"coastal": 3, "turbid": 3}
    assert all(0.7 < d < 1.7 for d in summary.distances_m)
    assert max(summary.occlusions) <= 0.5 + 1e-9
    assert generate("smoke", smoke) == 0


def test_interrupted_scene_is_redone_and_identical_with_two_workers(smoke, tmp_path):
    out = tmp_path / "again"
    generate("smoke", out, workers=2)
    assert _files(out) == _files(smoke), "same spec and seed, same bytes, whatever the worker count"
    # Interrupt scene 1: no done marker, a frame missing. The rerun redoes it and only it.
    scene1 = out / "test" / "000001"
    (scene1 / "scene_done.json").unlink()
    (scene1 / "rgb_left" / "000002.png").unlink()
    scene0_stamp = (out / "test" / "000000" / "scene_done.json").stat().st_mtime_ns
    with pytest.raises(MarisError, match="unfinished"):
        check_dataset(out)
    assert generate("smoke", out) == 1
    assert (out / "test" / "000000" / "scene_done.json").stat().st_mtime_ns == scene0_stamp
    assert _files(out) == _files(smoke)


def test_truncated_dataset_is_a_clear_error(smoke, tmp_path):
    out = tmp_path / "broken"
    out.mkdir()
    for rel, data in _files(smoke).items():
        (out / rel).parent.mkdir(parents=True, exist_ok=True)
        (out / rel).write_bytes(data)
    (out / "test" / "000000" / "depth_right" / "000001.png").write_bytes(b"\x89PNG truncated")
    with pytest.raises(MarisError) as err:
        check_dataset(out)
    assert "000001.png" in str(err.value)


@pytest.mark.slow  # starts a local Ray cluster; the process-pool generator is in CI's subset
def test_ray_generation_gives_the_same_dataset(smoke, tmp_path):
    out = tmp_path / "ray"
    assert generate("smoke", out, workers=2, ray_address="local") == 2
    assert _files(out) == _files(smoke)


def test_an_object_never_seen_before_given_as_a_mesh_file(tmp_path):
    import trimesh

    from maris_vision.datasets.bop import BopStereoDataset

    trimesh.creation.cylinder(radius=0.06, height=0.3, sections=48).export(tmp_path / "canister.stl")
    spec = tmp_path / "spec.yaml"
    spec.write_text(
        "name: mesh\nseed: 2\nobjects: [canister.stl]\nwater: [clear]\nscenes: 1\nframes_per_scene: 2\ndistance_m: [0.9, 1.2]\n"
    )
    out = tmp_path / "out"
    assert generate(spec, out) == 1
    dataset = BopStereoDataset(out, "test")
    info = dataset.models_info()[1]
    assert info.diameter_m == pytest.approx(np.hypot(0.12, 0.3), rel=1e-3)
    sample = next(dataset.frames(0))
    assert sample.gt["left"][0].visib_fract > 0.5


# Issue 23: at seed 9002 the target of scene 3 overlaps the harbour's clutter at the plan's own draw.
HARBOUR_CLOSE = (
    "name: harbour_close\nseed: 9002\nsplit: val\nworld: harbour\nobjects: [pipe_orange]\nwater: [extreme]\n"
    "scenes: 4\nframes_per_scene: 1\ndistance_m: [0.4, 0.9]\n"
)


def test_a_target_that_collides_is_redrawn_from_the_seed(tmp_path):
    from maris_vision.datasets import generator
    from maris_vision.datasets.bop import BopStereoDataset
    from maris_vision.datasets.spec import load_spec

    path = tmp_path / "harbour_close.yaml"
    path.write_text(HARBOUR_CLOSE)
    spec = load_spec(path)
    assert generator.render_scene(spec, 3, tmp_path / "out") == 1
    sample = next(BopStereoDataset(tmp_path / "out", "val").frames(3))
    assert sample.gt["left"][0].visib_fract > 0.5
    plan = generator.plan_scene(spec, 3)
    target = load_object("pipe_orange")
    first, again = (generator.target_world(spec, plan, target) for _ in range(2))
    assert first.seed != plan.world_seed  # redrawn, not the plan's world
    assert (first.seed, first.objects[0].T_world_obj.tolist()) == (again.seed, again.objects[0].T_world_obj.tolist())


def test_a_target_that_never_fits_names_the_scene_in_plain_numbers(tmp_path, monkeypatch):
    from maris_vision.datasets import generator
    from maris_vision.datasets.spec import load_spec

    path = tmp_path / "harbour_close.yaml"
    path.write_text(HARBOUR_CLOSE)
    spec = load_spec(path)
    monkeypatch.setattr(generator, "TARGET_ATTEMPTS", 3)
    monkeypatch.setattr(generator, "TARGET_AHEAD_M", 40.0)  # beyond the harbour's floor
    with pytest.raises(MarisError, match=r"scene 3: no place for its target pipe_orange 40.0 m ahead in 3 worlds") as err:
        generator.target_world(spec, generator.plan_scene(spec, 3), load_object("pipe_orange"))
    assert "no floor under all of it" in str(err.value) and "np." not in str(err.value)
    assert "harbour.xml" in str(err.value)
