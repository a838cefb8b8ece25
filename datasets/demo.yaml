# The main job's tracking run (make demo): one approach to the orange pipe in coastal water, the arm
# passing through the view.
name: demo
seed: 5
split: test
world: pool
objects: [pipe_orange]
water: [coastal]
lighting: [static]
scenes: 1
frames_per_scene: 40
camera_rate_hz: 10
distance_m: [0.6, 1.8]
arm_occlusion: [0.2, 0.5]
