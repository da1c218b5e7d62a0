"""rosbag2 (MCAP) files without ROS: message construction, record and replay."""
