"""`maris matrix eval`: a method over every cell of a generated matrix, scenes in parallel, and the matrix's report.

Scenes are the jobs (the parallel path the generator uses: worker processes or Ray); each worker
keeps one method instance and reuses it across the scenes it is given, reset per sequence as
`maris eval` does. A cell whose frames.json is already in the output is not evaluated again, so an
interrupted run resumes. Per cell the output holds results.csv (BOP), frames.json and the strips
of its worst scenes; the matrix's report.json and report.md give every cell's figures with their
95 % Wilson intervals, the reliability diagram per water class, and the worst scenes per cell.
"""

from __future__ import annotations

import functools
import json
import logging
import os
from dataclasses import asdict
from pathlib import Path

import msgspec
from tqdm import tqdm

from maris_vision.datasets.bop import BopStereoDataset
from maris_vision.datasets.calibration import DEFINITION as CALIBRATION_DEFINITION
from maris_vision.datasets.calibration import reliability
from maris_vision.datasets.cell_figures import cell_figures
from maris_vision.datasets.evaluate import SceneRun, json_default, write_results_csv
from maris_vision.datasets.matrix import MatrixCell, generated_cells
from maris_vision.datasets.methods import METHODS, make_method
from maris_vision.datasets.parallel import run_jobs
from maris_vision.datasets.records import FrameRecord
from maris_vision.errors import MarisError

log = logging.getLogger(__name__)

FRAMES_FILE = "frames.json"


@functools.lru_cache(maxsize=2)
def _method(name: str, switches: tuple[tuple[str, bool], ...]):
    return make_method(name, dict(switches))


@functools.lru_cache(maxsize=4)
def _run(cell_dir: str) -> SceneRun:
    return SceneRun(Path(cell_dir))


def _evaluate_scene(cell_key: str, cell_dir: str, scene_id: int, method: str, switches: tuple) -> tuple[str, list[FrameRecord]]:
    """One job: the method (this worker's instance) over one scene of one cell."""
    return cell_key, _run(cell_dir).scene(_method(method, switches), scene_id)


def evaluate_matrix(
    matrix_dir: str | Path, out_dir: str | Path, method: str = "tracker", switches: dict[str, bool] | None = None,
    workers: int = 1, ray_address: str | None = None,
) -> dict:  # fmt: skip
    """Evaluate every cell not yet evaluated in `out_dir`, then write the matrix's report; returns it."""
    if method not in METHODS:
        raise MarisError(f"unknown method {method!r}; known: {sorted(METHODS)}")
    make_method(method, switches)  # a bad switch fails here, before any worker starts
    matrix_dir, out_dir = Path(matrix_dir), Path(out_dir)
    matrix, cells = generated_cells(matrix_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    label = " ".join([method] + [f"--{'' if on else 'no-'}{k.replace('_', '-')}" for k, on in (switches or {}).items()])
    _check_same_method(out_dir, label)
    todo: dict[str, list[int]] = {}
    for cell in cells:
        scenes = BopStereoDataset(matrix_dir / cell.key, cell.spec.split).scenes()
        if len(scenes) < cell.spec.scenes:
            raise MarisError(f"cell {cell.key} has {len(scenes)} of {cell.spec.scenes} scenes; finish `maris matrix generate` first", matrix_dir)
        if not (out_dir / cell.key / FRAMES_FILE).is_file():
            todo[cell.key] = scenes
    log.info("%d of %d cells to evaluate", len(todo), len(cells))
    frozen = tuple(sorted((switches or {}).items()))
    jobs = [(key, str(matrix_dir / key), s, method, frozen) for key, scenes in todo.items() for s in scenes]
    pending = {key: len(scenes) for key, scenes in todo.items()}
    done: dict[str, list[FrameRecord]] = {key: [] for key in todo}
    for key, records in tqdm(run_jobs(_evaluate_scene, jobs, workers, ray_address), total=len(jobs), desc=f"matrix {method}", unit="scene"):
        done[key] += records
        pending[key] -= 1
        if pending[key] == 0:
            _write_cell(out_dir / key, sorted(done.pop(key), key=lambda r: (r.scene_id, r.im_id)))
    return write_report(matrix_dir, out_dir, label, matrix.name, matrix.split, cells)


def _check_same_method(out_dir: Path, label: str) -> None:
    """A resumed run must evaluate the same method: cells of two methods in one report would be nonsense."""
    path = out_dir / "method.txt"
    if path.is_file() and path.read_text() != label:
        raise MarisError(f"this output holds cells of `{path.read_text()}`, not `{label}`; use a new --out", out_dir)
    path.write_text(label)


def _write_cell(cell_out: Path, records: list[FrameRecord]) -> None:
    cell_out.mkdir(parents=True, exist_ok=True)
    write_results_csv(cell_out / "results.csv", records)
    (cell_out / FRAMES_FILE).write_text(json.dumps([asdict(r) for r in records], default=json_default))


def write_report(matrix_dir: Path, out_dir: Path, label: str, name: str, split: str, cells: list[MatrixCell]) -> dict:
    """report.json, report.md and reliability.png of an evaluated matrix, from its cells' frames.json."""
    from maris_vision.datasets import report_plots  # matplotlib loads only when a report is written

    rows, all_records = [], []
    for cell in cells:
        records = [FrameRecord.from_json(row) for row in json.loads((out_dir / cell.key / FRAMES_FILE).read_text())]
        all_records += [(cell, r) for r in records]
        run = SceneRun(matrix_dir / cell.key)
        figures = cell_figures(records, cell.water)
        names = {i + 1: Path(obj).stem if Path(obj).suffix else obj for i, obj in enumerate(cell.spec.objects)}
        strips = out_dir / cell.key / "worst"
        figures["worst_scenes"] = report_plots.worst_scene_entries(records, run.dataset, run.context, strips, cell.world, names)
        rows.append({"world": cell.world, "water": cell.water, "group": cell.group, "dataset": str(matrix_dir / cell.key), **figures})
    waters = list(dict.fromkeys(cell.water for cell in cells))
    calibration = {
        w: msgspec.to_builtins(reliability([r.confidence for c, r in all_records if c.water == w], [r.right for c, r in all_records if c.water == w]))
        for w in waters
    }
    summary = {"method": label, "matrix": name, "split": split, "matrix_dir": str(matrix_dir), "cells": rows,
               "calibration_by_water": calibration, "calibration_definition": CALIBRATION_DEFINITION}  # fmt: skip
    (out_dir / "report.json").write_text(json.dumps(summary, indent=2, default=json_default))
    plot = report_plots.reliability_plot(out_dir / "reliability.png", calibration)
    (out_dir / "report.md").write_text(markdown(summary, plot.name))
    return summary


def markdown(summary: dict, reliability_png: str | None = None, link_prefix: str = "") -> str:
    """The matrix's report page; with `link_prefix` (the report's folder as seen from the page) it is also the bench's section."""
    from maris_vision.datasets import report_plots

    lines = [f"# Matrix `{summary['matrix']}` (split `{summary['split']}`), `{summary['method']}`", ""]
    if summary["split"] != "test":
        lines += [f"Split `{summary['split']}`: figures to tune on, not to report.", ""]
    lines += [*report_plots.definitions(), ""]
    groups = list(dict.fromkeys(c["group"] for c in summary["cells"]))
    for group in groups:
        cells = [c for c in summary["cells"] if c["group"] == group]
        lines += [f"## Group `{group}`", ""]
        lines += report_plots.cell_table(["world", "water"], [([c["world"], c["water"]], c) for c in cells]) + [""]
    lines += ["## Reliability per water class", "", summary["calibration_definition"], ""]
    lines += report_plots.reliability_table({w: {"calibration": c} for w, c in summary["calibration_by_water"].items()}) + [""]
    if reliability_png:
        lines += [f"![reliability diagram per water class]({link_prefix}{reliability_png})", ""]
    lines += ["## Worst scenes per cell", ""]
    for c in summary["cells"]:
        key = f"{c['world']}-{c['water']}-{c['group']}"
        lines += [f"### {key}", "", *report_plots.worst_lines(c["worst_scenes"], f"{link_prefix}{key}/")]
    return "\n".join(lines)


def benchmark_section(report_dir: str | Path, page_dir: str | Path) -> str:
    """The matrix's report as a section of a page in `page_dir` (docs/benchmarks.md): headings one level down, links from there."""
    report_dir = Path(report_dir)
    summary = json.loads((report_dir / "report.json").read_text())
    prefix = Path(os.path.relpath(report_dir, page_dir)).as_posix() + "/"
    text = markdown(summary, "reliability.png" if (report_dir / "reliability.png").is_file() else None, link_prefix=prefix)
    return "\n".join("#" + line if line.startswith("#") else line for line in text.splitlines())
