<?xml version="1.0"?>
<opencv_storage>
<camera_name>photonfocus_dr1_binned4</camera_name>
<image_Width>512</image_Width>
<image_Height>272</image_Height>
<cameraMatrix type_id="opencv-matrix">
  <rows>3</rows>
  <cols>3</cols>
  <dt>d</dt>
  <data>
    272.72727272727275 0. 255.5 0. 272.72727272727275 135.5 0. 0. 1.</data></cameraMatrix>
<distCoeffs type_id="opencv-matrix">
  <rows>1</rows>
  <cols>5</cols>
  <dt>d</dt>
  <data>
    -0.1 0.01 0. 0. 0.</data></distCoeffs>
</opencv_storage>
