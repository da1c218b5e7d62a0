"""IFDS + MPC path planner with PID and IFDS-only baselines (no ROS)."""
