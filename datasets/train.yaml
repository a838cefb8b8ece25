# Training data for the segmentation network: many short scenes of objects other than the test
# set's, in every water class and lighting mode.
name: train
seed: 3
split: train
world: pool
objects: [pipe_grey, can, box, valve_wheel, t_junction]
water: [clear, coastal, turbid, extreme]
lighting: [static, dynamic]
scenes: 120
frames_per_scene: 20
camera_rate_hz: 10
distance_m: [0.5, 2.0]
arm_occlusion: [0.0, 0.5]
