# IFDS+MPC planner (ifds_planner.core.PlannerNodeConfig). Table 1 defaults.
# Read-only at run time (flight-critical): everything except mpc.* (validated when changed).
# The same file feeds `ros2 launch glintguard_bringup glintguard.launch.py` and the ROS-free cores
# (glintguard_common.params.load_node_params). Unknown or out-of-range parameters are errors.
ifds_planner:
  ros__parameters:
    mission_file: ''
    survey_altitude: 100.0
    rate_hz: 10.0
    envelope: {cruise_speed: 10.0, max_speed: 12.0, max_turn_rate: 0.5, min_flight_path_angle: -0.35,
      max_flight_path_angle: 0.35, min_altitude: 40.0, max_altitude: 120.0, max_acceleration: 4.0, dt: 0.1}
    mpc:
      horizon: 20
      gamma_safe: 1.2
      exit_speed_m_s: 1.0
      rho: 1.5
      sigma: 1.0
      rho_scales: [0.5, 1.0, 2.0]
      sigma_values: [1.0, 2.0]
      speed_scales: [1.0, 0.6]
      enumerated_sides: 2
      max_obstacles: 8
      influence_range_m: 60.0
      w_tracking: 0.2
      w_obstacle: 0.2
      w_smooth: 0.6
      mu_heading: 1.0
      mu_path_angle: 1.0
      squared_smoothness: true
      w_terminal: 1.0
      w_progress: 1.0
      w_lateral: 0.5
      w_lookahead: 2.0
      w_switch: 2.0
      lookahead_m: [10.0, 20.0, 30.0]
      fallback_speed_scale: 0.5
      escape: true
      viability_horizon_s: 15.0  # a plan must leave a way to stay out of the shadows this long (0: off)
      latch_gamma: 4.0
      bank_constraint: true  # the planned path stays over the water, bank_margin_m inside the banks (false: land allowed)
      bank_margin_m: 0.0
      compiled: true
    # centre_filter_gain < 1 filters each obstacle's centre by id: for a detector without a tracker (the
    # shadow predictor's EKF tracks need none); 0.1 keeps raw σ = 3 m detections smooth (docs/results.md).
    # The margins are the point mass's: the launch file's vehicle:=ardupilot|px4 overrides safety_margin_m and
    # replan_distance_m with that autopilot's tracking budget (vehicle_model.planner_margins, docs/bridge.md)
    core: {safety_margin_m: 6.0, state_timeout_s: 0.5, obstacle_timeout_s: 1.0, replan_distance_m: 5.0,
           centre_filter_gain: 1.0}
