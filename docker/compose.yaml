# The glintguard node suite wired to the project's MAVLink vehicle simulator (default), or to a
# PX4 / ArduPilot SITL or real flight controller through CONNECTION_URL (README: "ROS 2").
#   docker compose -f docker/compose.yaml up --build
#   AUTOPILOT_SIM=ardupilot docker compose -f docker/compose.yaml up       (ArduPilot-flavoured simulator)
# The suite flies with the simulated shadow camera (SIM_CAMERA=false: blind). It is refused at night at the
# predictor's place (the paper's site, 30.5° N 114.3° E): SUN_UTC=2024-07-15T04:00:00 tests by daylight.
# A SITL on the host: run the image with host networking instead (README), e.g.
#   docker run --rm -it --network host glintguard:jazzy ros2 launch glintguard_bringup glintguard.launch.py \
#       mission_file:=/data/mission.json connection_url:=udpin:0.0.0.0:14540 autopilot:=px4 allow_arming:=true
services:
  vehicle:
    build: {context: .., dockerfile: docker/Dockerfile}
    image: glintguard:jazzy
    command: glintguard vehicle-sim --listen udpin:0.0.0.0:14540 --autopilot ${AUTOPILOT_SIM:-px4} --boot-s 5

  suite:
    image: glintguard:jazzy
    depends_on: [vehicle]
    volumes: ["glintguard-data:/data"]
    environment:
      - ROS_DOMAIN_ID=${ROS_DOMAIN_ID:-0}
    command: >
      bash -c "glintguard scenario --scenario ${SCENARIO:-dense} --seed ${SEED:-3} --out /data/mission.json &&
               ros2 launch glintguard_bringup glintguard.launch.py mission_file:=/data/mission.json
               connection_url:=${CONNECTION_URL:-udpout:vehicle:14540} autopilot:=${AUTOPILOT:-auto}
               allow_arming:=${ALLOW_ARMING:-true} namespace:=${NAMESPACE:-uav1}
               sim_camera:=${SIM_CAMERA:-true} sun_utc:=${SUN_UTC:-}"

  record:
    image: glintguard:jazzy
    profiles: ["record"]
    volumes: ["glintguard-data:/data"]
    command: ros2 bag record -s mcap -o /data/flight --all

volumes:
  glintguard-data:
