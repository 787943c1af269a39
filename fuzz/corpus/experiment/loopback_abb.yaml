# The thesis scenario through the ABB driver (Robot Web Services + a RAPID
# module per run) against the RWS stand-in on loopback, with the simulated
# camera:
#   vilc sim serve --protocol abb --port 18080 &
#   vilc run --config configs/experiments/loopback_abb.yaml --out /tmp/loopback_abb
# The stand-in accepts RobotWare's default user ("Default User", robotics)
# with digest authentication, as an IRC5 does. The same session with the
# simulated robot: loopback_sim.yaml. The thesis scenario passes its
# waypoints on the fly (trajectory profile fly-by), so the program moves
# through fly-by zones (z10); `zone: fine` stops at each waypoint, and the
# stand-in then runs the cell stop-and-go.
robot: {driver: abb, host: 127.0.0.1, port: 18080, zone: z10}
camera: {driver: sim, file: ../cameras/photonfocus_binned4.yaml}
scenario: thesis
speed: 0.4
law: norm-optimal
# The thesis mount droops by 0.3 rad (configs/demo/plan.yaml): rad per run.
safety: {max_step: 0.5}
stop: {position_ate: 1.0e-9, rotation_ate: 1.0e-9, max_runs: 5}
