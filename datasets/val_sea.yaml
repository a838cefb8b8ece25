# Validation data for the network trained on train_sea: the same worlds, waters, lighting, library
# objects and families, randomised alike, but its own seed and procedural shapes from the val
# block (none of train_sea's). 48 scenes = 2 of each combination; 13 objects (coprime with 24).
name: val_sea
seed: 24
split: val
world: [pool, seabed, harbour]
objects: [pipe_grey, can, box, valve_wheel, t_junction]
procedural: {families: [lathe, extrusion, pipe_fitting, handled_box], per_family: 2}
water: [clear, coastal, turbid, extreme]
lighting: [static, dynamic]
domain_randomisation: true
scenes: 48
frames_per_scene: 10
camera_rate_hz: 10
distance_m: [0.5, 2.0]
arm_occlusion: [0.0, 0.5]
