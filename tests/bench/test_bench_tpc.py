"""The `make bench` section of the controller renders and measures the stack it names (speed is the bench's to judge, not a test's)."""

from maris_vision.bench.tpc import measure, tpc_solve_section


def test_tpc_section_is_markdown_with_figures():
    text = tpc_solve_section(n=200)
    assert text.startswith("## Task-priority control") and "| full tick" in text and "solves/s" in text
    assert "reference workload" in text and "full ticks per reference workload" in text


def test_measure_reports_the_full_stack():
    m = measure(n=100)
    assert m["rows"] == [8, 3, 1, 6, 6]  # the approach stack, every objective evaluated
    assert all(m[k] > 0 for k in ("tick_per_s", "tick_us", "solve_per_s", "solve_us"))
