robot: robot.urdf
base_link: base_link
tip_link: tool0
hand_eye: hand_eye.yaml
camera: camera.yaml
