"""Domain types and maths shared by every glintguard package (no ROS)."""

__version__ = "0.1.0"
