# The thesis experiment (4.1.5, 4.2.2): the IRB 120 with the Photonfocus camera
# on the 23-waypoint triangle, a rigid camera mount for the reference run and the
# "exaggerated" flexible mount (thesis Fig. 4.2 b) for every later run.
# docs/sim.md gives the figure each parameter was tuned to.
name: thesis
description: >-
  IRB 120, rigid reference mount, flexible mount in later runs (initial ATE about
  0.25 m / 0.3 rad, logarithmic creep to about 0.07 m / 0.1 rad over 200 runs)
scene: ../scenes/thesis_cell.yaml
camera: ../cameras/photonfocus.yaml
rig: ../rigs/irb120_photonfocus.yaml
seed: 1
trajectory:
  speed: 0.4          # the thesis' fastest trial (drift experiment: 200 runs at 40 %)
  profile: fly-by
sensor:
  noise_sigma: 2.0    # grey levels (8 bit)
  gain_sigma: 0.03    # exposure/illumination change between runs, relative
  exposure_time: 0.002  # s
  blur_samples: 0     # automatic: 0.5 px of image motion per sub-frame
# Run 0: the arm as it is (uncalibrated, elastic joints) with the camera in
# its rigid housing.
reference:
  dh:
    joint_offset: [0.0004, -0.0006, 0.0003, 0.0008, -0.0005, 0.0007]  # rad
    a: [0.0, 0.0002, -0.0001, 0.0, 0.0, 0.0]                          # m
    d: [0.0003, 0.0, 0.0, -0.0002, 0.0, 0.0001]                       # m
  joint_elasticity:
    stiffness: [1.0e5, 6.0e4, 6.0e4, 1.0e4, 1.0e4, 5.0e3]  # N m / rad
    link_masses: [6.0, 6.0, 4.0, 2.0, 1.0, 0.5]            # kg
  mount:
    camera_mass: 0.5          # kg (thesis Table 4.7: 0.59 N at 1.2 m/s^2)
    lever: 0.05               # m
    linear_stiffness: 2.0e5   # N/m
    rotational_stiffness: 2.0e3  # N m / rad
    dynamic: true
  trigger:
    latency: 0.002    # s
    jitter: 0.0005    # s
  encoder_noise: 2.0e-5  # rad
# Runs 1, 2, ...: the same arm, the housing removed.
runs:
  dh:
    joint_offset: [0.0004, -0.0006, 0.0003, 0.0008, -0.0005, 0.0007]
    a: [0.0, 0.0002, -0.0001, 0.0, 0.0, 0.0]
    d: [0.0003, 0.0, 0.0, -0.0002, 0.0, 0.0001]
  joint_elasticity:
    stiffness: [1.0e5, 6.0e4, 6.0e4, 1.0e4, 1.0e4, 5.0e3]
    link_masses: [6.0, 6.0, 4.0, 2.0, 1.0, 0.5]
  mount:
    offset:                   # the flexible connection's rest position:
      translation: [0.005, 0.0, -0.060]   # 60 mm closer to the flange, 5 mm lower
      rotation_vector: [0.0, 0.16, 0.0]   # drooping 0.16 rad (camera tilts down)
    camera_mass: 0.5
    lever: 0.05
    linear_stiffness: 850.0       # N/m: 5 mm static sag
    rotational_stiffness: 1.4     # N m / rad: 0.15 rad static sag
    creep: 0.26
    creep_time_constant: 10.0     # runs
    dynamic: true
  trigger:
    latency: 0.002
    jitter: 0.0005
  encoder_noise: 2.0e-5
scene_changes:
  - object: parts_box         # someone moved a box on the bench
    translation: [0.0, 0.03, 0.0]
    rotation_vector: [0.0, 0.0, 0.2]
