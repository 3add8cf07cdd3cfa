image_width: 640
image_height: 480
camera_name: opencv_left
camera_matrix:
  rows: 3
  cols: 3
  data: [537.6690905631401, 0.0, 340.2625367697949, 0.0, 537.6690905631401, 236.67247547441107, 0.0, 0.0, 1.0]
distortion_model: plumb_bob
distortion_coefficients:
  rows: 1
  cols: 5
  data: [-0.276407007077047, 0.04945072089431892, 0.002218390228738652, -0.0005666436868592085, 0.05262786592810983]
rectification_matrix:
  rows: 3
  cols: 3
  data: [1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0]
projection_matrix:
  rows: 3
  cols: 4
  data: [537.6690905631401, 0.0, 340.2625367697949, 0.0, 0.0, 537.6690905631401, 236.67247547441107, 0.0, 0.0, 0.0, 1.0, 0.0]
