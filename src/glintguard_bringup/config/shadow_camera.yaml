# Simulated shadow camera (glintguard_sim.perception.shadow_camera.ShadowCameraConfig), started by the launch file
# with sim_camera:=true. All read-only at run time. grid_cell_m must be the shadow predictor's.
# output: mask (a perfect detector's grid) or image (rendered frames, glintguard_sim.perception.render.RenderConfig,
# for the shadow segmenter; the launch file's camera_output:=image sets it). The real-camera effects
# (misregistration_px … auto_exposure) are off; an Image message carries no exposure, so the segmenter
# node cannot divide out auto_exposure's.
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
    output: mask
    render: {downsample: 4, illumination_drop: 0.35, illumination_period_s: 40.0, illumination_gradient: 0.15,
      texture: 0.04, turbidity: 0.2, read_noise_dn: 4.0, misregistration_px: 0.0, blur_px: 0.0, sparkle: 0.0,
      vignetting_polynomial: [], vignetting_centre_px: [], auto_exposure: false, seed: 0}
