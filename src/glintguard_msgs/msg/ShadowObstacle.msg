# One shadow or glint region as a super-ellipsoid obstacle (paper eq. 3-3/3-4), in the map frame (ENU).
# Gamma(P) = |x'/(la a)|^(2p) + |y'/(lb b)|^(2q) + |z'/(lc c)|^(2r), (x', y', z') = P in the body frame.

uint8 KIND_SHADOW=0
uint8 KIND_TERRAIN_SHADOW=1
uint8 KIND_CLOUD_SHADOW=2
uint8 KIND_OBSERVED_SHADOW=3
uint8 KIND_GLINT=4

uint32 id                          # stable track id
uint8 kind                         # one of KIND_*
geometry_msgs/Pose pose            # centre and orientation (a yaw about +z) at header.stamp
geometry_msgs/Vector3 semi_axes    # a, b, c [m], unexpanded
geometry_msgs/Vector3 exponents    # p, q, r (>= 0.5)
geometry_msgs/Vector3 expansion    # lambda per axis (>= 1 inflates)
geometry_msgs/Vector3 velocity     # drift of the centre [m/s]
geometry_msgs/Vector3 growth       # rate of the semi-axes [m/s]
float64[9] covariance              # centre position covariance, 3x3 row-major [m^2]; NaN if unknown
