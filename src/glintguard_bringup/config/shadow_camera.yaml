# Simulated shadow camera (glintguard_sim.shadow_camera.ShadowCameraConfig), started by the launch file
# with sim_camera:=true. All read-only at run time. grid_cell_m must be the shadow predictor's.
# The same file feeds `ros2 launch glintguard_bringup glintguard.launch.py` and the ROS-free core
# (glintguard_common.params.load_node_params). Unknown or out-of-range parameters are errors.
shadow_camera:
  ros__parameters:
    mission_file: ''
    camera: paper
    tilt_rad: 0.0
    rate_hz: 5.0
    grid_cell_m: 2.0
    flip_probability: 0.0
    drop_probability: 0.0
    seed: 0
    pose_timeout_s: 0.5
    clock_start: commanding
