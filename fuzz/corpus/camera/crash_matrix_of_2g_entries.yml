%YAML:1.0
image_width: 640
image_height: 480
camera_matrix: !!opencv-matrix
   rows: 65536
   cols: 32768
   dt: d
   data: [ 1. ]
