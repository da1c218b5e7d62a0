# The glintguard node suite wired to the project's MAVLink vehicle simulator (default), or to a
# PX4 / ArduPilot SITL or real flight controller through CONNECTION_URL (docs/containers.md).
#   make image && docker compose -f docker/compose.yaml up          (the offline image, docker/Dockerfile.debian12)
#   docker compose -f docker/compose.yaml up --build                 (or the ros:jazzy one, docker/Dockerfile)
#   AUTOPILOT_SIM=px4 docker compose -f docker/compose.yaml up       (PX4-flavoured simulator)
# Every service is on the host network: DDS (Cyclone on loopback) reaches the host's ROS 2 tools, and
# the vehicle is at 127.0.0.1. The suite runs in one process (ONE_PROCESS=false: a process per node),
# with the simulated shadow camera (SIM_CAMERA=false: blind). It is refused at night at the predictor's
# place (the paper's site, 30.5° N 114.3° E): SUN_UTC=2024-07-15T04:00:00 tests by daylight.
services:
  vehicle:
    build: {context: .., dockerfile: docker/Dockerfile}
    image: glintguard:jazzy
    network_mode: host
    command: glintguard vehicle-sim --listen udpin:127.0.0.1:14540 --autopilot ${AUTOPILOT_SIM:-ardupilot} --boot-s 5

  suite:
    image: glintguard:jazzy
    network_mode: host
    depends_on: [vehicle]
    volumes: ["glintguard-data:/data"]
    environment:
      - ROS_DOMAIN_ID=${ROS_DOMAIN_ID:-0}
    command: >
      bash -c "glintguard scenario --scenario ${SCENARIO:-dense} --seed ${SEED:-3} --out /data/mission.json &&
               ros2 launch glintguard_bringup glintguard.launch.py mission_file:=/data/mission.json
               connection_url:=${CONNECTION_URL:-udpout:127.0.0.1:14540} autopilot:=${AUTOPILOT:-auto}
               allow_arming:=${ALLOW_ARMING:-true} namespace:=${NAMESPACE:-uav1}
               sim_camera:=${SIM_CAMERA:-true} sun_utc:=${SUN_UTC:-} one_process:=${ONE_PROCESS:-true}"

  record:
    image: glintguard:jazzy
    network_mode: host
    profiles: ["record"]
    volumes: ["glintguard-data:/data"]
    environment:
      - ROS_DOMAIN_ID=${ROS_DOMAIN_ID:-0}
    command: ros2 bag record -s mcap -o /data/flight --all

volumes:
  glintguard-data:
