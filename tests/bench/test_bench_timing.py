"""The shared timing loop calls what it times once per index and reports a rate and a median; the reference workload runs."""

import time

from maris_vision.bench.timing import reference_workload_ms, time_calls


def test_time_calls_calls_each_index_once_and_measures_the_calls():
    seen = []

    def call(i: int) -> None:
        seen.append(i)
        time.sleep(0.002)

    timing = time_calls(call, 5, first=1)
    assert seen == [1, 2, 3, 4, 5]
    assert 0.002 <= timing.median_s < 0.1 and 0 < timing.calls_per_s <= 1 / 0.002


def test_the_reference_workload_takes_some_milliseconds():
    assert 0.0 < reference_workload_ms(repeats=3) < 1000.0
