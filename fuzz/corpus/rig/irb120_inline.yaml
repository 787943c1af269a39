# ABB IRB 120 with the Photonfocus DR1-D2048x1088 camera on the flange
# (the cell of the thesis experiment). The hand-eye transform below is the
# nominal mount drawing; replace it by `vilc calibrate hand-eye` output
# (hand_eye: FILE) on a real cell.
robot: irb120
flange_from_camera:
  # Camera 60 mm off the flange axis and 50 mm out, looking along the flange
  # z axis, turned -90 deg about it so that image rows run along the flange y
  # axis: with the flange x axis pointing down (tool0 at q = 0), the image
  # is upright (camera y = flange x = down).
  translation: [0.0, -0.06, 0.05]
  rotation_vector: [0.0, 0.0, -1.5707963267948966]
