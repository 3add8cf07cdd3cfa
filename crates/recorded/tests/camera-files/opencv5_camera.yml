%YAML 1.2
---
calibration_time: "Sat 01 Aug 2026 12:00:00 CEST"
image_width: 1280
image_height: 720
camera_matrix: !!opencv-matrix
   rows: 3
   cols: 3
   dt: d
   data: [ 1000., 0., 639.5, 0., 1000., 359.5, 0., 0., 1. ]
distortion_coefficients: !!opencv-nd-matrix
   sizes: [ 5 ]
   dt: d
   data: [ -0.25, 0.125, 0.001, -0.00050000000000000001, 0. ]
avg_reprojection_error: 0.25
per_view_reprojection_errors: !!opencv-nd-matrix
   sizes: [ 2 ]
   dt: f
   data: [ 0.25, 0.5 ]
