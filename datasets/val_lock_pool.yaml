# Tuning set of the way out of a wrong lock (issue 23, item 5): lathe-turned and elongated bodies,
# whose poses are near-ambiguous (end over end, tilted in depth), in haze at mid range.
# Validation data: thresholds may be chosen on it, never on test.
name: val_lock_pool
seed: 2351
split: val
world: pool
objects: [pipe_orange, amphora]
procedural: {families: [lathe], per_family: 4}
water: [coastal, turbid]
lighting: [static, dynamic]
scenes: 6
frames_per_scene: 30
camera_rate_hz: 10
distance_m: [0.6, 1.5]
arm_occlusion: [0.0, 0.5]
