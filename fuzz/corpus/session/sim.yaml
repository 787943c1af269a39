# vilc session (docs/session.md)
session: {id: bf9feac274eb7efbab34af98fea5ab31}
driver: sim
scenario: thesis
camera: inputs/camera.yaml
copied_from:
  camera: /cell/configs/cameras/photonfocus_binned4.yaml
speed: 0.40000000000000002
static_mount: false
creep: true
learning: true
law: norm-optimal
error_model: flange
gains: {kp: 0.20000000000000001, kd: 0.002, alpha: 0.75}
norm_optimal: {change_weight: 0.25, correction_weight: 0}
predictive: {rate_noise_std: 0.00020000000000000001, measurement_std: 0.00050000000000000001, initial_rate_std: 0.0050000000000000001, covariance_scale: 1}
safety: {max_step: 0.5, limit_margin: 0.01}
stop: {position_ate: 1.0000000000000001e-09, rotation_ate: 1.0000000000000001e-09, max_runs: 2}
map: {method: strong, max_features: 300, double_image: false}
odometry: {residuals: ml, pixel_sigma: 1}
