%YAML:1.0
---
image_size: [ 640, 480 ]
Camera_Matrix: !!opencv-matrix
   rows: 3
   cols: 3
   dt: d
   data: [ 6.5e+02, 0., 3.195e+02, 0., 6.5e+02, 2.395e+02, 0., 0., 1. ]
Distortion_Coefficients: !!opencv-matrix
   rows: 8
   cols: 1
   dt: d
   data: [ -2.0e-01, 5.0e-02, 0., 0., 0., 0., 0., 0. ]
