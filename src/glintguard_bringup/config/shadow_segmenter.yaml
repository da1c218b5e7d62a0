# Shadow segmenter (shadow_predictor.segmenter.SegmenterNodeConfig): camera frames → observed masks.
# All read-only at run time. grid_cell_m must be the shadow predictor's; segmentation.tilt_rad is the
# camera's mount; segmentation.flat_field_* is the lens's calibrated vignetting (the camera's metadata,
# e.g. a MicaSense image's VignettingPolynomial / VignettingCenter; empty: cos⁴). The same file feeds `ros2 launch glintguard_bringup glintguard.launch.py` and the
# ROS-free cores (glintguard_common.params.load_node_params). Unknown or out-of-range parameters are errors.
shadow_segmenter:
  ros__parameters:
    mission_file: ''
    grid_cell_m: 2.0
    latitude: 30.5
    longitude: 114.3
    site_altitude_m: 20.0
    time_offset_s: 0.0
    pose_timeout_s: 0.3
    sun_refresh_s: 10.0
    segmentation: {min_contrast: 0.4, min_separation: 3.0, min_shadow_fraction: 0.002, saturation_dn: 4095.0,
      dark_dn: 0.0, glint_threshold: 0.001, wind_speed_mps: 3.0, wind_toward_deg: 0.0, tilt_rad: 0.0,
      min_cell_pixels: 3, lit_level_gain: 0.3, coregister: true, sparkle_log: 1.0,
      flat_field_polynomial: [], flat_field_centre_px: [],
      exposure_overlap_cells: 50}
