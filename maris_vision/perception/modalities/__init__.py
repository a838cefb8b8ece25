"""The tracker's modalities: each turns one kind of image evidence into Gauss-Newton normal equations."""
