# DFAA's command (paper eq. 3-10, 3-23): the altitude the planner's vertical guidance term steers to.
std_msgs/Header header
float64 target_altitude            # H [m], within the flight envelope
bool active                        # W_eff < threshold: holding a lower target
float64 effective_width            # W_eff ahead [m]; NaN when undefined (off the river)
float64 gsd                        # expected ground sampling distance at H [m/px]
float64 k_h                        # gain of delta_u_z = -k_h h (h^2 - H^2) [1/(m^2 s)]
float64 max_rate                   # |delta_u_z| limit [m/s]
