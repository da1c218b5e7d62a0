"""Shadows and glint on the water → tracked, predicted super-ellipsoid obstacles (no ROS)."""
