"""The closed loop in simulation: grasps judged by physics, safe behaviour on bad poses, the `maris grasp` command."""

import dataclasses
import json
import subprocess
import sys

import numpy as np
import pytest

from maris_vision.estimate import PoseEstimate
from maris_vision.sim.grasp_controller import HOLD_STATION, GraspController
from maris_vision.sim.grasp_trial import CONFIDENT, IN_HAND_ACTIONS, GraspTrial, TrialRecord, default_scene_trial, sample_trial
from maris_vision.sim.pose_sources import ServicePoses, TruthPoses
from maris_vision.sim.trials import finished_trial


def _run(spec, source, render=False):
    trial = GraspTrial(spec, source, GraspController, render=render)
    try:
        return trial.run()
    finally:
        trial.close()


@pytest.mark.parametrize("index", [0, 1])
def test_truth_trials_grasp_and_stay_safe(index):
    record, series = _run(dataclasses.replace(sample_trial(0, index), time_limit_s=80.0), TruthPoses())
    assert record.success, record.reason
    assert record.joint_limit_violations == 0 and record.seabed_collisions == 0
    assert record.max_roll_pitch_approach_deg < 5.0
    assert max(abs(v) for rp in series.roll_pitch_deg for v in rp) < 8.0
    # The true poses themselves, logged against the truth: lift and hold counted, nothing off.
    assert record.in_hand_frames > 20 and record.in_hand_confident_wrong == 0
    assert all(v["error_mm"] == 0.0 and v["error_deg"] < 0.5 for v in series.vision)


class BrokenPoses(TruthPoses):
    """Ground truth, except for a window of broken answers: NaN poses, or a source that does not answer."""

    def __init__(self, kind: str, window_s: tuple[float, float]):
        self.kind, self.window, self.t = kind, window_s, 0.0

    def answer(self, frame, T_cam_obj_true):
        self.t += 0.1  # one camera tick
        if not self.window[0] <= self.t < self.window[1]:
            return super().answer(frame, T_cam_obj_true)
        if self.kind == "nan":
            return PoseEstimate(np.full((4, 4), np.nan), "tracking", 0.9)
        return PoseEstimate.unavailable("no pose from the service within 1 s")


@pytest.mark.parametrize("kind", ["nan", "unavailable"])
def test_bad_poses_hold_station_then_resume(kind):
    spec = dataclasses.replace(sample_trial(0, 0), time_limit_s=90.0)
    record, series = _run(spec, BrokenPoses(kind, (6.0, 16.0)))
    assert record.station_hold_s > 3.0 and ("non-finite" if kind == "nan" else "source unavailable") in record.last_fault
    held = [i for i, a in enumerate(series.action) if a == HOLD_STATION]
    vehicle = np.array(series.vehicle_xyz)[held]
    assert np.linalg.norm(vehicle[-1] - vehicle[0]) < 0.1, "the vehicle drifted while holding station"
    ee = np.array(series.ee_xyz)[held]
    assert np.linalg.norm(ee[-1] - ee[0]) < 0.1, "the arm moved while holding station"
    assert record.success, record.reason  # resumed once good poses returned


def test_service_that_stops_answering_is_reported_unavailable():
    from maris_vision.paths import DEFAULT_RIG
    from maris_vision.perception.frame import LiveFrame
    from maris_vision.robot import ARM_JOINTS

    source = ServicePoses(DEFAULT_RIG, reply_timeout_s=1.0)
    try:
        source.process.stop()
        image = np.zeros((480, 640, 3), np.uint8)
        frame = LiveFrame({"left": image, "right": image}, 1, ARM_JOINTS, np.zeros(len(ARM_JOINTS)), np.eye(4))
        answer = source.answer(frame, np.eye(4))
    finally:
        source.close()
    assert answer.state == "unavailable" and answer.T_cam_left_obj is None and "service" in answer.reason


def test_vision_through_the_service_grasps_on_the_default_scene(tmp_path):
    """The real thing: rendered coastal water, the tracker in a `maris serve` process over loopback, TPC, DCL."""
    from maris_vision.paths import DEFAULT_RIG

    source = ServicePoses(DEFAULT_RIG)
    try:
        record, series = _run(dataclasses.replace(default_scene_trial(0), time_limit_s=60.0), source, render=True)
    finally:
        source.close()
    assert record.success, record.reason
    # Vision steers the approach; during the descent the pipe's ends leave the images and the tracker says it is unsure.
    approach = [v for v in series.vision if v["action"] == "approach"]
    assert sum(v["confidence"] >= CONFIDENT for v in approach) > 0.5 * len(approach)
    assert record.vision_accepted > 0.3 * record.vision_frames
    assert record.joint_limit_violations == 0 and record.seabed_collisions == 0 and record.max_roll_pitch_approach_deg < 5.0
    # Lift and hold: the hand holds the pipe, and every pose a client would act on is where the pipe really is.
    in_hand = [v for v in series.vision if v["action"] in IN_HAND_ACTIONS]
    assert record.in_hand_frames == len(in_hand) > 20
    assert sum(v["state"] == "held" for v in in_hand) > 0.9 * len(in_hand), "the tracker did not take the object as held"
    confident = [v for v in in_hand if v["confidence"] >= CONFIDENT]
    assert all(v["error_mm"] <= 10.0 and v["error_deg"] <= 5.0 for v in confident), [v for v in confident if v["error_mm"] > 10.0 or v["error_deg"] > 5.0]
    assert record.in_hand_confident_wrong == 0


def test_grasp_command_writes_summary_and_report_and_is_deterministic(tmp_path):
    runs = []
    for name in ("a", "b"):
        out = tmp_path / name
        result = subprocess.run([sys.executable, "-m", "maris_vision.cli", "grasp", "--trials", "2", "--seed", "3", "--pose-source", "truth",
                                 "--out", str(out)], capture_output=True, text=True, timeout=600, check=False)  # fmt: skip
        assert result.returncode == 0, result.stderr[-2000:]
        summary = json.loads((out / "summary.json").read_text())
        runs.append(summary)
        assert {"success_rate", "time_to_grasp_s", "records"} <= set(summary) and len(summary["records"]) == 2
        assert (out / "report.md").is_file() and (out / "trajectories.png").is_file() and (out / "pose_error.png").is_file()
    assert runs[0]["records"] == runs[1]["records"]


@pytest.mark.slow  # three `maris grasp` runs; the runner's determinism is in CI's subset
def test_an_interrupted_grasp_run_resumes_from_the_trials_it_left(tmp_path):
    def grasp(trials: int, *extra: str) -> dict:
        result = subprocess.run([sys.executable, "-m", "maris_vision.cli", "grasp", "--trials", str(trials), "--seed", "3", "--pose-source", "truth",
                                 "--out", str(tmp_path), *extra], capture_output=True, text=True, timeout=600, check=False)  # fmt: skip
        assert result.returncode == 0, result.stderr[-2000:]
        return json.loads((tmp_path / "summary.json").read_text())

    grasp(2)
    kept = tmp_path / "trials" / "000.json"
    result = json.loads(kept.read_text())
    result["record"]["reason"] = "left by the earlier run"
    kept.write_text(json.dumps(result))
    (tmp_path / "trials" / "001.json").write_text('{"record": {"spec"')  # cut short when that run was stopped
    summary = grasp(3, "--resume")
    assert [r["spec"]["index"] for r in summary["records"]] == [0, 1, 2]
    assert summary["records"][0]["reason"] == "left by the earlier run"  # kept, not rerun
    assert summary["records"][1]["success"] and summary["records"][2]["success"]  # the broken record was rerun
    assert grasp(1)["records"][0]["reason"] == ""  # without --resume every trial runs again
    other = finished_trial(tmp_path, sample_trial(4, 0, "random"), "truth")
    assert other is None  # another seed's trial 0 is not this one


def test_bad_arguments_are_one_line_errors(tmp_path):
    for args in (["--trials", "0"], ["--water", "muddy"], ["--default-scene", "--trials", "2", "--water", "coastal"]):
        result = subprocess.run([sys.executable, "-m", "maris_vision.cli", "grasp", "--out", str(tmp_path), *args],
                                capture_output=True, text=True, timeout=300, check=False)  # fmt: skip
        assert result.returncode == 2 and result.stderr.startswith("maris: error:"), result.stderr


def test_a_result_left_by_older_code_without_the_newer_figures_is_rerun(tmp_path):
    spec = sample_trial(3, 0)
    record = TrialRecord(spec, "truth").summary()
    path = tmp_path / "trials" / "000.json"
    path.parent.mkdir()
    path.write_text(json.dumps({"record": record, "series": {}}))
    assert finished_trial(tmp_path, spec, "truth") is not None
    del record["in_hand_confident_wrong"]
    path.write_text(json.dumps({"record": record, "series": {}}))
    assert finished_trial(tmp_path, spec, "truth") is None
