# MAVLink bridge (sim_bridge.runtime.BridgeNodeConfig). All read-only at run time.
# connection_url: udpin:0.0.0.0:14540 for PX4 SITL, udpin:0.0.0.0:14551 for ArduPilot SITL via MAVProxy --out.
# The same file feeds `ros2 launch glintguard_bringup glintguard.launch.py` and the ROS-free cores
# (glintguard_common.params.load_node_params). Unknown or out-of-range parameters are errors.
sim_bridge:
  ros__parameters:
    connection_url: udpin:0.0.0.0:14540
    baud: 57600
    system_id: 1
    component_id: 191
    key_file: ''
    allow_unsigned: false
    loop_hz: 40.0
    map_origin: [0.0, 0.0]  # map position of home; the launch file sets the mission's start
    mission_file: ''  # a geographic mission (glintguard mission import) is placed by the autopilot's GPS origin
    max_mission_distance_m: 1000.0  # refuse a geographic mission whose start is farther from the vehicle
    camera_tilt_rad: 0.0  # base_link -> camera_optical_frame on /tf_static: the shadow segmenter's tilt_rad
    bridge:
      autopilot: auto
      stream_hz: 20.0
      heartbeat_hz: 1.0
      prestream_s: 1.5
      setpoint_timeout_s: 0.5
      hold_mode_timeout_s: 3.0
      link_timeout_s: 3.0
      restore_grace_s: 3.0
      ack_timeout_s: 1.0
      max_backoff_s: 4.0
      ready_timeout_s: 120.0
      allow_arming: false
      takeoff_altitude_m: 100.0
      takeoff_tolerance_m: 2.0
      geofence:
        x_min: -1000000.0
        x_max: 1000000.0
        y_min: -1000000.0
        y_max: 1000000.0
        min_altitude: 0.0
        max_altitude: 120.0
        max_speed: 12.0
        polygon: []
        corridor: []  # x0, y0, x1, y1, radius; a geographic mission's bridge sets its transit corridor
      setpoint_lead_s: 0.1
      target_lead_s: 0.0  # glintguard fly sets the calibrated response delay (ArduPilot 0.11 s, PX4 0.38 s)
      send_acceleration: true
      extra_params: ''  # NAME=VALUE,... set and verified at engagement besides sim_bridge.params.ENGAGE_PARAMS
      params_timeout_s: 20.0
