# Four motor torques of the HippoCampus AUV: the controller's requested commands (topic
# `motor_commands`, before saturation) or the simulator's applied torques (topic `motor_torques`,
# after per-motor saturation).
#
# Index order: motors 1..4 = the columns of the allocation matrix L (docs: model-spec §4),
#   [f, tau_roll, tau_pitch, tau_yaw] = L * torque,
#   L = [ 1 1 1 1; -C_d C_d -C_d C_d; -h_a -h_a h_a h_a; h_a -h_a -h_a h_a ],
#   h_a = 0.0481 m, C_d = 0.0024.
# Units: the model's motor "torque" units, scaled so that the total thrust f = sum(torque) in N.
# Limit: |torque[i]| <= 3 per motor (paper); the simulator clips larger values.
# The array must hold exactly 4 finite values; the simulator rejects (counts, warns about, never
# applies) anything else.
std_msgs/Header header   # stamp: the (sim) time of the control tick the command was computed for
float64[] torque
