# One planner cycle.
string MODE_TRACK="track"
string MODE_AVOID="avoid"
string MODE_FALLBACK="fallback"
string MODE_HOLD="hold"

std_msgs/Header header
string mode                        # one of MODE_*
bool feasible                      # some candidate met every hard constraint
bool fallback_active               # the documented safe action was taken
float64 step_time                  # wall time of the cycle [s]
uint32 candidates                  # candidates scored
float64 best_cost                  # cost of the chosen candidate (inf in fallback)
string message                     # warnings (stale inputs, errors)
builtin_interfaces/Time state_stamp      # of the odometry the cycle planned from (0: none)
builtin_interfaces/Time obstacles_stamp  # of the obstacle set it planned around (0: none yet)
builtin_interfaces/Time altitude_stamp   # of the DFAA command it followed (0: none)
