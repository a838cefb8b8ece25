"""`make bench` sections `grasp` and `grasp_truth`: randomised closed-loop grasp trials, vision through the service or ground truth.

Both run `run_trials` as `maris grasp` does (seeded trials: object, pose in the workspace, water
clear/coastal/turbid, lighting, currents up to 0.3 m/s), on one worker per core, and report the
success rate (overall and per water class), time to grasp, the safety counters (joint-limit
violations, seabed collisions, roll/pitch during the approach) and the failures by reason.
"""

from __future__ import annotations

import os
import tempfile
from collections import Counter
from pathlib import Path

from maris_vision.bench.report import command, machine_description
from maris_vision.sim.grasp_trial import CONFIDENT, IN_HAND_TOLERANCE
from maris_vision.sim.trials import run_trials

GRASP_TRIALS = 100
GRASP_SEED = 2026


def _table(summary: dict) -> list[str]:
    """The figures of `run_trials`' summary as table rows, then the failures by reason."""
    records = summary["records"]
    t = summary["time_to_grasp_s"]
    by_water = Counter(r["spec"]["water"] for r in records)
    wins = Counter(r["spec"]["water"] for r in records if r["success"])
    reasons = Counter(r["reason"] for r in records if not r["success"])
    rows = [
        "| figure | value |",
        "| --- | ---: |",
        f"| trials | {summary['trials']} |",
        f"| success rate | {100 * summary['success_rate']:.1f} % |",
        *[f"| success, {w} | {wins[w]} / {n} |" for w, n in sorted(by_water.items())],
        f"| time to grasp, mean / p90 | {_s(t['mean'])} / {_s(t['p90'])} |",
        f"| joint-limit violations | {summary['joint_limit_violations']} |",
        f"| seabed collisions (hull, arm links) | {summary['seabed_collisions']} |",
        f"| largest roll/pitch during the approach | {summary['max_roll_pitch_approach_deg']:.1f} deg |",
        f"| lift and hold: poses with confidence >= {CONFIDENT} beyond {1000 * IN_HAND_TOLERANCE[0]:.0f} mm / {IN_HAND_TOLERANCE[1]:.0f} deg "
        f"of the truth | {summary['in_hand_confident_wrong']} of "
        f"{summary['in_hand_frames']} frames |",
    ]
    if reasons:
        rows += ["", "Failures: " + "; ".join(f"{n} x {reason}" for reason, n in reasons.most_common())]
    return rows


def _s(value: float | None) -> str:
    return "-" if value is None else f"{value:.1f} s"


def grasp_section(pose_source: str, trials: int = GRASP_TRIALS, workers: int | None = None, out_dir: Path | None = None) -> str:
    """`trials` randomised trials with poses from `pose_source` (service or truth); in `out_dir`/`pose_source`, resumed, if given."""
    workers = workers or max(1, (os.cpu_count() or 1))
    if out_dir is None:
        with tempfile.TemporaryDirectory() as tmp:
            summary = run_trials(trials, GRASP_SEED, "random", Path(tmp), pose_source=pose_source, workers=workers)
    else:
        summary = run_trials(trials, GRASP_SEED, "random", Path(out_dir) / pose_source, pose_source=pose_source, workers=workers, resume=True)
    return grasp_text(summary, pose_source, trials, workers, out_dir)


def grasp_text(summary: dict, pose_source: str, trials: int, workers: int, out_dir: Path | None) -> str:
    """The section's text from `run_trials`' summary, with the command that reproduces the run."""
    target = "95 % (MARIS pool trials: 70 %)" if pose_source == "service" else "98 %"
    title = "vision through the pose service" if pose_source == "service" else "ground-truth poses (the reference case)"
    kept = f" --grasp-dir {out_dir}" if out_dir is not None else ""
    resumed = f" --out {Path(out_dir) / pose_source} --resume" if out_dir is not None else ""
    reproduce = (f"`maris bench --only grasp{'' if pose_source == 'service' else '_truth'}{kept}`; the same as "
                 f"`maris grasp --trials {trials} --seed {GRASP_SEED} --water random --pose-source {pose_source} --workers {workers}{resumed}`")
    return "\n".join([
        f"## Closed-loop grasps, {title}",
        "",
        f"{command(reproduce)}; {machine_description()}. Target: success >= {target}, zero joint-limit violations and seabed "
        "collisions, roll/pitch within 5 deg during the approach.",
        "",
        *_table(summary),
    ])
