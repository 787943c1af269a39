# vilc session (docs/session.md)
session: {id: 5e1f0c2a9d3b4c7e8f6a1b2c3d4e5f60}
robot: {driver: files}
camera: {driver: files, file: inputs/camera.yaml}
rig: inputs/rig.yaml
trajectory: inputs/trajectory.csv
copied_from: {camera: /cell/my_camera.yaml, rig: /cell/my_rig.yaml, trajectory: /cell/task.csv}
payload_mass: 0.5
learning: true
law: predictive
error_model: thesis
gains: {kp: 0.2, kd: 0.002, alpha: 0.75}
predictive: {rate_noise_std: 2.0e-4, measurement_std: 5.0e-4, initial_rate_std: 0.005, covariance_scale: 1.0}
drift_prediction: {gain: 0.5, run_smoothing: 0.5, waypoint_sigma: 2.0}
q_filter: {sigma: 1.0, radius: 0}
safety: {max_step: 0.05, limit_margin: 0.01}
stop: {position_ate: 0.003, rotation_ate: 0.004, max_runs: 100}
map: {method: thesis, max_features: 2000, double_image: true}
odometry: {residuals: demo, pixel_sigma: 0.5}
