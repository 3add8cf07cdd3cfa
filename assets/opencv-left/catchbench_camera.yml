%YAML:1.0
# Calibrated by `catchbench calibrate --images` from 9 images of 640x480 px (0 at known world poses).
# RMS reprojection 0.1959 px.
---
image_width: 640
image_height: 480
camera_matrix: !!opencv-matrix
   rows: 3
   cols: 3
   dt: d
   data: [ 532.8235506666855, 0.0, 341.55845428062435, 0.0, 532.8235506666855, 234.7475412072435, 0.0, 0.0, 1.0 ]
distortion_coefficients: !!opencv-matrix
   rows: 5
   cols: 1
   dt: d
   data: [ -0.29368277157155376, 0.11413677456877805, 0.0, 0.0, 0.0 ]
