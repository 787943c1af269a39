# The thesis camera (photonfocus.yaml) with 2x2 binning: 1024 x 544 px, the
# focal length in pixels halved, and the principal point moved with the
# pixel-centre convention: x_binned = (x - 0.5) / 2, so cx = (1023.5 - 0.5) / 2
# = 511.5 = (1024 - 1) / 2. The default `vilc demo` uses it to run in minutes.
image_width: 1024
image_height: 544
camera_name: photonfocus_dr1_binned2
camera_matrix:
  rows: 3
  cols: 3
  data: [545.4545454545455, 0, 511.5, 0, 545.4545454545455, 271.5, 0, 0, 1]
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
  data: [545.4545454545455, 0, 511.5, 0, 0, 545.4545454545455, 271.5, 0, 0, 0, 1, 0]
