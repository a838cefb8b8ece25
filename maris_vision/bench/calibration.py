"""`make bench` section `calibration`: `maris calib` on rendered underwater ChArUco views, against the true cameras.

Board poses are rendered in coastal water through the full raw-image pipeline and calibrated as
`maris calib` does; the truth is the MuJoCo cameras of render/uvms.xml. Reported: reprojection
RMS, focal length and principal point errors per camera, the baseline and the left-to-right
rotation error.
"""

from __future__ import annotations

import tempfile
from pathlib import Path

from maris_vision.bench.report import command, machine_line
from maris_vision.calib.underwater import calibrate_underwater


def calibration_section(views: int = 30) -> str:
    """`maris calib` on rendered underwater ChArUco views, against the model's true cameras."""
    with tempfile.TemporaryDirectory() as tmp:
        report = calibrate_underwater(Path(tmp), water="coastal", views=views, seed=0)
    f, pp = report.focal_error_pct, report.principal_point_error_px
    rows = [
        ("reprojection RMS, left / right / stereo", f"{report.rms_left_px:.3f} / {report.rms_right_px:.3f} / {report.rms_stereo_px:.3f} px", "<= 0.3 px"),
        ("focal length error fx, fy (left)", f"{f['left_fx']:+.3f} %, {f['left_fy']:+.3f} %", "within 0.5 %"),
        ("focal length error fx, fy (right)", f"{f['right_fx']:+.3f} %, {f['right_fy']:+.3f} %", "within 0.5 %"),
        ("principal point error cx, cy (left)", f"{pp['left_cx']:+.2f}, {pp['left_cy']:+.2f} px", ""),
        ("principal point error cx, cy (right)", f"{pp['right_cx']:+.2f}, {pp['right_cy']:+.2f} px", ""),
        ("baseline", f"{report.baseline_m * 1000:.2f} mm (error {report.baseline_error_mm:+.3f} mm)", "within 1 mm"),
        ("left-to-right rotation error", f"{report.rotation_error_deg:.3f} deg", ""),
    ]
    lines = [
        "## Stereo calibration from underwater ChArUco views (issue 2)",
        "",
        f"{command(f'the same as `maris calib --water coastal --views {views} --seed 0`')}.  ",
        machine_line(),
        "",
        f"{report.views_rendered} board poses rendered in coastal water through the full raw-image pipeline;",
        f"{report.pairs_used} seen by both cameras. Truth: the MuJoCo cameras of render/uvms.xml.",
        "",
        "| figure | measured | target |",
        "| --- | --- | --- |",
        *[f"| {name} | {value} | {target} |" for name, value, target in rows],
    ]
    return "\n".join(lines)
