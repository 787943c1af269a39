# The thesis scenario through vilc's ROS node and drivers, with the simulated
# cell playing the robot and the camera on the standard topics:
#   rosmaster --core -p 11311 &
#   vilc sim serve --protocol ros --config configs/experiments/loopback_ros.yaml &
#   vilc ros --config configs/experiments/loopback_ros.yaml --session /tmp/loopback_ros
# (ROS_MASTER_URI=http://127.0.0.1:11311/ for all three). The cell's model is
# the nominal one of the scenario: its camera file, rig and path
# (thesis_path.csv: `vilc sim path --out thesis_path.csv`). The robot stops at
# every waypoint (stop and shoot); the same session with the simulated
# drivers: loopback_sim.yaml (which passes the waypoints on the fly).
robot: {driver: ros, trajectory_topic: /arm_controller/command, joint_states_topic: /joint_states,
        dwell_s: 0.3, min_move_s: 0.2}
camera: {driver: ros, file: ../cameras/photonfocus_binned4.yaml, image_topic: /camera/image_raw,
         camera_info_topic: /camera/camera_info, true_pose_topic: /vilc/true_camera_pose}
rig: ../rigs/irb120_photonfocus.yaml
trajectory: thesis_path.csv
# What `vilc sim serve --config` plays behind the topics (ignored by the node).
scenario: thesis
speed: 0.4
law: norm-optimal
safety: {max_step: 0.5}
stop: {position_ate: 1.0e-9, rotation_ate: 1.0e-9, max_runs: 5}
