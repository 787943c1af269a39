# A milder cell: the same IRB 120 kinematics with the compliance of a
# collaborative arm (soft joints) and a well-built but not perfectly stiff
# camera bracket. Later runs differ from the reference by a few millimetres
# and milliradians: thermal drift of the joint offsets, a slightly softer
# bracket after re-mounting, and its slow settling.
name: cobot
description: >-
  cobot-like compliance on the IRB 120 kinematics: a few mm / a few mrad between the
  reference and later runs
scene: ../scenes/thesis_cell.yaml
camera: ../cameras/photonfocus.yaml
rig: ../rigs/irb120_photonfocus.yaml
seed: 2
trajectory:
  speed: 0.4
  profile: fly-by
sensor:
  noise_sigma: 2.0
  gain_sigma: 0.02
  exposure_time: 0.002
  blur_samples: 0
reference:
  dh:
    joint_offset: [0.0004, -0.0006, 0.0003, 0.0008, -0.0005, 0.0007]
    a: [0.0, 0.0002, -0.0001, 0.0, 0.0, 0.0]
    d: [0.0003, 0.0, 0.0, -0.0002, 0.0, 0.0001]
  joint_elasticity:               # harmonic drives with torque sensors: soft
    stiffness: [2.0e4, 1.2e4, 1.2e4, 3.0e3, 3.0e3, 1.5e3]  # N m / rad
    link_masses: [6.0, 6.0, 4.0, 2.0, 1.0, 0.5]            # kg
  mount:
    camera_mass: 0.3
    lever: 0.05
    linear_stiffness: 5.0e4
    rotational_stiffness: 60.0
    dynamic: true
  trigger:
    latency: 0.002
    jitter: 0.0005
  encoder_noise: 2.0e-5
runs:
  dh:                             # warm joints: offsets moved by about 1 mrad
    joint_offset: [0.0012, -0.0016, 0.0011, 0.0016, -0.0012, 0.0015]
    a: [0.0, 0.0002, -0.0001, 0.0, 0.0, 0.0]
    d: [0.0003, 0.0, 0.0, -0.0002, 0.0, 0.0001]
  joint_elasticity:
    stiffness: [2.0e4, 1.2e4, 1.2e4, 3.0e3, 3.0e3, 1.5e3]
    link_masses: [6.0, 6.0, 4.0, 2.0, 1.0, 0.5]
  mount:
    offset:                       # re-mounted bracket
      translation: [0.001, -0.0005, 0.0]
      rotation_vector: [0.0, 0.002, 0.001]
    camera_mass: 0.3
    lever: 0.05
    linear_stiffness: 3.0e4
    rotational_stiffness: 40.0
    creep: 0.1
    creep_time_constant: 10.0
    dynamic: true
  trigger:
    latency: 0.002
    jitter: 0.0005
  encoder_noise: 2.0e-5
