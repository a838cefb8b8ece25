"""The `maris` command end to end: real files out, and one clear line for every kind of bad input."""

import json
import subprocess
import sys

import cv2
import numpy as np
import pytest

from maris_vision.paths import DEFAULT_RIG


def maris(*args, cwd=None):
    return subprocess.run([sys.executable, "-m", "maris_vision.cli", *args], capture_output=True, text=True, cwd=cwd, timeout=300)


def test_render_writes_both_cameras_depth_labels_and_state(tmp_path):
    out = tmp_path / "view"
    result = maris("render", "--world", "harbour", "--water", "turbid", "--seed", "3", "--out", str(out))
    assert result.returncode == 0, result.stderr
    for side in ("left", "right"):
        rgb = cv2.imread(str(out / f"rgb_{side}.png"))
        depth = cv2.imread(str(out / f"depth_{side}.png"), cv2.IMREAD_UNCHANGED)
        labels = cv2.imread(str(out / f"labels_{side}.png"), cv2.IMREAD_UNCHANGED)
        assert rgb.shape == (480, 640, 3) and depth.dtype == np.uint16 and labels.dtype == np.uint16
        assert (labels == 1).any() and (depth > 0).mean() > 0.5
    state = json.loads((out / "robot_state.json").read_text())
    assert len(state["joint_angles"]) == len(state["joint_names"]) == 13


@pytest.mark.parametrize(
    "args, names",
    [
        (["render", "--world", "atlantis", "--out", "x"], ["atlantis"]),
        (["render", "--water", "muddy", "--out", "x"], ["muddy"]),
        (["render", "--objects", "kraken", "--out", "x"], ["kraken"]),
        (["render", "--objects", "/no/such/mesh.stl", "--out", "x"], ["mesh.stl"]),
    ],
)
def test_unknown_names_and_missing_files_are_one_line_errors(args, names, tmp_path):
    result = maris(*args, cwd=tmp_path)
    assert result.returncode == 2
    lines = result.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("maris: error:"), result.stderr
    assert all(name in lines[0] for name in names)


def test_mjcf_that_fails_to_compile_names_the_file(tmp_path):
    broken = tmp_path / "broken_world.xml"
    broken.write_text('<mujoco><worldbody><geom type="box" size="1"/></worldbody></mujoco>')
    result = maris("render", "--world", str(broken), "--out", str(tmp_path / "o"))
    assert result.returncode == 2
    assert "broken_world.xml" in result.stderr and len(result.stderr.strip().splitlines()) == 1


def test_malformed_rig_file_names_the_file(tmp_path):
    bad = tmp_path / "bad_rig.yaml"
    bad.write_text(DEFAULT_RIG.read_text().replace("T_vehicle_cam_left", "T_somewhere"))
    result = maris("rig", str(bad))
    assert result.returncode == 2 and "bad_rig.yaml" in result.stderr and "T_vehicle_cam_left" in result.stderr
    good = maris("rig", str(DEFAULT_RIG))
    assert good.returncode == 0 and "baseline 120.00 mm" in good.stdout


def test_the_ablation_flags_are_the_trackers_switches():
    """Every boolean field of TrackerConfig has its flag, turning it away from its default, and nothing else does."""
    from dataclasses import fields

    from maris_vision.cli import ABLATION_FLAGS, _switches, build_parser
    from maris_vision.perception.tracker import SWITCHES, TrackerConfig

    defaults = {f.name: f.default for f in fields(TrackerConfig) if f.name in SWITCHES}
    assert {name: default for name, (default, _) in ABLATION_FLAGS.items()} == defaults
    args = build_parser().parse_args(["eval", "DIR", "--out", "OUT", "--no-fuse-histograms", "--preprocess"])
    assert _switches(args) == {"fuse_histograms": False, "preprocess": True}
    assert _switches(build_parser().parse_args(["eval", "DIR", "--out", "OUT"])) == {}
