# What the planner asks of the vehicle for the next control period, in the map frame (ENU).
std_msgs/Header header             # stamp: the time the setpoint is for
geometry_msgs/Point position       # [m]
geometry_msgs/Vector3 velocity     # feed-forward [m/s]
float64 yaw                        # [rad] from +x (east), counter-clockwise
float64 yaw_rate                   # [rad/s]
