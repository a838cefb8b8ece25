"""The benchmark page, docs/benchmarks.md: its sections between markers, and the lines each section opens with.

Each section lies between `<!-- bench:KEY -->` and `<!-- /bench:KEY -->`, so that one section can
be measured again without touching the others. Each names the command that produced it, the date and
the commit of the code measured (`command`) and the machine (`machine_description`): a figure means
something only beside them.
"""

from __future__ import annotations

import datetime
import os
import platform
import subprocess
from pathlib import Path

import mujoco

from maris_vision.paths import PROJECT_ROOT

# The water classes the tracker's and the segmentation network's targets are stated for: their tables' columns.
WATERS = ("clear", "coastal", "turbid")
PAGE_HEADER = "# Benchmarks\n\nMeasured figures only; each section names the command that produced it, the date, the commit measured and the machine.\n"


def machine_description() -> str:
    """CPU model, cores, Python and MuJoCo versions, GL backend."""
    cpu = platform.processor() or "unknown CPU"
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                cpu = line.split(":", 1)[1].strip()
                break
    except OSError:
        pass
    return (
        f"{cpu}, {os.cpu_count()} cores, Python {platform.python_version()}, MuJoCo {mujoco.__version__}, "
        f"MUJOCO_GL={os.environ.get('MUJOCO_GL', '')} (software EGL when no GPU)"
    )


def machine_line() -> str:
    """The line `Machine: ...` most sections carry under their command line."""
    return f"Machine: {machine_description()}."


def command(how: str = "") -> str:
    """The start of a section's command line: "Command: `make bench` (HOW), DATE, commit C", without the closing punctuation."""
    return f"Command: `make bench`{f' ({how})' if how else ''}, {datetime.date.today().isoformat()}, {code_version()}"


def code_version() -> str:
    """The measured code's commit ("commit abc1234", "+ uncommitted changes" when the tree differs), or why it is unknown."""
    def git(*args: str) -> str:
        return subprocess.run(["git", *args], cwd=PROJECT_ROOT, capture_output=True, text=True, timeout=30, check=True).stdout.strip()

    try:
        commit = git("rev-parse", "--short", "HEAD")
        dirty = bool(git("status", "--porcelain", "--untracked-files=no", "--", "maris_vision"))
    except (OSError, subprocess.SubprocessError):
        return "commit unknown (not a git checkout)"
    return f"commit {commit}{' + uncommitted changes' if dirty else ''}"


def write_section(page: Path, key: str, body: str) -> None:
    """Replace (or append) the section between `<!-- bench:KEY -->` markers, keeping the rest of the page."""
    start, end = f"<!-- bench:{key} -->", f"<!-- /bench:{key} -->"
    text = page.read_text() if page.exists() else PAGE_HEADER
    block = f"{start}\n{body.rstrip()}\n{end}"
    if start in text and end in text:
        text = text[: text.index(start)] + block + text[text.index(end) + len(end) :]
    else:
        text = text.rstrip() + "\n\n" + block + "\n"
    page.parent.mkdir(parents=True, exist_ok=True)
    page.write_text(text)
