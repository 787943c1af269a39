robot: {driver: sim}
camera: {driver: sim, file: /work/h30c/configs/cameras/photonfocus_binned4.yaml}
scenario: thesis
speed: 0.4
law: norm-optimal
safety: {max_step: 0.5}
map: {method: strong, max_features: 300, double_image: false}
stop: {position_ate: 1.0e-9, rotation_ate: 1.0e-9, max_runs: 2}
