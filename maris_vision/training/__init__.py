"""Training and evaluation of the segmentation network (`maris train`) on BOP-stereo renders.

By job: `data` rectifies and caches a dataset's images as the tracker sees them, `augment` cuts and
augments training samples from the cache, `train` runs the optimisation and writes the weights,
`report` the training log and curve beside them, `validation` the IoU of a network on a dataset.
"""
