# Tiny dataset for the tests: 2 short scenes, one per water class listed.
name: smoke
seed: 1
split: test
world: pool
objects: [pipe_orange]
water: [coastal, turbid]
lighting: [static]
scenes: 2
frames_per_scene: 3
camera_rate_hz: 10
distance_m: [0.8, 1.6]
arm_occlusion: [0.0, 0.5]
