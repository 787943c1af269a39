robot: robot.urdf
flange_from_camera:
  translation: [0.0, -0.06, 0.05]
  quaternion_xyzw: [0.0, 0.0, -0.7071067811865476, 0.7071067811865476]
  rotation_vector: [0.0, 0.0, -1.5707963267948966]
