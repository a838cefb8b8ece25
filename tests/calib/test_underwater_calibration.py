"""`maris calib` on rendered underwater ChArUco views meets the issue's accuracy figures."""

import json

import numpy as np
import pytest

from maris_vision.calib.charuco import BoardSpec, calibrate_camera
from maris_vision.calib.underwater import calibrate_underwater
from maris_vision.errors import MarisError
from maris_vision.rig import StereoRig


@pytest.fixture(scope="module")
def calibrated(tmp_path_factory):
    out = tmp_path_factory.mktemp("calib")
    return out, calibrate_underwater(out, water="coastal", views=20, seed=1)


def test_reprojection_focal_and_baseline_within_targets(calibrated):
    _, report = calibrated
    assert report.pairs_used >= 12
    assert max(report.rms_left_px, report.rms_right_px, report.rms_stereo_px) <= 0.3
    assert all(abs(e) <= 0.5 for e in report.focal_error_pct.values()), report.focal_error_pct
    assert abs(report.baseline_error_mm) <= 1.0
    assert report.rotation_error_deg < 0.2


def test_outputs_are_a_loadable_rig_and_camera_infos(calibrated):
    out, report = calibrated
    rig = StereoRig.load(out / "maris_stereo.yaml")
    assert abs(rig.baseline_m - report.baseline_m) < 1e-12
    assert (out / "maris_left.yaml").is_file() and (out / "maris_right.yaml").is_file()
    saved = json.loads((out / "calibration_report.json").read_text())
    assert np.isclose(saved["rms_stereo_px"], report.rms_stereo_px)


def test_too_few_views_is_a_clear_error():
    with pytest.raises(MarisError, match="at least 4"):
        calibrate_camera(BoardSpec(), [], (640, 480))
