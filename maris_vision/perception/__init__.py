"""The model-based stereo pose tracker (issue 4)."""
