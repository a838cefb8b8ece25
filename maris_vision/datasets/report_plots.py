"""The plots and the Markdown page of an evaluation report (`maris eval`)."""

from __future__ import annotations

from pathlib import Path

import cv2
import matplotlib

matplotlib.use("Agg")  # files only, no display
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from maris_vision.geometry import transform_points  # noqa: E402

STRIP_FRAMES = 6


def write_plots(out_dir: Path, records: list, dataset, context: dict) -> dict[str, str]:
    """Error vs distance, success vs water class, error over time per scene, and a strip of frames."""
    plots = {
        "error vs distance": _error_vs_distance(out_dir / "error_vs_distance.png", records),
        "success vs water class": _success_vs_water(out_dir / "success_vs_water.png", records),
        "error over time": _error_over_time(out_dir / "error_over_time.png", records),
        "frames with the estimated outline": _strip(out_dir / "strip.png", records, dataset, context),
    }
    return {name: path.name for name, path in plots.items() if path is not None}


def _translation_mm(records) -> np.ndarray:
    return np.array([1000 * r.errors.translation_m if r.errors else np.nan for r in records])


def _error_vs_distance(path: Path, records) -> Path:
    fig, ax = plt.subplots(figsize=(6, 4))
    for water in sorted({r.water for r in records}):
        group = [r for r in records if r.water == water]
        ax.scatter([r.distance_m for r in group], _translation_mm(group), s=8, label=water)
    ax.axhline(10, color="k", lw=0.8, ls="--", label="grasp-ready 10 mm")
    ax.set(xlabel="camera-to-object range (m)", ylabel="translation error (mm)", yscale="log", title="Error vs distance")
    ax.legend(fontsize=8)
    return _save(fig, path)


def _success_vs_water(path: Path, records) -> Path:
    waters = sorted({r.water for r in records})
    kinds = (("grasp-ready", lambda e: e.grasp_ready), ("5 cm / 5 deg", lambda e: e.rbot_success), ("ADD(-S) < 0.1 d", lambda e: e.add_success))
    fig, ax = plt.subplots(figsize=(6, 4))
    width = 0.8 / len(kinds)
    for k, (name, test) in enumerate(kinds):
        rates = [np.mean([bool(r.errors and test(r.errors)) for r in records if r.water == w]) for w in waters]
        ax.bar(np.arange(len(waters)) + k * width, rates, width, label=name)
    ax.set_xticks(np.arange(len(waters)) + width, waters)
    ax.set(ylim=(0, 1), ylabel="success rate", title="Success vs water class")
    ax.legend(fontsize=8)
    return _save(fig, path)


def _error_over_time(path: Path, records) -> Path:
    fig, ax = plt.subplots(figsize=(7, 4))
    for scene in sorted({r.scene_id for r in records}):
        group = [r for r in records if r.scene_id == scene]
        ax.plot([r.time_s for r in group], _translation_mm(group), lw=1, label=f"scene {scene} ({group[0].water})")
    ax.set(xlabel="time (s)", ylabel="translation error (mm)", yscale="log", title="Error over time, per scene")
    if len({r.scene_id for r in records}) <= 12:
        ax.legend(fontsize=7)
    return _save(fig, path)


def _save(fig, path: Path) -> Path:
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def _strip(path: Path, records, dataset, context) -> Path | None:
    """Left raw images of frames spread over the run, estimated outline green, true outline white."""
    chosen = [records[i] for i in np.linspace(0, len(records) - 1, min(STRIP_FRAMES, len(records))).astype(int)]
    rig, models = context["rig"], context["models"]
    tiles = []
    for rec in chosen:
        sample = next(s for s in dataset.frames(rec.scene_id) if s.im_id == rec.im_id)
        image = cv2.cvtColor(sample.rgb["left"], cv2.COLOR_RGB2BGR)
        model = models[rec.obj_id]
        image = outline(image, model.vertices, model.faces, sample.gt["left"][0].T_cam_obj, rig.K1, rig.D1, (255, 255, 255))
        if rec.T_est is not None:
            image = outline(image, model.vertices, model.faces, np.asarray(rec.T_est), rig.K1, rig.D1, (0, 255, 0))
        label = f"s{rec.scene_id} #{rec.im_id} {rec.water} {rec.state}"
        cv2.putText(image, label, (8, 22), cv2.FONT_HERSHEY_SIMPLEX, 0.6, (255, 255, 255), 2, cv2.LINE_AA)
        tiles.append(cv2.resize(image, (320, 240), interpolation=cv2.INTER_AREA))
    if not tiles:
        return None
    while len(tiles) % 3:
        tiles.append(np.zeros_like(tiles[0]))
    rows = [np.hstack(tiles[i : i + 3]) for i in range(0, len(tiles), 3)]
    cv2.imwrite(str(path), np.vstack(rows))
    return path


def markdown(summary: dict, plots: dict[str, str]) -> str:
    """The report page: headline figures, breakdowns as tables, the plots."""
    overall = summary["overall"]
    lines = [f"# Evaluation of `{summary['method']}`", "", f"Dataset `{summary['dataset']}`, split `{summary['split']}`.", ""]
    lines += ["| figure | value |", "| --- | ---: |"] + [f"| {k} | {fmt(v)} |" for k, v in overall.items()] + [""]
    keys = ("frames", "grasp_ready_10mm_5deg", "rbot_5cm_5deg", "add_s_below_0.1d", "translation_error_mm_median", "confident_but_wrong_rate")
    for title, group in (("water class", "by_water"), ("lighting", "by_lighting"), ("distance (m)", "by_distance_m"), ("occlusion", "by_occlusion")):
        lines += [f"## By {title}", "", "| " + " | ".join((title,) + keys) + " |", "|" + " --- |" * (len(keys) + 1)]
        for name, figs in summary[group].items():
            lines.append("| " + " | ".join([name] + [fmt(figs.get(k)) for k in keys]) + " |")
        lines.append("")
    for title, file in plots.items():
        lines += [f"## {title[0].upper() + title[1:]}", "", f"![{title}]({file})", ""]
    return "\n".join(lines)


def fmt(value) -> str:
    """A figure for a table: floats to three decimals, missing values as a dash."""
    return "-" if value is None else f"{value:.3f}" if isinstance(value, float) else str(value)


def outline(image_bgr: np.ndarray, model_vertices: np.ndarray, faces: np.ndarray, T_cam_obj: np.ndarray, K, D, colour) -> np.ndarray:
    """Draw the projected model's outline (through the lens) over an image."""
    p = transform_points(T_cam_obj, model_vertices)
    if np.any(p[:, 2] <= 0.01):
        return image_bgr
    uv, _ = cv2.projectPoints(p, np.zeros(3), np.zeros(3), K, D)
    mask = np.zeros(image_bgr.shape[:2], np.uint8)
    cv2.fillPoly(mask, list(np.round(uv.reshape(-1, 2)[faces] * 16).astype(np.int32)), 1, shift=4)
    contours, _ = cv2.findContours(mask, cv2.RETR_EXTERNAL, cv2.CHAIN_APPROX_NONE)
    return cv2.drawContours(image_bgr, contours, -1, colour, 2)
