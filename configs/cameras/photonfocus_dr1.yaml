# Photonfocus DR1-D2048x1088-192-G2 with a 6 mm lens: the camera of the
# thesis experiment (thesis Table 3.2), as a spec for `vilc camera limits`.
# SI units throughout. See docs/camera_limits.md for the output and how it
# compares with the thesis table.
name: photonfocus_dr1_d2048x1088
resolution: [2048, 1088]          # px
pixel_size: 5.5e-6                # m, square pixels
sensor_size: [11.26e-3, 5.98e-3]  # m, active optical area
focal_length: 6.0e-3              # m
interface: GigE
bandwidth: 1.0e9                  # bit/s, Gigabit Ethernet (thesis Table 3.1)
bits_per_pixel: 8                 # grey images (thesis 3.1.2, "Frame Rate")
exposure: 5.0e-3                  # s (thesis Figure 3.3)
# Not given in the thesis; chosen here. 90 % of the field of view shared by
# consecutive frames keeps enough common features for depth from the
# reference run. The scene (a table-top cell around an IRB 120) lies about
# half a metre in front of the camera.
overlap: 0.9                      # fraction
working_distance: 0.5             # m
