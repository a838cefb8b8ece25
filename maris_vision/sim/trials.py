"""`maris grasp`: randomised closed-loop grasp trials, in parallel, with a summary and a report.

Each trial is drawn from (seed, index) by `sample_trial`, so the same command gives the same
trials on any number of workers. Workers are processes (each keeps its own pose source: one pose
service per worker with `--pose-source service`), or Ray tasks with `--ray ADDRESS`. Every trial's
record and time series are written as soon as it ends (`trials/NNN.json`), so nothing is lost if a
run is interrupted (`resume` continues it); `summary.json` and `report.md` (with plots) come at the end.
"""

from __future__ import annotations

import json
import logging
import multiprocessing as mp
import multiprocessing.util
from collections.abc import Iterator
from concurrent.futures import ProcessPoolExecutor, as_completed
from dataclasses import asdict, fields
from pathlib import Path

import numpy as np
from tqdm import tqdm

from maris_vision.errors import MarisError
from maris_vision.render.water import WATER_CLASSES
from maris_vision.sim.grasp_trial import (
    GraspTrial,
    TrialRecord,
    TrialSpec,
    default_scene_trial,
    sample_trial,
)
from maris_vision.sim.pose_sources import POSE_SOURCES, PoseSource, make_pose_source

log = logging.getLogger(__name__)

_worker_source: PoseSource | None = None  # one per worker process, reused by its trials


def _pose_source(name: str) -> PoseSource:
    global _worker_source
    if _worker_source is None or _worker_source.name != name:
        from maris_vision.paths import DEFAULT_RIG
        from maris_vision.rig import StereoRig
        from maris_vision.robot import UVMSModel

        _worker_source = make_pose_source(name, StereoRig.load(DEFAULT_RIG), DEFAULT_RIG, UVMSModel())
    return _worker_source


def run_one(spec: TrialSpec, pose_source: str, out_dir: str, video: bool) -> dict:
    """Run one trial in this process; write and return its record (with the time series)."""
    from maris_vision.sim.grasp_controller import GraspController

    source = _pose_source(pose_source)
    trial = GraspTrial(spec, source, GraspController, render=pose_source != "truth" or video)
    try:
        record, series = trial.run(Path(out_dir) / f"trial_{spec.index:03d}.mp4" if video else None)
    finally:
        trial.close()
    result = {"record": record.summary(), "series": asdict(series)}
    path = Path(out_dir) / "trials" / f"{spec.index:03d}.json"
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(json.dumps(result))
    return result


def _close_worker_source() -> None:
    if _worker_source is not None:
        _worker_source.close()


def _init_worker() -> None:
    # A pool worker leaves through os._exit, which skips atexit; multiprocessing's finalizers do run.
    mp.util.Finalize(None, _close_worker_source, exitpriority=10)


def _in_processes(specs: list[TrialSpec], pose_source: str, out: Path, video: bool, workers: int) -> Iterator[dict]:
    if workers <= 1:
        try:
            for spec in specs:
                yield run_one(spec, pose_source, str(out), video)
        finally:
            _close_worker_source()
        return
    context = mp.get_context("spawn")  # fresh interpreters: no GL context or ZeroMQ socket inherited
    with ProcessPoolExecutor(workers, mp_context=context, initializer=_init_worker) as pool:
        futures = [pool.submit(run_one, spec, pose_source, str(out), video) for spec in specs]
        for future in as_completed(futures):
            yield future.result()


def _on_ray(address: str, specs: list[TrialSpec], pose_source: str, out: Path, video: bool) -> Iterator[dict]:
    import ray

    ray.init(address=None if address == "local" else address, ignore_reinit_error=True, log_to_driver=False)
    remote = ray.remote(num_cpus=1)(run_one)
    pending = [remote.remote(spec, pose_source, str(out), video) for spec in specs]
    while pending:
        done, pending = ray.wait(pending, num_returns=1)
        yield ray.get(done[0])


def finished_trial(out: Path, spec: TrialSpec, pose_source: str) -> dict | None:
    """The result of this very trial (same spec and pose source, every figure a record now has) left in `out` by an earlier run, or None."""
    path = Path(out) / "trials" / f"{spec.index:03d}.json"
    try:
        result = json.loads(path.read_text())
        record = result["record"]
    except (OSError, ValueError, KeyError, TypeError):  # absent, or cut short when that run was stopped
        return None
    same_spec = record.get("spec") == json.loads(json.dumps(asdict(spec)))  # through JSON: tuples become lists
    complete = {f.name for f in fields(TrialRecord)} <= set(record)  # a record of older code lacks newer figures: rerun it
    return result if same_spec and complete and record.get("pose_source") == pose_source else None


def run_trials(trials: int, seed: int, water: str, out: Path, pose_source: str = "service", video: bool = False,
               workers: int = 1, ray_address: str | None = None, current_max_m_s: float = 0.3, default_scene: bool = False,
               resume: bool = False) -> dict:  # fmt: skip
    """Run `trials` randomised trials; write summary.json and report.md in `out`; return the summary.

    With `resume`, trials whose results an earlier run into `out` left (the same spec and pose source) are kept, not rerun.
    """
    if trials < 1:
        raise MarisError(f"--trials must be at least 1, got {trials}")
    if pose_source not in POSE_SOURCES:
        raise MarisError(f"unknown pose source {pose_source!r}; one of {POSE_SOURCES}")
    if water != "random" and water not in WATER_CLASSES:
        raise MarisError(f"unknown water class {water!r}; one of {WATER_CLASSES} or random")
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    if default_scene:
        if trials != 1 or water == "random":
            raise MarisError("--default-scene runs one trial in one water class (e.g. --water coastal)")
        specs = [default_scene_trial(seed, water, current_max_m_s)]
    else:
        specs = [sample_trial(seed, i, water, current_max_m_s) for i in range(trials)]
    results = [r for r in (finished_trial(out, spec, pose_source) for spec in specs) if r is not None] if resume else []
    kept = {r["record"]["spec"]["index"] for r in results}
    specs_left = [spec for spec in specs if spec.index not in kept]
    if resume:
        log.info("resuming in %s: %d of %d trials already finished", out, len(kept), len(specs))
    runs = _on_ray(ray_address, specs_left, pose_source, out, video) if ray_address else _in_processes(specs_left, pose_source, out, video, workers)
    for result in tqdm(runs, total=len(specs_left), desc="grasp trials", unit="trial"):
        record = result["record"]
        log.info("trial %d: %s %s", record["spec"]["index"], "success" if record["success"] else "failure", record["reason"])
        results.append(result)
    results.sort(key=lambda r: r["record"]["spec"]["index"])
    summary = summarise([r["record"] for r in results], pose_source, seed, water)
    (out / "summary.json").write_text(json.dumps(summary, indent=2))
    from maris_vision.sim.trial_report import write_report

    write_report(out, summary, results)
    return summary


def summarise(records: list[dict], pose_source: str, seed: int, water: str) -> dict:
    """Success rate, time to grasp, the safety counters and the confident but wrong poses during lift and hold, over the trials."""
    times = [r["time_to_grasp_s"] for r in records if r["success"] and r["time_to_grasp_s"] is not None]
    return {
        "trials": len(records),
        "pose_source": pose_source,
        "seed": seed,
        "water": water,
        "success_rate": sum(r["success"] for r in records) / len(records),
        "time_to_grasp_s": {"mean": float(np.mean(times)) if times else None, "p90": float(np.percentile(times, 90)) if times else None},
        "joint_limit_violations": sum(r["joint_limit_violations"] for r in records),
        "seabed_collisions": sum(r["seabed_collisions"] for r in records),
        "max_roll_pitch_approach_deg": max(r["max_roll_pitch_approach_deg"] for r in records),
        "in_hand_frames": sum(r["in_hand_frames"] for r in records),
        "in_hand_confident_wrong": sum(r["in_hand_confident_wrong"] for r in records),
        "records": records,
    }
