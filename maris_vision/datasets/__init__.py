"""Stereo datasets with exact ground truth (issue 3): specs, generator, BOP-stereo I/O, metrics."""
