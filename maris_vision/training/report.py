"""The training run's record beside the weights: `<stem>_training.json` and the curve `<stem>_training.png`."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any


def write_log(out_path: Path, record: dict[str, Any]) -> None:
    """Write `<stem>_training.json` and the training-curve plot `<stem>_training.png` next to the weights `out_path`."""
    import matplotlib

    matplotlib.use("Agg")
    from matplotlib import pyplot as plt

    stem = out_path.with_name(out_path.stem + "_training")
    stem.with_suffix(".json").write_text(json.dumps(record, indent=1) + "\n")
    history = record["history"]
    epochs = [h["epoch"] for h in history]
    fig, ax = plt.subplots(figsize=(6, 3.5))
    ax.plot(epochs, [h["loss"] for h in history], "C0-", label="train loss")
    ax.set_xlabel("epoch")
    ax.set_ylabel("loss (BCE + Dice + arm BCE)")
    ax2 = ax.twinx()
    ax2.plot(epochs, [h["val_iou"] for h in history], "C1-", label="val ROI IoU")
    ax2.set_ylabel("validation ROI IoU")
    ax2.set_ylim(0, 1)
    fig.legend(loc="lower right", bbox_to_anchor=(0.85, 0.25))
    ax.set_title(f"segnet training ({record['spec'].get('name')}, seed {record['settings']['seed']})")
    fig.tight_layout()
    fig.savefig(stem.with_suffix(".png"), dpi=90)
    plt.close(fig)
