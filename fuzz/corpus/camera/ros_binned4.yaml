# The thesis camera (photonfocus.yaml) with 4x4 binning: 512 x 272 px, the
# focal length in pixels divided by 4, and the principal point moved with the
# pixel-centre convention: x_binned = (x - 1.5) / 4, so cx = (1023.5 - 1.5) / 4
# = 255.5 = (512 - 1) / 2. The default `vilc demo` uses it to run in minutes.
image_width: 512
image_height: 272
camera_name: photonfocus_dr1_binned4
camera_matrix:
  rows: 3
  cols: 3
  data: [272.72727272727275, 0, 255.5, 0, 272.72727272727275, 135.5, 0, 0, 1]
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
  data: [272.72727272727275, 0, 255.5, 0, 0, 272.72727272727275, 135.5, 0, 0, 0, 1, 0]
