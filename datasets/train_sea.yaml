# Training data for the segmentation network at sea (issue 23, item 4): all three worlds, all four
# water classes, both lighting modes, the library objects and the procedural families training may
# draw (never rock or wheel, the held-out ones), with each scene's site look randomised (floor,
# object finish and fouling, backscatter colour, lamp mounting, exposure; docs/decisions.md).
# 168 scenes = 7 of each world x water x lighting combination; 17 objects (coprime with the 24
# combinations, so every object meets many of them).
name: train_sea
seed: 23
split: train
world: [pool, seabed, harbour]
objects: [pipe_grey, can, box, valve_wheel, t_junction]
procedural: {families: [lathe, extrusion, pipe_fitting, handled_box], per_family: 3}
water: [clear, coastal, turbid, extreme]
lighting: [static, dynamic]
domain_randomisation: true
scenes: 168
frames_per_scene: 20
camera_rate_hz: 10
distance_m: [0.5, 2.0]
arm_occlusion: [0.0, 0.5]
