"""`maris bench` / `make bench`: measured figures, written to docs/benchmarks.md with command and machine.

One module per section of the page (its docstring says what it measures and how); `report` writes
a section between its markers and opens it with the command, date and machine; `timing` holds the
timing loop and the machine's reference workload the sections share. `run` measures the sections
asked for and writes each into the page, leaving the others as they are.
"""

from __future__ import annotations

import logging
from pathlib import Path

from maris_vision.bench.arm_mask import arm_mask_section
from maris_vision.bench.calibration import calibration_section
from maris_vision.bench.dataset import dataset_sections
from maris_vision.bench.grasp import GRASP_TRIALS, grasp_section
from maris_vision.bench.matrix import matrix_section
from maris_vision.bench.rendering import rendering_section
from maris_vision.bench.report import write_section
from maris_vision.bench.service_load import service_section
from maris_vision.bench.service_soak import service_soak_section
from maris_vision.bench.tpc import tpc_section
from maris_vision.errors import MarisError

log = logging.getLogger(__name__)

SECTIONS = ("dataset", "tracker", "matrix", "rendering", "calibration", "arm_mask", "service", "service_soak", "tpc", "grasp_truth", "grasp")


def run(out: Path, frames: int = 40, only: tuple[str, ...] = SECTIONS, grasp_trials: int = GRASP_TRIALS, grasp_dir: Path | None = None) -> None:
    """Measure and write the benchmark sections of the page (all, or those named in `only`).

    `grasp_dir` keeps the grasp trials' records (one folder per pose source) and resumes an interrupted run from them.
    """
    unknown = set(only) - set(SECTIONS)
    if unknown:
        raise MarisError(f"unknown bench sections {sorted(unknown)}; known: {list(SECTIONS)}")
    if "tracker" in only and "dataset" not in only:
        raise MarisError("the tracker section evaluates on the test set the dataset section generates: add 'dataset'")
    # Dataset first: its memory figure reads the peak of this process's children, and no other child may precede.
    if "dataset" in only:
        for key, text in dataset_sections(tracker="tracker" in only).items():
            write_section(out, key, text)
    if "matrix" in only:
        write_section(out, "matrix", matrix_section(out))
    if "rendering" in only:
        write_section(out, "rendering", rendering_section(frames))
    if "calibration" in only:
        write_section(out, "calibration", calibration_section())
    if "arm_mask" in only:
        write_section(out, "arm_mask", arm_mask_section())
    if "service" in only:
        write_section(out, "service", service_section())
    if "service_soak" in only:
        write_section(out, "service_soak", service_soak_section())
    if "tpc" in only:
        write_section(out, "tpc", tpc_section())
    if "grasp_truth" in only:
        write_section(out, "grasp_truth", grasp_section("truth", grasp_trials, out_dir=grasp_dir))
    if "grasp" in only:
        write_section(out, "grasp", grasp_section("service", grasp_trials, out_dir=grasp_dir))
    log.info("wrote %s", out)
