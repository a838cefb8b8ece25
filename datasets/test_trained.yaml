# Objects the segmentation network was trained on, in the test set's conditions: the reference the
# unseen-object figure of issue 4 is a ratio of (same water, same distances, new scenes and seed).
name: test_trained
seed: 11
split: test
world: pool
objects: [pipe_grey, can, box]
water: [clear, coastal, turbid]
lighting: [static, dynamic]
scenes: 6
frames_per_scene: 60
camera_rate_hz: 10
distance_m: [0.5, 2.0]
arm_occlusion: [0.0, 0.5]
