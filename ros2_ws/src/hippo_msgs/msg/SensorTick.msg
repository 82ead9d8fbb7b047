# The sensor samples of one simulation tick (topic `sensor_tick`, published after them; issue 19,
# docs/sensing.md §5): how many of each the tick delivered, so an estimator in lockstep processes
# exactly the samples of that tick whatever order the topics arrive in. A vehicle has no such topic:
# there the estimator runs on each IMU sample and takes the fixes as they come.
std_msgs/Header header   # stamp: the tick
uint8 imu                # sensor_msgs/Imu on `imu`: the tick's own (0 or 1) and those since the last tick
uint8 pressure           # sensor_msgs/FluidPressure on `pressure` (0 or 1)
uint8 fixes              # geometry_msgs/PoseWithCovarianceStamped on `vision_pose`, each stamped when taken
