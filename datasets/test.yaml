# The evaluation set of the acceptance figures: every water class the tracker must handle, the arm
# passing through the view, approaches from 2 m to 0.5 m.
name: test
seed: 7
split: test
world: pool
objects: [pipe_orange, amphora]
water: [clear, coastal, turbid]
lighting: [static, dynamic]
scenes: 12
frames_per_scene: 60
camera_rate_hz: 10
distance_m: [0.5, 2.0]
arm_occlusion: [0.0, 0.5]
