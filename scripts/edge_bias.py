"""Where the evidence puts the object's edge at the true pose, on a matrix's val frames (px, outward positive).

    python scripts/edge_bias.py MATRIX_DIR [--stride N] [--out FILE.json]

At every N-th frame of each scene (from frame N on) the body is placed at its true pose, its contour
drawn in each camera, and the region modality's lines fitted at 1 px spacing on the tracker's
evidence with no edge bias subtracted: the median line displacement is where that evidence puts the
edge. Two providers: the network alone (what detection reads) and the network fused with colour
histograms learned from the true silhouettes of the two frames before (what a tracked frame reads).
The summary groups the frames by water class and by the ROI's scale (its longer side over the
network's ROI input, image px per network px), and lists the library objects. The providers' stated
biases (`Evidence.edge_bias_px`) were measured so in the pool (docs/decisions.md: "Evidence edge
biases"); tune on val only.
"""

from __future__ import annotations

import argparse
import dataclasses
import json
from collections import defaultdict
from pathlib import Path

import numpy as np

from maris_vision.bench.timing import one_thread
from maris_vision.datasets.bop import BopStereoDataset
from maris_vision.datasets.matrix import CELL_SPEC
from maris_vision.datasets.spec import load_spec
from maris_vision.perception.evidence import Evidence, FusedEvidence
from maris_vision.perception.modalities.region import RegionModality
from maris_vision.perception.segnet import ROI_INPUT
from maris_vision.perception.tracker import Tracker
from maris_vision.perception.view import FrameView

PROVIDERS = ("network", "fused")
MIN_LINES = 10  # a camera whose contour gives fewer usable lines (the body mostly hidden or outside) is left out


def measure(matrix: Path, stride: int) -> list[dict]:
    """Per sampled frame and camera: each provider's edge bias and the ROI's scale."""
    rows = []
    for cell in sorted(p.name for p in matrix.iterdir() if (p / "camera_rig.yaml").exists()):
        dataset = BopStereoDataset(matrix / cell, "val")
        objects = load_spec(matrix / cell / CELL_SPEC).objects  # obj_id i is objects[i - 1]
        for scene in dataset.scenes():
            samples = list(dataset.frames(scene))
            gt = samples[0].gt["left"][0]
            tracker = Tracker(dataset.rig(), dataset.model(gt.obj_id))
            if not isinstance(tracker.evidence, FusedEvidence):
                raise SystemExit("the tracker's default evidence is no longer the fused one: update this script")
            T_rect_cam = tracker.rig.T_rect_cam_left
            region = {m.side: m for m in tracker.optimizer.modalities if isinstance(m, RegionModality)}
            providers: dict[str, Evidence] = {"network": tracker.detector.evidence, "fused": tracker.evidence}
            for k in range(stride, len(samples), stride):
                tracker.evidence.reset()
                for before in samples[k - 2 : k]:
                    _learn(tracker, before, T_rect_cam)
                sample = samples[k]
                T_rect_obj = T_rect_cam @ sample.gt["left"][0].T_cam_obj
                if tracker.optimizer.too_near_camera(T_rect_obj):
                    continue
                view = _view(tracker, sample)
                rois = tracker.geometry.rois(T_rect_obj)
                for side, P in tracker.optimizer.projections.items():
                    contour = tracker.body.contour(T_rect_obj, P, tracker.size)
                    x0, y0, x1, y1 = rois[side]
                    row = {"cell": cell, "scene": scene, "im_id": sample.im_id, "side": side, "object": objects[gt.obj_id - 1],
                           "scale": max(x1 - x0, y1 - y0) / ROI_INPUT}  # fmt: skip
                    for name, provider in providers.items():
                        evidence = dataclasses.replace(view.evidence({side: rois[side]}, provider)[side], edge_bias_px=0.0)
                        fit = region[side].fit_lines(contour.uv, contour.normals_uv, evidence, 1.0, (contour.inside_run_px, contour.outside_run_px))
                        row[name] = float(np.median(fit.displacement)) if len(fit.index) >= MIN_LINES else None
                    rows.append(row)
        print(f"{cell}: {len(rows)} camera frames so far", flush=True)
    return rows


def _view(tracker: Tracker, sample) -> FrameView:
    """A sample's frame as the tracker's parts read it: rectified, its arm masked from the recorded joint angles."""
    frame = sample.live_frame()
    masks = tracker.masker.masks(frame.joint_names, frame.joint_angles) if tracker.masker else None
    return FrameView(tracker.rectifier.pair(frame.rgb), masks, tracker.geometry, tracker.stereo, tracker.preprocessor)


def _learn(tracker: Tracker, sample, T_rect_cam) -> None:
    """The fused evidence's histograms learn one frame's true silhouettes."""
    view = _view(tracker, sample)
    T_rect_obj = T_rect_cam @ sample.gt["left"][0].T_cam_obj
    for side, P in tracker.optimizer.projections.items():
        excluded = None if view.masks is None else view.masks[side]
        tracker.evidence.update(side, view.rectified[side], tracker.body.silhouette(T_rect_obj, P, tracker.size), excluded)


def summary(rows: list[dict]) -> str:
    """Median edge bias per provider by water class and ROI-scale quartile, and per library object."""
    lines = []
    for name in PROVIDERS:
        lines.append(f"{name}: median edge (px) by ROI scale quartile (image px per network px)")
        for water in ("clear", "coastal", "turbid", "extreme"):
            picked = [r for r in rows if r["cell"].split("-")[1] == water and r[name] is not None]
            if not picked:
                continue
            scale, bias = np.array([r["scale"] for r in picked]), np.array([r[name] for r in picked])
            edges = np.quantile(scale, [0.0, 0.25, 0.5, 0.75, 1.0])
            parts = [f"{lo:.1f}-{hi:.1f}: {np.median(bias[(scale >= lo) & (scale <= hi)]):+.2f}" for lo, hi in zip(edges[:-1], edges[1:])]
            lines.append(f"  {water} ({len(picked)}): " + ", ".join(parts) + f"; per unit of scale {np.median(bias / scale):+.2f}")
    lines.append("library objects, median edge (px) network / fused, water other than extreme:")
    objects: dict[str, dict[str, list[float]]] = defaultdict(lambda: defaultdict(list))
    for r in rows:
        if r["cell"].endswith("library") and r["cell"].split("-")[1] != "extreme":
            for name in PROVIDERS:
                if r[name] is not None:
                    objects[r["object"]][name].append(r[name])
    for obj, biases in sorted(objects.items()):
        lines.append(f"  {obj}: " + " / ".join(f"{np.median(biases[n]):+.2f}" for n in PROVIDERS) + f" ({len(biases['network'])})")
    return "\n".join(lines)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("matrix", type=Path, help="a directory from `maris matrix generate` of a val matrix")
    parser.add_argument("--stride", type=int, default=15, help="every N-th frame of each scene, from frame N on")
    parser.add_argument("--out", type=Path, default=None, help="write every camera frame's result here (JSON)")
    args = parser.parse_args()
    if args.stride < 2:
        raise SystemExit("--stride must be at least 2 (the histograms learn from the two frames before)")
    with one_thread():
        rows = measure(args.matrix, args.stride)
    if args.out:
        args.out.write_text(json.dumps(rows))
    print(summary(rows))


if __name__ == "__main__":
    main()
