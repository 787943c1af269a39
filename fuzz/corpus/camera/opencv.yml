%YAML:1.0
---
camera_name: photonfocus_dr1_binned4
image_width: 512
image_height: 272
camera_matrix: !!opencv-matrix
   rows: 3
   cols: 3
   dt: d
   data: [ 2.7272727272727275e+02, 0., 2.5550000000000000e+02, 0.,
       2.7272727272727275e+02, 1.3550000000000000e+02, 0., 0., 1. ]
distortion_coefficients: !!opencv-matrix
   rows: 5
   cols: 1
   dt: d
   data: [ -1.0e-01, 1.0e-02, 1.0e-04, -2.0e-04, 0. ]
