# The validation matrix: tune every threshold, weight and training choice on these cells (never on
# matrix_test). Each cell (world x water x group) is one dataset; `maris matrix generate matrix_val`.
name: matrix_val
split: val
seed: 2301
worlds: [pool, seabed, harbour]
waters: [clear, coastal, turbid, extreme]
groups:  # a group is the DatasetSpec fields it sets
  library:
    objects: [pipe_orange, pipe_grey, amphora, can, box, valve_wheel, t_junction]
  procedural:  # families the segmentation network may be trained on (other seeds: train's block)
    procedural: {families: [lathe, extrusion, pipe_fitting, handled_box], per_family: 3}
  unseen:  # HELD_OUT_FAMILIES: never in any training spec
    procedural: {families: [rock, wheel], per_family: 5}
cell:  # DatasetSpec fields every cell shares: 10 approaches of 60 frames from 2 m to 0.5 m, the arm in view
  scenes: 10
  frames_per_scene: 60
  lighting: [static, dynamic]
  camera_rate_hz: 10
  distance_m: [0.5, 2.0]
  arm_occlusion: [0.0, 0.5]
by_water:
  # Extreme water's accuracy figures count the frames within 0.8 m (the object fades into the
  # backscatter about 1 m away): approaches that end close enough to give 600 such frames.
  extreme:
    scenes: 18
    distance_m: [0.4, 1.1]
