%YAML 1.2
---
image_width: 640
image_height: 480
camera_matrix: !!opencv-matrix
   rows: 3
   cols: 3
   dt: d
   data: [ 537.66909056314012, 0., 340.26253676979491, 0.,
       537.66909056314012, 236.67247547441107, 0., 0., 1. ]
distortion_coefficients: !!opencv-matrix
   rows: 5
   cols: 1
   dt: d
   data: [ -0.27640700707704702, 0.049450720894318921,
       0.0022183902287386519, -0.00056664368685920854,
       0.052627865928109828 ]
