"""ROI stereo: what the matcher reads on a textureless body, with and without the background blanked; its bias and sub-pixel precision."""

from pathlib import Path

import cv2
import numpy as np
import pytest

from maris_vision.datasets.bop import BopStereoDataset
from maris_vision.perception.evidence import EvidenceImage
from maris_vision.perception.rectify import Rectifier
from maris_vision.perception.roi_stereo import ObjectStereo, RoiStereo, StereoParams, object_only, texture
from maris_vision.rig import SIDES

H, W = 240, 320
BACKGROUND_DISPARITY, DISC_DISPARITY = 18, 30
SEABED = cv2.GaussianBlur(np.random.default_rng(1).random((H, W + 64)).astype(np.float32) * 255, (0, 0), 1.2)
ROWS, COLUMNS = np.mgrid[0:H, 0:W]


def _view(background_shift: int, disc_centre_x: int) -> tuple[np.ndarray, np.ndarray]:
    """A textured seabed with a plain, faintly shaded disc in front; the image and the disc's mask."""
    image = SEABED[:, background_shift : background_shift + W].copy()
    disc = (COLUMNS - disc_centre_x) ** 2 + (ROWS - 120) ** 2 < 50**2
    image[disc] = 110 + 0.4 * (COLUMNS[disc] - disc_centre_x)
    return np.clip(image, 0, 255).astype(np.uint8), disc


def test_a_plain_body_is_filled_in_but_measured_only_at_its_outline():
    """A plain body's interior has nothing to match: the matcher fills it in, from the outline once the background
    is blanked, from the seabed's texture otherwise (the failure the blanking guards against). The texture rule
    calls only the outline measured, and blanked it has the body's own disparity."""
    left, disc_left = _view(0, 200)
    right, disc_right = _view(BACKGROUND_DISPARITY, 200 - DISC_DISPARITY)
    roi, search = (130, 60, 270, 180), (14.0, 34.0)
    disc = disc_left[60:180, 130:270]
    interior = cv2.erode(disc_left.astype(np.uint8), np.ones((9, 9), np.uint8)).astype(bool)[60:180, 130:270]
    stereo = RoiStereo()
    evidence = {side: EvidenceImage.of(mask[40:200, 100:300].astype(np.float32), (100, 40, 300, 200), None)
                for side, mask in (("left", disc_left), ("right", disc_right))}  # fmt: skip
    whole = (0, 0, W, H)
    blanked = stereo.compute(object_only(left, evidence["left"], whole), object_only(right, evidence["right"], whole), roi, search).disparity
    raw = stereo.compute(left, right, roi, search).disparity
    assert np.mean(np.abs(blanked[interior] - DISC_DISPARITY) < 1.0) > 0.95  # filled in from the outline
    assert np.mean(np.abs(raw[interior] - DISC_DISPARITY) < 1.0) < 0.8  # unless the seabed claims it
    textured = texture(left, roi, stereo.params.block_size) >= stereo.params.texture_min
    blanked, raw = np.where(textured, blanked, np.nan), np.where(textured, raw, np.nan)
    assert not np.isfinite(blanked[interior]).any()
    kept = blanked[disc][np.isfinite(blanked[disc])]
    assert kept.size > 0.05 * disc.sum()
    assert np.all(np.abs(kept - DISC_DISPARITY) < 1.0)
    raw_kept = raw[disc][np.isfinite(raw[disc])]
    assert np.mean(np.abs(raw_kept - BACKGROUND_DISPARITY) < 2.0) > 0.3


def test_refinement_reads_a_sub_pixel_disparity_exactly():
    """A textured plane shifted by 23.37 px: the Lucas-Kanade steps take the matcher's estimate to within 0.05 px."""
    truth = 23.37
    texture = cv2.GaussianBlur(np.random.default_rng(2).random((H, W)).astype(np.float32) * 255, (0, 0), 1.5)
    columns = (np.arange(W, dtype=np.float32)[None, :] + truth).repeat(H, 0)
    rows = np.arange(H, dtype=np.float32)[:, None].repeat(W, 1)
    left = np.clip(texture, 0, 255).astype(np.uint8)
    right = np.clip(cv2.remap(texture, columns, rows, cv2.INTER_CUBIC), 0, 255).astype(np.uint8)  # right(x) = left(x + d)
    roi = (100, 60, 260, 180)
    refined = RoiStereo().compute(left, right, roi, (16.0, 32.0)).disparity
    matched = RoiStereo(StereoParams(refine_iterations=0)).compute(left, right, roi, (16.0, 32.0)).disparity
    assert np.isfinite(refined).mean() > 0.8
    assert abs(np.nanmedian(refined) - truth) < 0.05
    assert np.nanmedian(np.abs(refined - truth)) < np.nanmedian(np.abs(matched - truth))


@pytest.fixture(scope="module")
def clear_pool(tmp_path_factory) -> Path:
    """Three plain library objects in clear pool water at 0.8-1.5 m, rendered (2 frames each)."""
    from maris_vision.datasets.generator import generate

    directory = tmp_path_factory.mktemp("stereo_bias")
    spec = directory / "stereo_bias.yaml"
    spec.write_text(
        "name: stereo_bias\nseed: 7\nsplit: test\nworld: pool\nobjects: [pipe_grey, can, box]\nwater: [clear]\n"
        "lighting: [static]\nscenes: 3\nframes_per_scene: 2\ncamera_rate_hz: 10\ndistance_m: [0.8, 1.5]\narm_occlusion: [0.0, 0.0]\n"
    )
    generate(str(spec), directory / "data", workers=1)
    return directory / "data"


def test_object_stereo_bias_on_rendered_plain_bodies(clear_pool):
    """Rendered plain bodies: the matcher alone reads 0.8 px or more too far; refined, less; its textured pixels within 0.4 px.

    Per frame the median error still spreads by about half a pixel either way (docs/decisions.md:
    "Stereo without its bias" has the figures over 192 val frames).
    """
    dataset = BopStereoDataset(clear_pool, "test")
    rig = dataset.rig()
    rectifier = Rectifier(rig)
    fB = float(-rig.P2[0, 3])
    params = StereoParams()
    biases: dict[str, list[float]] = {"matcher alone": [], "refined": [], "refined, textured": []}
    for scene_id in dataset.scenes():
        for sample in dataset.frames(scene_id):
            rectified = {side: rectifier.image(side, sample.rgb[side]) for side in SIDES}
            masks = {side: rectifier.labels(side, sample.mask_visib[side][0].astype(np.uint8)) > 0 for side in SIDES}
            # Evidence as the network gives it: reaching a pixel or two past the outline.
            reach = {side: cv2.dilate(masks[side].astype(np.uint8), np.ones((5, 5), np.uint8)) for side in SIDES}
            evidence = {side: EvidenceImage.of(reach[side].astype(np.float32), (0, 0, *rig.size), None) for side in SIDES}
            truth = rig.left_disparity(rectifier.labels("left", sample.depth["left"].astype(np.float32)))
            ys, xs = np.nonzero(masks["left"])
            roi = (max(0, xs.min() - 8), max(0, ys.min() - 8), min(rig.size[0], xs.max() + 8), min(rig.size[1], ys.max() + 8))
            depth = fB / np.median(truth[masks["left"]])
            body = masks["left"][roi[1] : roi[3], roi[0] : roi[2]]
            grey = object_only(cv2.cvtColor(rectified["left"][roi[1] : roi[3], roi[0] : roi[2]], cv2.COLOR_RGB2GRAY), evidence["left"], roi)
            textured = texture(grey, (0, 0, grey.shape[1], grey.shape[0]), params.block_size) >= params.texture_min
            for name, setting, keep in (("matcher alone", StereoParams(refine_iterations=0), body), ("refined", params, body),
                                        ("refined, textured", params, body & textured)):  # fmt: skip
                found = ObjectStereo(fB, RoiStereo(setting)).disparity(rectified, None, evidence, roi, (0.8 * depth, 1.25 * depth))
                error = (found.disparity - truth[roi[1] : roi[3], roi[0] : roi[2]])[keep]
                biases[name].append(float(np.median(error[np.isfinite(error)])))
    medians = {name: float(np.median(values)) for name, values in biases.items()}
    assert medians["matcher alone"] < -0.8, biases
    assert medians["matcher alone"] < medians["refined"] < 0, biases
    assert abs(medians["refined, textured"]) < 0.4, biases


def test_object_only_blanks_outside_the_evidence_and_its_roi():
    """Pixels the evidence calls object keep their value; the rest of the crop, inside its ROI or not, is black."""
    grey = np.full((10, 20), 200, np.uint8)
    probability = np.zeros((4, 6), np.float32)
    probability[1:3, 2:5] = 0.9
    evidence = EvidenceImage.of(probability, (8, 3, 14, 7), None)
    out = object_only(grey, evidence, (5, 1, 25, 11))  # the crop starts at column 5, row 1
    assert out.sum() == 200 * 6
    assert np.all(out[3:5, 5:8] == 200)
