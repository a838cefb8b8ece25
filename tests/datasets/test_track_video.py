"""`maris track`: a video of one dataset scene with the tracker's outline, and a clear error for a missing scene."""

import cv2
import pytest

from maris_vision.datasets.track_video import track_scene
from maris_vision.errors import MarisError


def test_track_writes_a_video_of_both_images(smoke, tmp_path):
    video = tmp_path / "scene0.mp4"
    records = track_scene(smoke, 0, video)
    capture = cv2.VideoCapture(str(video))
    frames = int(capture.get(cv2.CAP_PROP_FRAME_COUNT))
    ok, image = capture.read()
    assert ok and frames == len(records) == 3 and image.shape == (480, 1280, 3)
    assert all(r["state"] == "tracking" for r in records)


def test_track_names_a_missing_scene(smoke, tmp_path):
    from maris_vision.datasets.track_video import track_scene

    with pytest.raises(MarisError, match="scene 99 not in the dataset"):
        track_scene(smoke, 99, tmp_path / "x.mp4")
