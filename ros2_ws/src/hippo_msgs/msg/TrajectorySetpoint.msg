# A point of the reference trajectory, world frame NED (x north, y east, z down), SI units.
std_msgs/Header header                 # stamp: the (sim) time the setpoint is for; frame_id: world frame
geometry_msgs/Point position           # X_ref [m]
geometry_msgs/Vector3 velocity         # dX_ref/dt [m/s] (analytic)
geometry_msgs/Vector3 acceleration     # d2X_ref/dt2 [m/s^2] (analytic)
