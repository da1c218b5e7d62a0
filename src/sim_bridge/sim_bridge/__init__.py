"""MAVLink bridge to PX4 and ArduPilot, and a MAVLink vehicle simulator (no ROS)."""
