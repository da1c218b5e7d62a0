# The shadow predictor's output: every obstacle described at header.stamp (frame_id: map).
std_msgs/Header header
float64 horizon_s                  # prediction horizon the extents are inflated for [s]
ShadowObstacle[] obstacles
