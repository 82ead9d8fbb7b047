# Four motor torque commands of the HippoCampus AUV.
#
# Index order: motors 1..4 in the column order of the allocation matrix L (docs: model-spec §4),
#   [f, tau_roll, tau_pitch, tau_yaw] = L * torque,
#   L = [ 1 1 1 1; -C_d C_d -C_d C_d; -h_a -h_a h_a h_a; h_a -h_a -h_a h_a ],
#   h_a = 0.0481 m, C_d = 0.0024.
# Units: the model's motor "torque" units, scaled so that the total thrust f = sum(torque) in N.
# Limit: |torque[i]| <= 3 per motor (paper); values beyond it are clipped by the actuator model.
std_msgs/Header header   # stamp: (sim) time the command was computed for
float64[4] torque
