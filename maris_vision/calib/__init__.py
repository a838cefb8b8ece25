"""Stereo calibration: the ChArUco board, its MuJoCo model, and calibration from underwater views."""
