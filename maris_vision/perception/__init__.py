"""The model-based stereo pose tracker and its parts (`tracker.py` says which does what); the segmentation network."""
