"""Wilson intervals, the reliability diagram and its ECE, a scene's failures in words, and the per-cell figures, on constructed records."""

import math

import numpy as np
import pytest

from maris_vision.datasets.calibration import reliability
from maris_vision.datasets.cell_figures import cell_figures
from maris_vision.datasets.evaluate import figures
from maris_vision.datasets.metrics import FrameErrors
from maris_vision.datasets.proportion import Proportion
from maris_vision.datasets.records import FrameRecord
from maris_vision.datasets.scene_diagnosis import diagnose, worst_scenes


@pytest.mark.parametrize(
    ("k", "n", "low", "high"),
    [(8, 10, 0.4902, 0.9433), (0, 10, 0.0, 0.2775), (50, 100, 0.4038, 0.5962), (600, 600, 0.99362, 1.0)],
)
def test_wilson_intervals_match_published_values(k, n, low, high):
    p = Proportion.of(k, n)
    assert p.value == k / n
    assert p.low == pytest.approx(low, abs=1e-4) and p.high == pytest.approx(high, abs=1e-4)


def test_an_empty_proportion_is_nan_and_a_bad_one_is_refused():
    assert math.isnan(Proportion.of(0, 0).value) and Proportion.of(0, 0).text() == "-"
    with pytest.raises(ValueError):
        Proportion.of(3, 2)


def test_ece_of_a_constructed_example():
    # 10 frames at 0.05, none right (gap 0.05); 10 at 0.95, 8 right (gap 0.15); ECE = (10 * 0.05 + 10 * 0.15) / 20
    diagram = reliability([0.05] * 10 + [0.95] * 10, [False] * 10 + [True] * 8 + [False] * 2)
    assert diagram.ece == pytest.approx(0.1)
    assert [b.frames for b in diagram.bins] == [10, 0, 0, 0, 0, 0, 0, 0, 0, 10]
    assert diagram.bins[9].accuracy == pytest.approx(0.8) and diagram.bins[9].mean_confidence == pytest.approx(0.95)
    assert math.isnan(diagram.bins[4].accuracy)
    edge = reliability([1.0, 0.0, 0.1], [True, False, True])
    assert [b.frames for b in edge.bins][:2] == [1, 1] and edge.bins[-1].frames == 1, "1.0 falls in the last bin, 0.1 in the second"
    perfect = reliability([1.0] * 5 + [0.0] * 5, [True] * 5 + [False] * 5)
    assert perfect.ece == 0.0
    with pytest.raises(ValueError):
        reliability([1.2], [True])


def _frame(scene, im, state="tracking", rot=1.0, trans=0.002, conf=0.9, water="coastal", distance=1.0):
    errors = None if rot is None else FrameErrors(rot, trans, trans, trans, trans, 1.0, 0.5, False)
    return FrameRecord(scene, im, 1, water, "static", 0.1 * im, distance, 0.0, errors is not None, state, conf, 20.0 + im, errors,
                       None if errors is None else np.eye(4).tolist())  # fmt: skip


def test_a_scene_that_never_locks():
    d = diagnose([_frame(3, i, state="searching", rot=None, conf=0.0) for i in range(8)])
    assert d.problems == ["never locked"] and d.right_fraction == 0.0 and d.first_lock_frame is None


def test_a_scene_locked_end_over_end_and_confident():
    frames = [_frame(0, 0, state="searching", rot=None, conf=0.0)] + [_frame(0, i, rot=178.0, trans=0.09, conf=0.8) for i in range(1, 9)]
    d = diagnose(frames)
    assert d.problems[0] == "never locked"
    assert "locked wrong from frame 1 for 8 frames: axis flipped end over end (rotation error 178 deg" in d.problems[1]
    assert d.problems[2] == "confident but wrong for 8 frames"


def test_a_scene_tilted_after_a_lock_and_one_lost():
    tilted = [_frame(1, i) for i in range(3)] + [_frame(1, i, rot=80.0, trans=0.03, conf=0.2) for i in range(3, 10)]
    d = diagnose(tilted)
    assert d.first_lock_frame == 0
    assert d.problems == ["locked wrong from frame 3 for 7 frames: tilted by 80 deg (position 30 mm)", "lost after frame 2"]
    lost = [_frame(2, i) for i in range(4)] + [_frame(2, i, state="lost", rot=None, conf=0.0) for i in range(4, 10)]
    assert diagnose(lost).problems == ["lost after frame 3"]
    slow = [_frame(4, 0, state="searching", rot=None, conf=0.0)] + [_frame(4, i) for i in range(1, 10)]
    assert diagnose(slow).problems == ["1 of 10 frames not within 5 cm / 5 deg"]


def test_worst_scenes_are_ordered_and_perfect_ones_left_out():
    records = [_frame(0, i) for i in range(10)]  # perfect
    records += [_frame(1, i, state="searching", rot=None, conf=0.0) for i in range(10)]  # never locked
    records += [_frame(2, 0, state="searching", rot=None, conf=0.0)] + [_frame(2, i) for i in range(1, 10)]
    assert [d.scene_id for d in worst_scenes(records)] == [1, 2]
    assert [d.scene_id for d in worst_scenes(records, count=1)] == [1]


def test_cell_figures_agree_with_the_eval_figures_and_count_what_they_say():
    rng = np.random.default_rng(0)
    records = []
    for scene in range(4):
        for i in range(20):
            ok = rng.random() < 0.7
            records.append(_frame(scene, i, state="tracking" if i > 1 else "searching", rot=1.0 if ok else 30.0,
                                  trans=0.004 if ok else 0.2, conf=float(rng.random()), distance=2.0 - 0.07 * i))  # fmt: skip
    cell, old = cell_figures(records, "coastal"), figures(records)
    f = cell["figures"]
    assert f["rbot_5cm_5deg"]["value"] == pytest.approx(old["rbot_5cm_5deg"])
    assert f["grasp_ready"]["value"] == pytest.approx(old["grasp_ready_within_1.2m"])
    assert f["locked_within_5_frames"]["value"] == pytest.approx(old["locked_within_5_frames"])
    assert f["confident_wrong"]["value"] == pytest.approx(old["confident_wrong_frames"])
    assert f["grasp_ready"]["n"] == sum(r.distance_m <= 1.2 for r in records) and f["locked_within_5_frames"]["n"] == 4
    assert cell["too_small"] and cell["frames"] == 80 and cell["scenes"] == 4
    extreme = cell_figures(records, "extreme")
    near = [r for r in records if r.distance_m <= 0.8]
    assert extreme["counted_frames"] == extreme["figures"]["rbot_5cm_5deg"]["n"] == len(near) > 0
    assert extreme["figures"]["grasp_ready"]["n"] == len(near), "extreme: grasp-ready counts frames within 0.8 m"
    assert extreme["figures"]["confident_wrong"]["n"] == 80, "confident but wrong counts every frame"
