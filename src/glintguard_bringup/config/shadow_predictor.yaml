# Shadow predictor (shadow_predictor.core.PredictorNodeConfig).
# All read-only at run time. predictor.tracker.dt must be 1 / rate_hz.
# The same file feeds `ros2 launch glintguard_bringup glintguard.launch.py` and the ROS-free cores
# (glintguard_common.params.load_node_params). Unknown or out-of-range parameters are errors.
shadow_predictor:
  ros__parameters:
    mission_file: ''
    dsm_file: ''
    latitude: 30.5
    longitude: 114.3
    site_altitude_m: 20.0
    grid_cell_m: 2.0
    rate_hz: 5.0
    time_offset_s: 0.0
    predictor:
      extraction: {min_area_m2: 0.0, coverage: 0.98, max_area_ratio: 1.5, max_depth: 3, boxy: false, boxy_gain: 1.1,
        z_center_m: 80.0, z_semi_axis_m: 55.0}
      tracker: {dt: 0.2, position_noise_m: 0.5, axis_noise_m: 0.5, accel_noise: 0.2, growth_noise: 0.05,
        confirm_hits: 3, max_misses: 5, overlap: true, n_sigma: 2.0}
      horizon_s: 2.0
      recast_deg: 0.05
      observation_memory_s: 2.0
      drift: {enabled: true, baseline_s: 2.0, max_speed_mps: 12.0, min_cells: 150, min_minority: 0.05,
        min_correlation: 0.6, window: 15, min_measurements: 3, timeout_s: 10.0, min_sigma_mps: 0.3}
