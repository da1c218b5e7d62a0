# DFAA altitude guidance (dfaa_altitude.core.DfaaNodeConfig).
# Read-only at run time except core.guidance.threshold_m/hysteresis_m/release_delay_s/fill and core.width.*.
# The same file feeds `ros2 launch glintguard_bringup glintguard.launch.py` and the ROS-free cores
# (glintguard_common.params.load_node_params). Unknown or out-of-range parameters are errors.
dfaa_altitude:
  ros__parameters:
    mission_file: ''
    camera: paper
    rate_hz: 10.0
    core:
      guidance: {threshold_m: 30.0, hysteresis_m: 6.0, release_delay_s: 2.0, fill: 1.0, survey_altitude_m: 100.0,
        min_altitude_m: 40.0, max_altitude_m: 120.0, k_h: 0.0002, max_rate_mps: 3.0}
      width: {lookahead_m: 200.0, station_spacing_m: 10.0, sample_spacing_m: 2.0, cruise_speed: 10.0,
        compiled: true}
      obstacle_timeout_s: 1.0
      state_timeout_s: 0.5
