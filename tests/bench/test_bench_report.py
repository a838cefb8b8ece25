"""The benchmark page: a section is replaced between its markers, or appended, and the rest of the page kept."""

import datetime
import subprocess

from maris_vision.bench.report import PAGE_HEADER, command, machine_line, write_section
from maris_vision.paths import PROJECT_ROOT


def test_a_new_page_starts_with_the_header_and_gets_the_section(tmp_path):
    page = tmp_path / "docs" / "benchmarks.md"
    write_section(page, "tpc", "## TPC\n\nfigures\n\n")
    assert page.read_text() == PAGE_HEADER.rstrip() + "\n\n<!-- bench:tpc -->\n## TPC\n\nfigures\n<!-- /bench:tpc -->\n"


def test_a_section_is_replaced_in_place_and_the_others_kept(tmp_path):
    page = tmp_path / "benchmarks.md"
    write_section(page, "a", "old a")
    write_section(page, "b", "b")
    write_section(page, "a", "new a")
    text = page.read_text()
    assert "old a" not in text and text.index("new a") < text.index("<!-- bench:b -->")
    assert text.count("<!-- bench:a -->") == 1 and text.endswith("<!-- bench:b -->\nb\n<!-- /bench:b -->\n")


def test_the_command_line_names_the_command_the_date_and_the_commit():
    today = datetime.date.today().isoformat()
    commit = subprocess.run(["git", "rev-parse", "--short", "HEAD"], cwd=PROJECT_ROOT, capture_output=True, text=True, check=True).stdout.strip()
    assert command().startswith(f"Command: `make bench`, {today}, commit {commit}")
    assert command("`maris bench --only tpc`").startswith(f"Command: `make bench` (`maris bench --only tpc`), {today}, commit {commit}")
    assert machine_line().startswith("Machine: ") and " cores, Python " in machine_line() and machine_line().endswith(".")
