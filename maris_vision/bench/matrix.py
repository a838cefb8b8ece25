"""`make bench` section `matrix`: the tracker from nothing on the test matrix (issue 23).

`datasets/matrix_test.yaml` (worlds x water classes x object groups, seeds nobody tunes on) is
rendered into `out/matrix_test` (resuming what is there; about 31 GB) and evaluated as
`maris matrix eval` does, scenes in parallel on every core, into `out/matrix_test_eval` (resuming by
cell). The section is the matrix report's own text: every cell's figures with their 95 % Wilson
intervals, the reliability table and ECE per water class, and the worst scenes per cell. The
report's strips and its reliability diagram stay in the report folder, outside the repository, so
the section's links point there. The evaluation's wall time is printed beside it (the issue's
budget: the whole matrix in under an hour on this machine); a resumed evaluation times only the
cells it evaluated.
"""

from __future__ import annotations

import os
import time
from pathlib import Path

from maris_vision.bench.report import command, machine_line
from maris_vision.datasets.matrix import generate_matrix
from maris_vision.datasets.matrix_eval import benchmark_section, evaluate_matrix
from maris_vision.paths import PROJECT_ROOT

MATRIX = "matrix_test"
DATA_DIR = PROJECT_ROOT / "out" / "matrix_test"
REPORT_DIR = PROJECT_ROOT / "out" / "matrix_test_eval"


def matrix_section(page: Path, workers: int | None = None, matrix: str | Path = MATRIX, data_dir: Path = DATA_DIR,
                   report_dir: Path = REPORT_DIR) -> str:  # fmt: skip
    """Render (resuming) and evaluate the test matrix (or `matrix`), and return its report as the page's section."""
    workers = workers or os.cpu_count() or 1
    generate_matrix(matrix, data_dir, workers=workers)
    start = time.monotonic()
    evaluate_matrix(data_dir, report_dir, workers=workers)
    minutes = (time.monotonic() - start) / 60
    data, report = (os.path.relpath(d, PROJECT_ROOT) for d in (data_dir, report_dir))
    how = f"the same as `maris matrix generate {matrix} --out {data} --workers {workers}` and `maris matrix eval {data} --out {report} --workers {workers}`"
    lines = [
        "## The tracker on the test matrix (issue 23)",
        "",
        f"{command(how)}.  ",
        machine_line(),
        "",
        f"The evaluation took {minutes:.1f} min on {workers} worker processes (the budget: the whole matrix in under an hour).",
        "",
        benchmark_section(report_dir, page.parent),
    ]
    return "\n".join(lines)
