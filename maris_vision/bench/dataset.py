"""`make bench` sections `dataset` and `evaluation`: generating the test set, and the methods' figures on it.

The spec (datasets/test.yaml) is generated into a temporary directory as `maris dataset generate`
does, timed (wall time, stereo frames/s) with the peak resident memory of its largest worker, and
checked; then `maris eval` runs icp-baseline on it, and the evaluation table gives its figures per
water class. The tracker's sections (`tracker_acceptance`, `segnet`, `tracker_speed`) measure on
the same set, so they run here, while it exists.
"""

from __future__ import annotations

import resource
import tempfile
import time
from pathlib import Path

from maris_vision.bench.report import command, machine_line
from maris_vision.datasets.check import check_dataset
from maris_vision.datasets.evaluate import evaluate
from maris_vision.datasets.generator import generate
from maris_vision.datasets.spec import DatasetSpec, load_spec


def dataset_sections(spec: str = "test", workers: int = 2, tracker: bool = True) -> dict[str, str]:
    """Generate a spec (wall time, frames/s, the largest worker's memory), then evaluate the methods on it.

    With `tracker`, also the tracker's acceptance figures, its ablations, the trained-objects set
    for the unseen-object ratio, the segmentation network's IoU, and the tracker's speed on one core.
    """
    spec_obj = load_spec(spec)
    with tempfile.TemporaryDirectory() as tmp:
        dataset = Path(tmp) / "dataset"
        start = time.perf_counter()
        generate(spec, dataset, workers=workers)
        elapsed = time.perf_counter() - start
        check_dataset(dataset)
        # ru_maxrss of the children: the peak resident memory of the largest worker process (KiB on Linux).
        worker_peak_mib = resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss / 1024
        reports = {"icp-baseline": evaluate(dataset, Path(tmp) / "icp", method="icp-baseline")}
        sections = {}
        if tracker:
            # torch loads only for the tracker's sections
            from maris_vision.bench import segnet, tracker_acceptance, tracker_speed

            acceptance = tracker_acceptance.tracker_section(dataset, Path(tmp), reports["icp-baseline"], workers)
            sections = {"segnet": segnet.segnet_section(dataset), "tracker": acceptance, "tracker_speed": tracker_speed.speed_section(dataset)}
    frames = spec_obj.scenes * spec_obj.frames_per_scene
    return {"dataset": generation_text(spec, spec_obj, workers, elapsed, frames, worker_peak_mib),
            "evaluation": evaluation_text(spec, reports), **sections}  # fmt: skip


EVAL_FIGURES = (
    ("grasp-ready (10 mm, 5 deg), frames within 1.2 m", "grasp_ready_within_1.2m", "{:.1%}"),
    ("grasp-ready (10 mm, 5 deg), all frames", "grasp_ready_10mm_5deg", "{:.1%}"),
    ("5 cm / 5 deg (RBOT)", "rbot_5cm_5deg", "{:.1%}"),
    ("ADD(-S) < 0.1 d", "add_s_below_0.1d", "{:.1%}"),
    ("AUC of ADD(-S) to 10 cm", "auc_add_s_10cm", "{:.3f}"),
    ("median translation error", "translation_error_mm_median", "{:.1f} mm"),
    ("median rotation error", "rotation_error_deg_median", "{:.2f} deg"),
    ("confident but wrong (confidence >= 0.5, error > 5 cm)", "confident_wrong_frames", "{:.1%}"),
    ("wrong while tracking (state tracking, error > 5 cm)", "wrong_while_tracking_rate", "{:.1%}"),
    ("time per frame (mean / p95)", None, None),
)


def evaluation_text(spec: str, reports: dict[str, dict]) -> str:
    """The evaluation table: one column per water class and overall, per method (`reports`: `maris eval`'s report.json per method)."""
    lines = [
        "## Evaluation on the test set (issue 3)",
        "",
        f"{command(f'the same as `maris eval DATASET --method M` on datasets/{spec}.yaml, generated as above')}.  ",
        machine_line(),
    ]
    for method, report in reports.items():
        groups = {**report["by_water"], "all": report["overall"]}
        lines += ["", f"### `{method}`", "", "| figure | " + " | ".join(groups) + " |", "| --- |" + " ---: |" * len(groups)]
        for title, key, fmt in EVAL_FIGURES:
            if key is None:
                cells = [f"{g['time_ms_mean']:.0f} / {g['time_ms_p95']:.0f} ms" for g in groups.values()]
            else:
                cells = [fmt.format(g[key]) if g.get(key) is not None else "-" for g in groups.values()]
            lines.append(f"| {title} | " + " | ".join(cells) + " |")
    return "\n".join(lines)


def generation_text(spec: str, spec_obj: DatasetSpec, workers: int, elapsed: float, frames: int, worker_peak_mib: float) -> str:
    """The generation table: one row for the spec."""
    return "\n".join(
        [
            "## Dataset generation (issue 3)",
            "",
            f"{command(f'the same as `maris dataset generate {spec} --workers {workers}` into a temporary directory, then `maris dataset check`')}.  ",
            machine_line(),
            "",
            "| spec | scenes x frames | wall time | stereo frames/s | largest worker's peak memory |",
            "| --- | --- | ---: | ---: | ---: |",
            f"| datasets/{spec}.yaml | {spec_obj.scenes} x {spec_obj.frames_per_scene} | {elapsed:.0f} s | {frames / elapsed:.1f} "
            f"| {worker_peak_mib:.0f} MiB |",
        ]
    )
