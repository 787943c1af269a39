# The session of loopback_abb.yaml and loopback_ur.yaml with the simulated
# robot driver: what the controller stand-ins must reproduce.
#   vilc run --config configs/experiments/loopback_sim.yaml --out /tmp/loopback_sim
robot: {driver: sim}
camera: {driver: sim, file: ../cameras/photonfocus_binned4.yaml}
scenario: thesis
speed: 0.4
law: norm-optimal
# The thesis mount droops by 0.3 rad (configs/demo/plan.yaml): rad per run.
safety: {max_step: 0.5}
stop: {position_ate: 1.0e-9, rotation_ate: 1.0e-9, max_runs: 5}
