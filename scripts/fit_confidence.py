"""What a calibration of the tracker's confidence would give: a logistic model of its cues, fitted on val runs.

    python scripts/fit_confidence.py FIT_DIR [FIT_DIR ...] [--check CHECK_DIR ...]

Every frames.json under the FIT_DIRs (a matrix report holds one per cell) gives the tracked frames'
cues (`PoseEstimate.cues`) and whether each was within 5 cm / 5 deg. A logistic model of those cues
and of the tracker's own confidence (`quality.track_quality`) is fitted by maximum likelihood (a small
ridge keeps it finite when a cue separates the frames), and the reliability per water class is
printed with the recorded confidence and with the fitted one: on the fitted frames, and on the
CHECK_DIRs' frames, which the fit never saw. Frames without cues (searching, lost, rejected) keep
confidence 0. Fit on val runs only (docs/decisions.md: "Confidence: calibrated is not yet safe").
"""

from __future__ import annotations

import argparse
import dataclasses
import json
from collections import defaultdict
from pathlib import Path

import numpy as np
from scipy.optimize import minimize
from scipy.special import expit

from maris_vision.datasets.calibration import reliability
from maris_vision.datasets.records import FrameRecord
from maris_vision.perception.quality import track_quality

CUES = ("iou", "stability", "settled", "decisiveness", "in_view", "position_sigma_m", "depth_m")  # the tracker's names (`Tracker._judge`)
RIDGE = 1e-3  # per frame, on the weights (not the bias)


def features(cues: dict[str, float]) -> np.ndarray:
    """The cues and the tracker's confidence computed from them (each alone says little where another is low)."""
    return np.array([*(cues[name] for name in CUES), track_quality(cues)])


def load(dirs: list[Path]) -> list[FrameRecord]:
    """Every frame of every frames.json under `dirs`."""
    records = []
    for d in dirs:
        for path in sorted(d.rglob("frames.json")):
            rows = [FrameRecord.from_json(row) for row in json.loads(path.read_text())]
            missing = sorted({name for r in rows if r.cues for name in CUES if name not in r.cues})
            if missing:
                raise SystemExit(f"{path}: its frames were recorded without the cues {', '.join(missing)} (an older tracker); evaluate again")
            records += rows
    return records


def fit(records: list[FrameRecord]) -> np.ndarray:
    """Maximum-likelihood logistic weights (bias first) over the frames that have cues."""
    cued = [r for r in records if r.cues]
    A = np.array([np.r_[1.0, features(r.cues)] for r in cued])
    y = np.array([r.right for r in cued], dtype=float)

    def loss(w: np.ndarray) -> tuple[float, np.ndarray]:
        z = A @ w
        p = expit(z)
        nll = np.sum(np.logaddexp(0.0, z) - y * z) / len(y) + RIDGE * np.sum(w[1:] ** 2)
        grad = A.T @ (p - y) / len(y) + 2 * RIDGE * np.r_[0.0, w[1:]]
        return nll, grad

    return minimize(loss, np.zeros(A.shape[1]), jac=True, method="L-BFGS-B").x


def calibrated(w: np.ndarray, record: FrameRecord) -> float:
    """The fitted model's confidence of a frame (0 without cues)."""
    return float(expit(w[0] + w[1:] @ features(record.cues))) if record.cues else 0.0


def show(title: str, records: list[FrameRecord], w: np.ndarray | None) -> None:
    """Per water class: ECE, the confident-but-wrong share and the reliability bins (share right (frames))."""
    by_water: dict[str, list[FrameRecord]] = defaultdict(list)
    for r in records:
        by_water[r.water].append(r)
    print(f"\n{title}")
    for water, rows in sorted(by_water.items()):
        conf = [r.confidence if w is None else calibrated(w, r) for r in rows]
        diagram = reliability(conf, [r.right for r in rows])
        wrong = np.mean([dataclasses.replace(r, confidence=c).confident_wrong for c, r in zip(conf, rows)])
        bins = " ".join(f"{b.accuracy:.2f}({b.frames})" if b.frames else "-" for b in diagram.bins)
        print(f"  {water:8s} frames {len(rows):5d}  ECE {diagram.ece:.3f}  confident-wrong {100 * wrong:.2f} %  {bins}")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("fit", nargs="+", type=Path, help="report directories to fit on (val)")
    parser.add_argument("--check", nargs="*", type=Path, default=[], help="report directories to check on (val, not fitted)")
    args = parser.parse_args()
    fitted = load(args.fit)
    w = fit(fitted)
    print(f"bias {w[0]:.3f}; weights " + ", ".join(f"{name} {v:.3f}" for name, v in zip((*CUES, "quality"), w[1:])))
    show("fitted frames, recorded confidence", fitted, None)
    show("fitted frames, calibrated", fitted, w)
    if args.check:
        checked = load(args.check)
        show("check frames, recorded confidence", checked, None)
        show("check frames, calibrated", checked, w)


if __name__ == "__main__":
    main()
