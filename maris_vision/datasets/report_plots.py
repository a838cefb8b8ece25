"""The plots and the Markdown page of an evaluation report (`maris eval`)."""

from __future__ import annotations

from pathlib import Path

import cv2
import matplotlib
import msgspec

matplotlib.use("Agg")  # files only, no display
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from maris_vision.datasets.calibration import DEFINITION as CALIBRATION_DEFINITION  # noqa: E402
from maris_vision.datasets.cell_figures import __doc__ as FIGURES_DEFINITION  # noqa: E402
from maris_vision.datasets.cell_figures import by_water  # noqa: E402
from maris_vision.datasets.scene_diagnosis import WORST_SCENES, worst_scenes  # noqa: E402
from maris_vision.geometry import transform_points  # noqa: E402

STRIP_FRAMES = 6


def write_plots(out_dir: Path, records: list, dataset, context: dict) -> dict[str, str]:
    """Error vs distance, success vs water class, error over time per scene, a strip of frames and the reliability diagram."""
    plots = {
        "error vs distance": _error_vs_distance(out_dir / "error_vs_distance.png", records),
        "success vs water class": _success_vs_water(out_dir / "success_vs_water.png", records),
        "error over time": _error_over_time(out_dir / "error_over_time.png", records),
        "frames with the estimated outline": _strip(out_dir / "strip.png", records, dataset, context),
        "reliability diagram per water class": reliability_plot(
            out_dir / "reliability.png", {w: cell["calibration"] for w, cell in by_water(records).items()}
        ),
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
    return frame_strip(path, chosen, dataset, context, per_row=3, label=lambda r: f"s{r.scene_id} #{r.im_id} {r.water} {r.state}")


def scene_strip(path: Path, records, dataset, context, frames: int = STRIP_FRAMES) -> Path | None:
    """One row of a scene's frames, spread over it: estimated outline green, true outline white, errors written on."""
    ordered = sorted(records, key=lambda r: r.im_id)
    chosen = [ordered[i] for i in np.unique(np.linspace(0, len(ordered) - 1, min(frames, len(ordered))).astype(int))]

    def label(r) -> str:
        error = f"{1000 * r.errors.translation_m:.0f}mm {r.errors.rotation_deg:.0f}deg" if r.errors else "no pose"
        return f"#{r.im_id} {r.state} c{r.confidence:.2f} {error}"

    return frame_strip(path, chosen, dataset, context, per_row=len(chosen), label=label, size=(256, 192), font=0.8)


def frame_strip(path: Path, chosen, dataset, context, per_row: int, label, size=(320, 240), font: float = 0.6) -> Path | None:
    """Tiles of the chosen records' left images with both outlines and a label, `per_row` to a row."""
    rig, models = context["rig"], context["models"]
    tiles = []
    for rec in chosen:
        sample = next(s for s in dataset.frames(rec.scene_id) if s.im_id == rec.im_id)
        image = cv2.cvtColor(sample.rgb["left"], cv2.COLOR_RGB2BGR)
        model = models[rec.obj_id]
        image = outline(image, model.vertices, model.faces, sample.gt["left"][0].T_cam_obj, rig.K1, rig.D1, (255, 255, 255))
        if rec.T_est is not None:
            image = outline(image, model.vertices, model.faces, np.asarray(rec.T_est), rig.K1, rig.D1, (0, 255, 0))
        cv2.putText(image, label(rec), (8, 22), cv2.FONT_HERSHEY_SIMPLEX, font, (255, 255, 255), 2, cv2.LINE_AA)
        tiles.append(cv2.resize(image, size, interpolation=cv2.INTER_AREA))
    if not tiles:
        return None
    while len(tiles) % per_row:
        tiles.append(np.zeros_like(tiles[0]))
    rows = [np.hstack(tiles[i : i + per_row]) for i in range(0, len(tiles), per_row)]
    cv2.imwrite(str(path), np.vstack(rows))
    return path


def reliability_plot(path: Path, diagrams: dict[str, dict]) -> Path:
    """Per water class: the share right per confidence bin against the diagonal, frame counts written on the bars."""
    fig, axes = plt.subplots(1, len(diagrams), figsize=(3.2 * len(diagrams), 3.4), squeeze=False)
    for ax, (name, diagram) in zip(axes[0], diagrams.items()):
        bins = diagram["bins"]
        centres = [0.5 * (b["low"] + b["high"]) for b in bins]
        width = bins[0]["high"] - bins[0]["low"]
        ax.bar(centres, [0 if b["frames"] == 0 else b["accuracy"] for b in bins], width * 0.9, color="tab:blue", label="share within 5 cm / 5 deg")
        ax.plot([0, 1], [0, 1], "k--", lw=0.8, label="calibrated")
        for x, b in zip(centres, bins):
            if b["frames"]:
                ax.text(x, 0.02, str(b["frames"]), ha="center", va="bottom", fontsize=6, rotation=90, color="w")
        ax.set(xlim=(0, 1), ylim=(0, 1), xlabel="confidence", title=f"{name}: ECE {diagram['ece']:.3f}")
    axes[0][0].set_ylabel("share of frames right")
    axes[0][0].legend(fontsize=7, loc="upper left")
    return _save(fig, path)


def markdown(summary: dict, plots: dict[str, str]) -> str:
    """The report page: headline figures, breakdowns as tables, the plots."""
    overall = summary["overall"]
    lines = [f"# Evaluation of `{summary['method']}`", "", f"Dataset `{summary['dataset']}`, split `{summary['split']}`.", ""]
    lines += ["| figure | value |", "| --- | ---: |"] + [f"| {k} | {fmt(v)} |" for k, v in overall.items()] + [""]
    keys = ("frames", "grasp_ready_10mm_5deg", "rbot_5cm_5deg", "add_s_below_0.1d", "translation_error_mm_median", "confident_wrong_frames")
    for title, group in (("water class", "by_water"), ("lighting", "by_lighting"), ("distance (m)", "by_distance_m"), ("occlusion", "by_occlusion")):
        lines += [f"## By {title}", "", "| " + " | ".join((title,) + keys) + " |", "|" + " --- |" * (len(keys) + 1)]
        for name, figs in summary[group].items():
            lines.append("| " + " | ".join([name] + [fmt(figs.get(k)) for k in keys]) + " |")
        lines.append("")
    lines += ["## By water class, with 95 % Wilson intervals", "", *definitions(), ""]
    lines += cell_table(["water"], [([w], cell) for w, cell in summary["intervals_by_water"].items()]) + [""]
    lines += ["## Reliability", "", CALIBRATION_DEFINITION, "", *reliability_table(summary["intervals_by_water"]), ""]
    lines += ["## Worst scenes per water class", ""]
    for water, entries in summary["worst_scenes"].items():
        lines += [f"### {water}", "", *worst_lines(entries)]
    for title, file in plots.items():
        lines += [f"## {title[0].upper() + title[1:]}", "", f"![{title}]({file})", ""]
    return "\n".join(lines)


def definitions() -> list[str]:
    """What each figure with an interval counts (the cell figures' definitions), as Markdown."""
    return FIGURES_DEFINITION.split("\n\n", 1)[1].strip().splitlines()


def reliability_table(cells: dict[str, dict]) -> list[str]:
    """Per water class: the ECE and each confidence bin as 'share right (frames)'."""
    names = list(cells)
    if not names:
        return []
    bins = cells[names[0]]["calibration"]["bins"]
    header = ["water", "ECE", "frames"] + [f"{b['low']:.1f}-{b['high']:.1f}" for b in bins]
    lines = ["| " + " | ".join(header) + " |", "|" + " --- |" + " ---: |" * (len(header) - 1)]
    for name in names:
        c = cells[name]["calibration"]
        row = [name, fmt(c["ece"]), str(c["frames"])] + ["-" if b["frames"] == 0 else f"{b['accuracy']:.2f} ({b['frames']})" for b in c["bins"]]
        lines.append("| " + " | ".join(row) + " |")
    return lines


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


CELL_COLUMNS = (
    "frames / scenes", "5 cm / 5 deg", "grasp-ready (frames)", "locked within 5 frames (scenes)", "confident but wrong", "ECE",
    "ms per frame mean / p95", "",
)  # fmt: skip


def cell_row(labels: list[str], cell: dict) -> str:
    """One table row of a cell's figures (`cell_figures.cell_figures`): each with its interval and what it counts."""
    f = cell["figures"]
    time_ms = cell["time_ms"]
    note = "too small to tell" if cell["too_small"] else ""
    if cell["accuracy_range_m"] is not None:
        note = (note + "; " if note else "") + f"accuracy: {cell['counted_frames']} frames within {cell['accuracy_range_m']:g} m"
    values = [
        f"{cell['frames']} / {cell['scenes']}",
        _proportion(f["rbot_5cm_5deg"]),
        f"{_proportion(f['grasp_ready'])} ({f['grasp_ready']['n']} within {cell['grasp_range_m']:g} m)",
        f"{_proportion(f['locked_within_5_frames'])} ({f['locked_within_5_frames']['n']})",
        _proportion(f["confident_wrong"], digits=2),
        fmt(cell["calibration"]["ece"]),
        "-" if time_ms is None else f"{time_ms['mean']:.0f} / {time_ms['p95']:.0f}",
        note,
    ]
    return "| " + " | ".join(labels + values) + " |"


def cell_table(label_titles: list[str], rows: list[tuple[list[str], dict]]) -> list[str]:
    """A Markdown table of cells, one row each."""
    titles = label_titles + list(CELL_COLUMNS)
    return ["| " + " | ".join(titles) + " |", "|" + " --- |" * len(label_titles) + " ---: |" * len(CELL_COLUMNS)] + [
        cell_row(labels, cell) for labels, cell in rows
    ]


def _proportion(p: dict, digits: int = 1) -> str:
    if p["n"] == 0:
        return "-"
    return f"{100 * p['value']:.{digits}f} % [{100 * p['low']:.{digits}f}, {100 * p['high']:.{digits}f}]"


def worst_lines(entries: list[dict], link_prefix: str = "") -> list[str]:
    """The worst scenes as a Markdown list: where, what went wrong, its figures and a link to its strip of frames."""
    if not entries:
        return ["No scene went wrong.", ""]
    lines = []
    for e in entries:
        where = ", ".join(x for x in (e.get("world"), e["water"]) if x)
        strip = f" [strip]({link_prefix}{e['strip']})" if e.get("strip") else ""
        lines.append(
            f"- scene {e['scene_id']} ({e['object']}, {where}): {e['what_went_wrong']}; "
            f"{100 * e['right_fraction']:.0f} % of {e['frames']} frames within 5 cm / 5 deg, "
            f"first lock {'never' if e['first_lock_frame'] is None else 'at frame ' + str(e['first_lock_frame'])}.{strip}"
        )
    return lines + [""]


def worst_scene_entries(
    records: list, dataset, context: dict, strip_dir: Path, world: str | None = None, object_names: dict[int, str] | None = None,
    count: int = WORST_SCENES,
) -> list[dict]:  # fmt: skip
    """The worst scenes of these records, each with its diagnosis and a strip of its frames saved in `strip_dir`.

    Objects are named by `object_names` (obj_id -> the spec's name) where given, else by the dataset's model name."""
    entries = []
    for d in worst_scenes(records, count):
        strip_dir.mkdir(parents=True, exist_ok=True)
        path = scene_strip(strip_dir / f"scene_{d.scene_id:06d}.png", [r for r in records if r.scene_id == d.scene_id], dataset, context)
        entry = {"scene_id": d.scene_id, "object": (object_names or {}).get(d.obj_id, context["models"][d.obj_id].name), "water": d.water, "world": world}
        entry |= {k: v for k, v in msgspec.to_builtins(d).items() if k not in entry}
        entries.append(entry | {"what_went_wrong": d.text(), "strip": None if path is None else str(path.relative_to(strip_dir.parent))})
    return entries
