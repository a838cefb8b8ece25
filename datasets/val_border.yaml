# Tuning set of the image-border handling (issue 23, item 7): close range, so that the bodies' ends
# leave the image during the approach. Validation data: thresholds may be chosen on it, never on test.
name: val_border
seed: 2323
split: val
world: pool
objects: [pipe_orange, amphora]
water: [clear, coastal, turbid]
lighting: [static, dynamic]
scenes: 12
frames_per_scene: 30
camera_rate_hz: 10
distance_m: [0.4, 0.8]
arm_occlusion: [0.0, 0.5]
