"""A short soak (`make test-all`): a `maris serve` process at 10 Hz with three subscribers (the 30-minute one is `make bench`)."""

import pytest

from maris_vision.bench.load_generator import run_load
from maris_vision.datasets.bop import BopStereoDataset
from maris_vision.service.process import ServiceProcess, free_ports, write_config


@pytest.mark.slow  # 20 s of load; the service's load handling is in CI's subset (test_service)
def test_short_soak_at_10_hz_three_subscribers(tmp_path, smoke):
    ports = free_ports()
    service = ServiceProcess(write_config(tmp_path / "service.yaml", ports, rig=str(smoke / "camera_rig.yaml")), threads=1)
    try:
        result = run_load(service, ports, smoke_frames_of(smoke), rate_hz=10.0, duration_s=20.0, subscribers=3)
    finally:
        assert service.stop() == 0
    assert result.errors == 0 and result.frames_rejected == 0
    assert result.frames_processed >= 0.5 * result.frames_sent
    # Every subscriber gets every pose (none is slow here); frames the tracker skipped are counted as drops.
    assert min(result.poses_received) >= result.frames_processed - 2
    assert result.frames_processed + result.frames_dropped_by_service + result.frames_dropped_by_client >= result.frames_sent - 2
    settled = [mib for t, mib in result.rss_mib if t >= 5.0]
    assert settled[-1] <= 1.10 * settled[0], f"resident memory grew from {settled[0]:.0f} to {settled[-1]:.0f} MiB"
    assert result.rss_max_mib <= 1536


def smoke_frames_of(dataset_dir):
    """The frames of a dataset's first scene as a live system receives them."""
    dataset = BopStereoDataset(dataset_dir, "test")
    return [sample.live_frame() for sample in dataset.frames(dataset.scenes()[0])]
