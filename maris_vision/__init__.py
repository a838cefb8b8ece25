"""maris-vision: stereo vision perception for underwater grasping, with its simulated world."""

__version__ = "0.1.0"
