"""`maris eval` end to end on the smoke dataset with the ICP baseline: every output, in its format."""

import csv
import json

import numpy as np
import pytest

from maris_vision.datasets.evaluate import compare, evaluate
from maris_vision.errors import MarisError


@pytest.fixture(scope="module")
def evaluated(smoke, tmp_path_factory):
    out = tmp_path_factory.mktemp("eval")
    return out, evaluate(smoke, out, method="icp-baseline")


def test_writes_bop_results_report_and_plots(evaluated):
    out, summary = evaluated
    for name in ("results.csv", "report.json", "report.md", "error_vs_distance.png", "success_vs_water.png", "error_over_time.png", "strip.png"):
        assert (out / name).is_file(), name
    rows = list(csv.DictReader((out / "results.csv").open()))
    assert len(rows) == summary["overall"]["frames"] == 6
    R = np.array(rows[0]["R"].split(), dtype=float).reshape(3, 3)
    np.testing.assert_allclose(R @ R.T, np.eye(3), atol=1e-6)
    t_mm = np.array(rows[0]["t"].split(), dtype=float)
    assert 500 < np.linalg.norm(t_mm) < 2000, "t is in millimetres"
    report = json.loads((out / "report.json").read_text())
    assert set(report["by_water"]) == {"coastal", "turbid"}
    assert report["by_distance_m"] and report["by_occlusion"]
    assert 0.0 <= report["overall"]["rbot_5cm_5deg"] <= 1.0
    assert "![success vs water class](success_vs_water.png)" in (out / "report.md").read_text()


def test_compare_and_limit(evaluated, smoke, tmp_path):
    out, _ = evaluated
    limited = evaluate(smoke, tmp_path / "limited", method="icp-baseline", limit=2)
    assert limited["overall"]["frames"] == 2
    table = compare(out, tmp_path / "limited")
    assert "grasp_ready_10mm_5deg" in table and "water coastal" in table


def test_bad_method_and_missing_inputs(smoke, tmp_path):
    with pytest.raises(MarisError, match="unknown method"):
        evaluate(smoke, tmp_path / "x", method="oracle")
    with pytest.raises(MarisError, match="not found"):
        evaluate(tmp_path / "nothing", tmp_path / "y")
    with pytest.raises(MarisError, match="report.json"):
        compare(tmp_path, tmp_path)


def test_the_tracker_is_the_default_method_and_takes_switches(smoke, tmp_path):
    summary = evaluate(smoke, tmp_path / "tracker", switches={"arm_mask": False})
    assert summary["method"] == "tracker --no-arm-mask"
    overall = summary["overall"]
    assert overall["frames"] == 6 and overall["estimated_fraction"] == 1.0
    assert 0.0 <= overall["locked_within_5_frames"] <= 1.0 and 0.0 <= overall["confident_wrong_frames"] <= 1.0


def test_switches_are_refused_where_they_mean_nothing():
    from maris_vision.datasets.methods import make_method

    with pytest.raises(MarisError, match="no switches"):
        make_method("icp-baseline", {"segnet": False})
    with pytest.raises(MarisError, match="unknown tracker switch"):
        make_method("tracker", {"colour": False})
