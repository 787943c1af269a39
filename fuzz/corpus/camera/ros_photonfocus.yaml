# Photonfocus DR1-D2048x1088, the camera of the thesis experiment, with a 6 mm
# lens: nominal intrinsics from the data sheet, in ROS camera_info format.
# Replace by the output of `vilc calibrate camera` for a real camera.
#
#   sensor      2048 x 1088 px, square 5.5 um pixels (11.26 x 5.98 mm)
#   focal       fx = fy = f / pixel = 6e-3 m / 5.5e-6 m = 1090.909... px
#   principal   cx = (2048 - 1) / 2 = 1023.5, cy = (1088 - 1) / 2 = 543.5
#
# Pixel-centre convention (OpenCV, ROS): pixel (0, 0) has its centre at
# (0, 0) and covers [-0.5, 0.5), so the optical axis through the middle of
# the sensor lands on ((w - 1) / 2, (h - 1) / 2), not (w / 2, h / 2).
# Distortion is zero: a nominal model has no measured lens distortion.
image_width: 2048
image_height: 1088
camera_name: photonfocus_dr1_d2048x1088
camera_matrix:
  rows: 3
  cols: 3
  data: [1090.909090909091, 0, 1023.5, 0, 1090.909090909091, 543.5, 0, 0, 1]
distortion_model: plumb_bob
distortion_coefficients:
  rows: 1
  cols: 5
  data: [0, 0, 0, 0, 0]
rectification_matrix:
  rows: 3
  cols: 3
  data: [1, 0, 0, 0, 1, 0, 0, 0, 1]
projection_matrix:
  rows: 3
  cols: 4
  data: [1090.909090909091, 0, 1023.5, 0, 0, 1090.909090909091, 543.5, 0, 0, 0, 1, 0]
