# The thesis scenario through the Universal Robots driver (RTDE + URScript)
# against the UR controller stand-in on loopback, with the simulated camera:
#   vilc sim serve --protocol ur --port 30104 &
#   vilc run --config configs/experiments/loopback_ur.yaml --out /tmp/loopback_ur
# The stand-in serves RTDE on --port, the script port on --port + 1 and the
# dashboard on --port + 2. The thesis scenario passes its waypoints on the
# fly (trajectory profile fly-by), so the moves blend (blend_radius > 0);
# with blend_radius 0 the robot stops at each waypoint and the stand-in runs
# the cell stop-and-go. The same session with the simulated robot:
# loopback_sim.yaml.
robot: {driver: ur, host: 127.0.0.1, port: 30104, script_port: 30105, dashboard_port: 30106,
        blend_radius: 0.01}
camera: {driver: sim, file: ../cameras/photonfocus_binned4.yaml}
scenario: thesis
speed: 0.4
law: norm-optimal
# The thesis mount droops by 0.3 rad (configs/demo/plan.yaml): rad per run.
safety: {max_step: 0.5}
stop: {position_ate: 1.0e-9, rotation_ate: 1.0e-9, max_runs: 5}
