"""Compact segmentation network: per-pixel object (and arm) probability from a rectified RGB image.

`SegNet` is a small U-Net of depthwise-separable convolutions (MobileNet-style blocks, batch norm,
ReLU): a stride-2 stem, three stride-2 encoder stages, a dilated bottleneck at 1/16 and a decoder
with skip connections back to 1/2 resolution, where a 1x1 head gives two logits: the target object
and the robot's arm. The arm head is a training aid (it teaches the net that the white/grey gripper
is not "the object"); the tracker reads only the object channel.

`ObjectSegmenter` is what the tracker calls. A region of interest is resized, whatever its
aspect, to a fixed `ROI_INPUT` square: the cost per call is constant, a thin ROI (a pipe lying
across the view) keeps resolution across its short side, and training sees exactly the same
distortion. The whole image goes in at `FULL_INPUT_LONG_SIDE` with its aspect kept. Each input is
normalised per channel by its own mean and standard deviation, so the water's colour cast and the
light level do not reach the net. The probability at the net's output resolution (half its input)
is resized bilinearly to the ROI's pixel size. For speed on one core the model runs in OpenCV's DNN
module, from an ONNX graph exported at load time with batch norm folded into the convolutions.
"""

from __future__ import annotations

import copy
import importlib.util
import io
import logging
import warnings
from collections.abc import Callable
from pathlib import Path
from typing import Any

import cv2
import numpy as np
import torch
from numpy.typing import NDArray
from torch import nn
from torch.nn.utils.fusion import fuse_conv_bn_eval

from maris_vision.errors import MarisError
from maris_vision.perception.preprocess import Preprocessor
from maris_vision.perception.roi import clip_roi

log = logging.getLogger(__name__)

WEIGHTS_DIR = Path(__file__).resolve().parent / "weights"
DEFAULT_WEIGHTS = WEIGHTS_DIR / "segnet.pt"
ROI_INPUT = 128  # a ROI goes in as ROI_INPUT x ROI_INPUT
FULL_INPUT_LONG_SIDE = 320  # the whole image goes in with this longer side, aspect kept
STRIDE = 16  # input sides are multiples of this (the net's total down-sampling)
CLASSES = ("object", "arm")
WIDTHS = (16, 32, 56, 112)  # channels at 1/2, 1/4, 1/8, 1/16


def _dsconv(c_in: int, c_out: int, stride: int = 1, dilation: int = 1) -> nn.Sequential:
    """Depthwise 3x3 (stride, dilation) + BN + ReLU, then pointwise 1x1 + BN + ReLU."""
    return nn.Sequential(
        nn.Conv2d(c_in, c_in, 3, stride, padding=dilation, dilation=dilation, groups=c_in, bias=False),
        nn.BatchNorm2d(c_in),
        nn.ReLU(inplace=True),
        nn.Conv2d(c_in, c_out, 1, bias=False),
        nn.BatchNorm2d(c_out),
        nn.ReLU(inplace=True),
    )


class SegNet(nn.Module):
    """Small depthwise-separable U-Net: (N,3,H,W) normalised RGB -> (N,2,H/2,W/2) logits (object, arm)."""

    def __init__(self, widths: tuple[int, int, int, int] = WIDTHS):
        super().__init__()
        w1, w2, w3, w4 = widths
        self.stem = nn.Sequential(nn.Conv2d(3, w1, 3, 2, 1, bias=False), nn.BatchNorm2d(w1), nn.ReLU(inplace=True))
        self.enc2 = nn.Sequential(_dsconv(w1, w2, 2), _dsconv(w2, w2))
        self.enc3 = nn.Sequential(_dsconv(w2, w3, 2), _dsconv(w3, w3))
        self.enc4 = nn.Sequential(_dsconv(w3, w4, 2), _dsconv(w4, w4, dilation=2), _dsconv(w4, w4, dilation=4))
        self.dec3 = _dsconv(w4 + w3, w3)
        self.dec2 = _dsconv(w3 + w2, w2)
        self.dec1 = _dsconv(w2 + w1, w1)
        self.head = nn.Conv2d(w1, len(CLASSES), 1)

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        """Logits at half the input resolution."""
        s1 = self.stem(x)
        s2 = self.enc2(s1)
        s3 = self.enc3(s2)
        s4 = self.enc4(s3)
        y = self.dec3(torch.cat([_up(s4), s3], 1))
        y = self.dec2(torch.cat([_up(y), s2], 1))
        y = self.dec1(torch.cat([_up(y), s1], 1))
        return self.head(y)


def _up(x: torch.Tensor) -> torch.Tensor:
    """Bilinear up-sampling by 2."""
    return nn.functional.interpolate(x, scale_factor=2.0, mode="bilinear", align_corners=False)


def fuse_batchnorm(model: nn.Module) -> nn.Module:
    """The eval-mode model with every Conv2d + BatchNorm2d pair folded into one conv (faster inference)."""
    for module in model.modules():
        if isinstance(module, nn.Sequential):
            for i in range(len(module) - 1):
                conv, bn = module[i], module[i + 1]
                if isinstance(conv, nn.Conv2d) and isinstance(bn, nn.BatchNorm2d):
                    module[i] = fuse_conv_bn_eval(conv, bn)
                    module[i + 1] = nn.Identity()
    return model


def to_onnx(model: SegNet) -> bytes:
    """A copy of the model with batch norm folded, as an ONNX graph whose batch size and image size are free."""
    if importlib.util.find_spec("onnx") is None:  # torch's exporter needs it; say so rather than torch's traceback
        raise MarisError("the onnx package is missing (it is a dependency: re-run scripts/setup-env)")
    model = fuse_batchnorm(copy.deepcopy(model).eval())
    buffer = io.BytesIO()
    with torch.inference_mode(), warnings.catch_warnings():
        # The exporter used is torch's TorchScript-based one: deprecated in favour of torch.export, which
        # needs onnxscript, but it handles this plain feed-forward graph exactly (test_segnet). Only its
        # two deprecation notices are silenced, so that other warnings still show.
        warnings.filterwarnings("ignore", "You are using the legacy TorchScript-based ONNX export", DeprecationWarning)
        warnings.filterwarnings("ignore", "The feature will be removed", DeprecationWarning)
        torch.onnx.export(model, torch.zeros(1, 3, ROI_INPUT, ROI_INPUT), buffer, dynamo=False, opset_version=17,
                          input_names=["image"], output_names=["logits"],
                          dynamic_axes={"image": {0: "n", 2: "h", 3: "w"}, "logits": {0: "n", 2: "h2", 3: "w2"}})  # fmt: skip
    return buffer.getvalue()


class OpenCVNet:
    """An ONNX graph run by OpenCV's DNN module: (N,3,H,W) float32 in, its one output out."""

    def __init__(self, onnx_graph: bytes):
        # Twice torch's speed on one core for this graph (docs/decisions.md: "Segmentation network in OpenCV's DNN module").
        self._net = cv2.dnn.readNetFromONNX(np.frombuffer(onnx_graph, np.uint8))

    def __call__(self, x: NDArray[np.float32]) -> NDArray[np.float32]:
        """The graph's output for one input batch."""
        self._net.setInput(x)
        return self._net.forward()


def normalise(rgb: NDArray[np.uint8]) -> NDArray[np.float32]:
    """HxWx3 uint8 -> 3xHxW float32 with zero mean and unit standard deviation per channel."""
    mean, std = (v.ravel() for v in cv2.meanStdDev(rgb))
    scale = 1.0 / np.maximum(std, 4.0)  # floor: a flat patch is not blown up to noise
    # One pass in OpenCV, (x - mean) * scale and the layout change: a fifth of the time of numpy's.
    params = cv2.dnn.Image2BlobParams(scalefactor=tuple(scale), mean=tuple(mean), ddepth=cv2.CV_32F)
    return cv2.dnn.blobFromImageWithParams(rgb, params)[0]


def network_input(image: NDArray[np.uint8], preprocessor: Preprocessor | None) -> NDArray[np.float32]:
    """What the network reads of an image at its input size: the lighting preprocessing it was trained with (if any), normalised."""
    return normalise(image if preprocessor is None else preprocessor(image))


def full_input_size(width: int, height: int) -> tuple[int, int]:
    """Network input (w, h) for a whole image: longer side FULL_INPUT_LONG_SIDE, multiples of STRIDE."""
    scale = FULL_INPUT_LONG_SIDE / max(width, height)
    return tuple(max(STRIDE, round(side * scale / STRIDE) * STRIDE) for side in (width, height))  # type: ignore[return-value]


def save_weights(model: SegNet, path: str | Path, meta: dict[str, Any]) -> None:
    """Write the model's state dict (half precision, to stay small) and its metadata."""
    state = {k: (v.half() if v.is_floating_point() else v) for k, v in model.state_dict().items()}
    Path(path).parent.mkdir(parents=True, exist_ok=True)
    torch.save({"format": "maris-segnet-1", "widths": list(model_widths(model)), "state": state, "meta": meta}, path)


def model_widths(model: SegNet) -> tuple[int, ...]:
    """The channel widths a SegNet was built with."""
    return (model.stem[0].out_channels, model.enc2[0][3].out_channels, model.enc3[0][3].out_channels,
            model.enc4[0][3].out_channels)  # fmt: skip


def load_model(path: str | Path) -> tuple[SegNet, dict[str, Any]]:
    """A SegNet (eval mode, float32) and its metadata from a weights file; MarisError naming the file."""
    path = Path(path)
    if not path.is_file():
        raise MarisError("segmentation weights not found (train them with `maris train`)", path)
    try:
        blob = torch.load(path, map_location="cpu", weights_only=True)
        model = SegNet(tuple(blob["widths"]))
        model.load_state_dict({k: v.float() if v.is_floating_point() else v for k, v in blob["state"].items()})
    except Exception as exc:  # torch raises many types for a corrupt or foreign file
        raise MarisError(f"unreadable segmentation weights ({type(exc).__name__}: {exc})", path) from exc
    return model.eval(), dict(blob.get("meta", {}))


class ObjectSegmenter:
    """Per-pixel object probability from a rectified RGB image (OpenCV's DNN module on the CPU; `from_model`: torch).

    The network runs on OpenCV's threads (`cv2.setNumThreads`; the speed bench pins one). Its output
    does not depend on their number (docs/decisions.md: "Segmentation network in OpenCV's DNN module").
    """

    def __init__(self, weights: str | Path | None = None):
        """Load the weights (None: the committed ones); MarisError naming a missing or corrupt file."""
        self.weights = Path(weights) if weights is not None else DEFAULT_WEIGHTS
        model, self.meta = load_model(self.weights)
        # A network trained on preprocessed input (`maris train --preprocess`) must read it the same way.
        self.preprocessor = Preprocessor() if self.meta.get("settings", {}).get("preprocess") else None
        self._forward: Callable[[NDArray[np.float32]], NDArray[np.float32]] = OpenCVNet(to_onnx(model))

    @classmethod
    def from_model(cls, model: SegNet, preprocessor: Preprocessor | None = None) -> ObjectSegmenter:
        """A segmenter around an in-memory torch model (used as is: put it in eval mode first), reading its input through `preprocessor`."""
        segmenter = cls.__new__(cls)
        segmenter.weights, segmenter.meta, segmenter.preprocessor = None, {}, preprocessor

        def forward(x: NDArray[np.float32]) -> NDArray[np.float32]:
            with torch.inference_mode():
                return model(torch.from_numpy(x)).numpy()

        segmenter._forward = forward
        return segmenter

    def probability(self, rgb: NDArray[np.uint8], roi: tuple[int, int, int, int] | None = None) -> NDArray[np.float32]:
        """Object probability in [0,1] of the region roi=(x0, y0, x1, y1) (exclusive x1,y1, clipped to the image) of a
        rectified RGB image, at the ROI's full pixel resolution (shape (y1-y0, x1-x0)); roi None = whole image."""
        return self.probabilities(rgb, roi, CLASSES.index("object"))[0]

    def probabilities(
        self, rgb: NDArray[np.uint8], roi: tuple[int, int, int, int] | None = None, channel: int | None = None
    ) -> NDArray[np.float32]:
        """(2, h, w) probabilities of the object and the arm over the ROI, as `probability` (one channel: (1, h, w))."""
        if rgb.dtype != np.uint8 or rgb.ndim != 3 or rgb.shape[2] != 3:
            raise ValueError(f"expected an RGB uint8 image, got {rgb.dtype} {rgb.shape}")
        height, width = rgb.shape[:2]
        x0, y0, x1, y1 = (0, 0, width, height) if roi is None else clip_roi(roi, width, height)
        channels = range(len(CLASSES)) if channel is None else [channel]
        if x1 <= x0 or y1 <= y0:
            return np.zeros((len(channels), max(y1 - y0, 0), max(x1 - x0, 0)), np.float32)
        size = full_input_size(width, height) if roi is None else (ROI_INPUT, ROI_INPUT)
        logits = self.logits(cv2.resize(rgb[y0:y1, x0:x1], size, interpolation=cv2.INTER_AREA))
        # The sigmoid at the net's resolution and a bilinear resize after it: a tenth of the work of
        # the other order on a large ROI, and the 0.5 level moves by well under an output pixel.
        out = [cv2.resize(_sigmoid(logits[c]), (x1 - x0, y1 - y0), interpolation=cv2.INTER_LINEAR) for c in channels]
        return np.stack(out).reshape(len(channels), y1 - y0, x1 - x0)

    def logits(self, net_input: NDArray[np.uint8]) -> NDArray[np.float32]:
        """(2, h/2, w/2) logits of an image already at the network's input size (sides multiples of 16)."""
        return self._forward(network_input(net_input, self.preprocessor)[None])[0]


def _sigmoid(x: NDArray[np.float32]) -> NDArray[np.float32]:
    """Logistic function, float32."""
    return (0.5 * (1.0 + np.tanh(0.5 * x))).astype(np.float32, copy=False)
