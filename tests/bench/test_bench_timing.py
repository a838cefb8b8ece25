"""The shared timing loop calls what it times once per index and reports a rate and a median; the reference workload runs."""

import time

import cv2
import numpy as np
import torch

from maris_vision.bench.timing import one_thread, reference_workload_ms, time_calls


def test_time_calls_calls_each_index_once_and_measures_the_calls():
    seen = []

    def call(i: int) -> None:
        seen.append(i)
        time.sleep(0.002)

    timing = time_calls(call, 5, first=1)
    assert seen == [1, 2, 3, 4, 5]
    assert timing.median_s >= 0.002 and 0 < timing.calls_per_s <= 1 / 0.002  # lower bounds only: a busy machine is slower


def test_the_reference_workload_runs_and_reports_a_time():
    assert np.isfinite(reference_workload_ms(repeats=3)) and reference_workload_ms(repeats=3) > 0.0


def test_one_thread_limits_torch_and_opencv_inside_and_restores_them_after():
    before = torch.get_num_threads(), cv2.getNumThreads()
    with one_thread():
        assert (torch.get_num_threads(), cv2.getNumThreads()) == (1, 1)
    assert (torch.get_num_threads(), cv2.getNumThreads()) == before
