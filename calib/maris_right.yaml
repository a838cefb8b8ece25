image_width: 640
image_height: 480
camera_name: maris_right
camera_matrix:
  rows: 3
  cols: 3
  data: [554.2622128147116, 0.0, 319.5, 0.0, 554.2622128147116, 239.5, 0.0, 0.0, 1.0]
distortion_model: plumb_bob
distortion_coefficients:
  rows: 1
  cols: 5
  data: [0.088, -0.055, -0.0003, 0.0006, 0.01]
rectification_matrix:
  rows: 3
  cols: 3
  data: [1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0]
projection_matrix:
  rows: 3
  cols: 4
  data: [572.6073947424009, 0.0, 319.5581588745117, -68.7128873690881, 0.0, 572.6073947424009,
    239.54385566711426, 0.0, 0.0, 0.0, 1.0, 0.0]
