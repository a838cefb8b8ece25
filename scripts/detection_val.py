"""Detection from nothing on a matrix's val frames: accuracy of detector settings, and their time against a baseline.

    python scripts/detection_val.py MATRIX_DIR [--params JSON] [--baseline JSON] [--out FILE.json]

From each scene of the cells (worlds x pool, seabed, harbour; waters clear, turbid; every object
group) the frames 5, 30 and 55 are detected from nothing (the tracker reset before each): the share
within 5 cm / 5 deg and the share accepted, per object group. `--params` overrides `DetectorParams`
fields (JSON; `coarse` as a `Schedule`'s fields). With `--baseline` (overrides too, `{}`: the
defaults) every frame is detected by both settings in turn on one thread and the times compared
frame by frame, so the machine's drift cancels. Tune on val only (docs/decisions.md: "Detection grid").
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import time
from collections import defaultdict
from pathlib import Path

import numpy as np

from maris_vision.bench.timing import one_thread, reference_workload_ms
from maris_vision.datasets.bop import BopStereoDataset
from maris_vision.datasets.metrics import RBOT_R_DEG, RBOT_T_M, Symmetry, pose_error
from maris_vision.datasets.proportion import Proportion
from maris_vision.perception.detector import DetectorParams
from maris_vision.perception.optimizer import Schedule
from maris_vision.perception.tracker import Tracker

WORLDS, WATERS, GROUPS = ("pool", "seabed", "harbour"), ("clear", "turbid"), ("library", "procedural", "unseen")
CELLS = [f"{world}-{water}-{group}" for world in WORLDS for water in WATERS for group in GROUPS]
FRAMES = slice(5, None, 25)


def detector_params(overrides: dict) -> DetectorParams:
    """The default detector settings with `overrides` (JSON-decoded: lists become the tuples the fields hold) applied."""

    def frozen(fields: dict) -> dict:
        return {name: tuple(value) if isinstance(value, list) else value for name, value in fields.items()}

    fields = frozen(overrides)
    if "coarse" in fields:
        fields["coarse"] = Schedule(**frozen(fields["coarse"]))
    return dataclasses.replace(DetectorParams(), **fields)


def _detect(tracker: Tracker, frame) -> tuple[object, float]:
    """The tracker's estimate for a frame from nothing, and its time (ms)."""
    tracker.reset()
    start = time.perf_counter()
    estimate = tracker.process(frame)
    return estimate, 1e3 * (time.perf_counter() - start)


def run(matrix: Path, params: DetectorParams, baseline: DetectorParams | None) -> list[dict]:
    """Per frame: each setting's outcome (within 5 cm / 5 deg, accepted) and time."""
    rows = []
    for cell in CELLS:
        dataset = BopStereoDataset(matrix / cell, "val")
        for scene in dataset.scenes():
            samples = list(dataset.frames(scene))
            model = dataset.model(samples[0].gt["left"][0].obj_id)
            symmetry = Symmetry.of(model)
            trackers = {}
            for name, p in (("params", params), ("baseline", baseline)):
                if p is not None:
                    trackers[name] = Tracker(dataset.rig(), model)
                    trackers[name].detector.params = p
            for sample in samples[FRAMES]:
                frame = sample.live_frame()
                row = {"cell": cell, "scene": scene, "im_id": sample.im_id}
                for name, tracker in trackers.items():
                    estimate, ms = _detect(tracker, frame)
                    ok, rotation_deg, translation_m = False, None, None
                    if estimate.state == "tracking" and estimate.T_cam_left_obj is not None:
                        rotation_deg, translation_m = pose_error(estimate.T_cam_left_obj, sample.gt["left"][0].T_cam_obj, symmetry)
                        ok = rotation_deg <= RBOT_R_DEG and translation_m <= RBOT_T_M
                    row[name] = {"ok": ok, "accepted": estimate.state == "tracking", "ms": ms, "rotation_deg": rotation_deg,
                                 "translation_m": translation_m, "object": model.name}  # fmt: skip
                rows.append(row)
        print(f"{cell}: {len(rows)} frames so far", flush=True)
    return rows


def summary(rows: list[dict], name: str) -> str:
    """One setting's share within 5 cm / 5 deg per object group, with its 95 % Wilson interval."""
    groups = defaultdict(list)
    for row in rows:
        groups[row["cell"].split("-")[2]].append(row[name]["ok"])
        groups["all"].append(row[name]["ok"])
    parts = []
    for group, oks in groups.items():
        parts.append(f"{group} {Proportion.of(sum(oks), len(oks)).text()} of {len(oks)}")
    accepted = np.mean([row[name]["accepted"] for row in rows])
    return f"{name}: within 5 cm / 5 deg: " + "; ".join(parts) + f"; accepted {100 * accepted:.1f} %\n  misses: " + misses(rows, name)


def misses(rows: list[dict], name: str) -> str:
    """What went wrong in the frames a setting missed: not accepted, off by more than 5 cm, turned more than 45 deg, 5-45 deg."""
    kinds = {"not accepted": 0, "off > 5 cm": 0, "turned > 45 deg": 0, "turned 5-45 deg": 0}
    for row in rows:
        result = row[name]
        if result["ok"]:
            continue
        if not result["accepted"]:
            kinds["not accepted"] += 1
        elif result["translation_m"] > RBOT_T_M:
            kinds["off > 5 cm"] += 1
        elif result["rotation_deg"] > 45.0:
            kinds["turned > 45 deg"] += 1
        else:
            kinds["turned 5-45 deg"] += 1
    return ", ".join(f"{kind} {count}" for kind, count in kinds.items())


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("matrix", type=Path, help="a directory from `maris matrix generate` of a val matrix")
    parser.add_argument("--params", default="{}", help="DetectorParams overrides (JSON)")
    parser.add_argument("--baseline", default=None, help="DetectorParams overrides of the baseline to time against (JSON; {}: defaults)")
    parser.add_argument("--out", type=Path, default=None, help="write every frame's result here (JSON)")
    args = parser.parse_args()
    params = detector_params(json.loads(args.params))
    baseline = None if args.baseline is None else detector_params(json.loads(args.baseline))
    with one_thread():
        reference_before = reference_workload_ms()
        rows = run(args.matrix, params, baseline)
        reference_after = reference_workload_ms()
    if args.out:
        args.out.write_text(json.dumps(rows))
    print(summary(rows, "params"))
    if baseline is not None:
        print(summary(rows, "baseline"))
        a, b = (np.array([row[n]["ms"] for row in rows]) for n in ("params", "baseline"))
        flips = sum(row["params"]["ok"] != row["baseline"]["ok"] for row in rows)
        print(f"time per detection, one thread: params median {np.median(a):.0f} ms (p90 {np.percentile(a, 90):.0f}), baseline median "
              f"{np.median(b):.0f} ms (p90 {np.percentile(b, 90):.0f}), median ratio {np.median(a / b):.2f}; {flips} frames differ in outcome; "
              f"reference workload {reference_before:.2f} -> {reference_after:.2f} ms")  # fmt: skip


if __name__ == "__main__":
    main()
