"""Run independent jobs (scenes to render, scenes to evaluate) here, in worker processes, or on Ray.

One path for every dataset command that fans out: in this process (`workers` 1), in a pool of
`workers` spawned processes (spawn: every worker opens its own GL context, which a forked copy of
ours must not share), or as Ray tasks of one CPU each (`ray_address`: an address, "auto", or
"local" to start a cluster on this machine). Results come back as jobs finish, in no fixed order.
"""

from __future__ import annotations

import multiprocessing as mp
from collections.abc import Callable, Iterator, Sequence
from concurrent.futures import ProcessPoolExecutor, as_completed
from typing import Any


def run_jobs(
    function: Callable[..., Any], jobs: Sequence[tuple], workers: int = 1, ray_address: str | None = None
) -> Iterator[Any]:
    """`function(*job)` for every job; yields each result as its job finishes (a worker's error is raised here)."""
    if ray_address is not None:
        yield from _on_ray(function, jobs, ray_address, workers)
    elif workers <= 1:
        for job in jobs:
            yield function(*job)
    else:
        with ProcessPoolExecutor(max_workers=workers, mp_context=mp.get_context("spawn")) as pool:
            for future in as_completed([pool.submit(function, *job) for job in jobs]):
                yield future.result()


def _on_ray(function: Callable[..., Any], jobs: Sequence[tuple], address: str, workers: int) -> Iterator[Any]:
    """Jobs as Ray tasks (one CPU each), on a cluster already joined, the one at `address`, or a local one."""
    import ray  # only needed for --ray

    started_here = not ray.is_initialized()
    if started_here:
        local = address == "local"
        ray.init(address=None if local else address, num_cpus=max(workers, 1) if local else None,
                 include_dashboard=False, log_to_driver=False)  # fmt: skip
    try:
        task = ray.remote(num_cpus=1, max_retries=2)(function)
        pending = [task.remote(*job) for job in jobs]
        while pending:
            done, pending = ray.wait(pending, num_returns=1)
            yield ray.get(done[0])
    finally:
        if started_here:
            ray.shutdown()
