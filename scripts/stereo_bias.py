"""The ROI stereo's disparity error against the rendered truth, per water class (docs/decisions.md: "Stereo without its bias").

    python scripts/stereo_bias.py DATASET_DIR [--split val] [--stride 3]

For every `stride`-th frame whose target shows (at least 300 px), the tracker's object-only stereo
runs on the target's ROI with the true mask grown by 2 px as the evidence (the network's evidence
reaches about that far past the outline) and the true depth's span; the truth is the rendered depth
turned into the left rectified image's disparity. Printed per water class: the median over frames
of each frame's median error (px; negative = too far) and the depth error it means, for the matcher
alone, the refined disparities and the refined ones at textured pixels, with the share of the
object's pixels each keeps.
"""

from __future__ import annotations

import argparse
from collections import defaultdict
from pathlib import Path

import cv2
import numpy as np

from maris_vision.datasets.bop import BopStereoDataset
from maris_vision.perception.evidence import EvidenceImage
from maris_vision.perception.rectify import Rectifier
from maris_vision.perception.roi_stereo import ObjectStereo, RoiStereo, StereoParams, object_only, texture
from maris_vision.rig import SIDES

VARIANTS = ("matcher alone", "refined", "refined, textured")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("dataset", type=Path)
    parser.add_argument("--split", default="val")
    parser.add_argument("--stride", type=int, default=3)
    args = parser.parse_args()
    dataset = BopStereoDataset(args.dataset, args.split)
    rig = dataset.rig()
    rectifier, fB, params = Rectifier(rig), float(-rig.P2[0, 3]), StereoParams()
    settings = {"matcher alone": StereoParams(refine_iterations=0), "refined": params, "refined, textured": params}
    rows: dict[tuple[str, str], list[tuple[float, float, float]]] = defaultdict(list)
    for scene_id in dataset.scenes():
        water = str(dataset.conditions(scene_id).water["name"])
        for index, sample in enumerate(dataset.frames(scene_id)):
            if index % args.stride or not sample.gt["left"]:
                continue
            masks = {side: rectifier.labels(side, sample.mask_visib[side][0].astype(np.uint8)) > 0 for side in SIDES}
            if masks["left"].sum() < 300:
                continue
            rectified = {side: rectifier.image(side, sample.rgb[side]) for side in SIDES}
            reach = {side: cv2.dilate(masks[side].astype(np.uint8), np.ones((5, 5), np.uint8)) for side in SIDES}
            evidence = {side: EvidenceImage.of(reach[side].astype(np.float32), (0, 0, *rig.size), None) for side in SIDES}
            truth = rig.left_disparity(rectifier.labels("left", sample.depth["left"].astype(np.float32)))
            ys, xs = np.nonzero(masks["left"])
            roi = (max(0, xs.min() - 10), max(0, ys.min() - 10), min(rig.size[0], xs.max() + 10), min(rig.size[1], ys.max() + 10))
            depth = fB / np.median(truth[masks["left"]])
            body = masks["left"][roi[1] : roi[3], roi[0] : roi[2]]
            grey = object_only(cv2.cvtColor(rectified["left"][roi[1] : roi[3], roi[0] : roi[2]], cv2.COLOR_RGB2GRAY), evidence["left"], roi)
            textured = texture(grey, (0, 0, grey.shape[1], grey.shape[0]), params.block_size) >= params.texture_min
            for name in VARIANTS:
                found = ObjectStereo(fB, RoiStereo(settings[name])).disparity(rectified, None, evidence, roi, (0.8 * depth, 1.25 * depth))
                keep = body & textured if name == "refined, textured" else body
                estimate = np.where(keep, found.disparity, np.nan)
                error = (estimate - truth[roi[1] : roi[3], roi[0] : roi[2]])[body]
                valid = np.isfinite(error)
                if valid.sum() > 20:
                    far = fB / estimate[keep & np.isfinite(estimate)] - fB / truth[roi[1] : roi[3], roi[0] : roi[2]][keep & np.isfinite(estimate)]
                    rows[(water, name)].append((float(np.median(error[valid])), float(np.median(far)), float(valid.mean())))
    for water in dict.fromkeys(w for w, _ in rows):
        for name in VARIANTS:
            values = np.array(rows.get((water, name), [(np.nan, np.nan, 0.0)]))
            print(f"{water:8s} {name:18s} {np.median(values[:, 0]):+.2f} px  {1000 * np.median(values[:, 1]):+5.0f} mm  "
                  f"{100 * values[:, 2].mean():3.0f} % of the pixels  ({len(values)} frames)")  # fmt: skip


if __name__ == "__main__":
    main()
