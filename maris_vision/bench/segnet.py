"""`make bench` section `segnet`: the segmentation network's IoU on the test set, per water class, and its size.

`evaluate_iou` runs the committed weights on every 3rd test frame, both cameras, on ROI crops as the
tracker takes them and on whole images, and compares probability >= 0.5 with the visible mask.
"""

from __future__ import annotations

import json
from pathlib import Path

from maris_vision.bench.report import WATERS, command, machine_line


def segnet_section(dataset: Path) -> str:
    """The segmentation network's IoU on the test split, per water class, and its size."""
    from maris_vision.perception.segnet import DEFAULT_WEIGHTS
    from maris_vision.training.validation import evaluate_iou

    return segnet_text(evaluate_iou(dataset), DEFAULT_WEIGHTS)


def segnet_text(result: dict, weights: Path) -> str:
    """The section's text from `evaluate_iou`'s result (IoU and image count per water class) and the weights file."""
    rows = [f"| {w} | {result['roi_iou'][w]:.3f} | {result['full_iou'][w]:.3f} | {result['count'][w]} |" for w in (*WATERS, "all") if w in result["roi_iou"]]
    return "\n".join([
        "## Segmentation network (issue 4)",
        "",
        f"{command('`evaluate_iou` of `maris_vision.training.validation` on the test set')}.  ",
        machine_line(),
        "",
        f"Weights `{weights.relative_to(weights.parents[2])}` ({weights.stat().st_size / 1024:.0f} KiB), trained by "
        f"`maris train --dataset DIR --out PATH` on {_trained_on(weights)} (never the test objects); curve and log beside "
        "the weights. IoU of probability >= 0.5 against the visible mask, "
        "every 3rd test frame, both cameras; ROI crops as the tracker takes them (targets >= 0.9 clear and coastal, >= 0.8 turbid).",
        "",
        "| water | ROI IoU | whole-image IoU | images |",
        "| --- | ---: | ---: | ---: |",
        *rows,
    ])  # fmt: skip


def _trained_on(weights: Path) -> str:
    """The training set the weights' log names, with its worlds and objects."""
    log = json.loads(weights.with_name(f"{weights.stem}_training.json").read_text())
    spec = log["spec"]
    if not spec.get("found"):
        return f"{log['dataset']} (its spec was not found)"
    worlds = spec["world"] if isinstance(spec["world"], list) else [spec["world"]]
    families = (spec.get("procedural") or {}).get("families", [])
    return (f"datasets/{spec['name']}.yaml ({', '.join(worlds)}; objects {', '.join(o for o in spec['objects'] if ':' not in o)}"
            + (f" and procedural {', '.join(families)}" if families else "") + ")")  # fmt: skip
