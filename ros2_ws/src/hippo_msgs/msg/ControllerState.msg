# Diagnostics of one control tick of the hippo controller (topic `controller_state`).
std_msgs/Header header     # stamp: the (sim) time of the tick
string law                 # pd | passive | concave_passive | concave_pd
# Storage functions V1..V4 of the passive design (paper §IV-B, spec §8/§9); NaN for the PD laws.
float64[4] storage
# Gains in use this tick. Passive / C-Passive: [Q1, Q2, Q3_roll, Q3_pitch, Q3_yaw, Q4_p, Q4_q, Q4_r];
# PD / C-PD: [k_pos, k_vel, K_p_roll, K_p_pitch, K_p_yaw, K_d_p, K_d_q, K_d_r].
float64[8] gains
# Outputs. Passive / C-Passive: [y1, y2, y3_roll, y3_pitch, y3_yaw, y4_p, y4_q, y4_r] (y_i hat);
# PD / C-PD: [|e|, v_des - u, e_R (3), omega - omega_des (3)].
float64[8] outputs
float64[4] wrench          # requested [f (N), tau_roll, tau_pitch, tau_yaw (N m)]
float64[4] requested       # motor torque commands L^-1 wrench, before saturation (motor order of MotorCommands)
float64[4] saturated       # the same after per-motor clipping to the limit
bool saturating            # any |requested[i]| > limit
bool valid_input           # false: odometry or setpoint missing / non-finite, zero torque commanded
float64 compute_time       # wall time of the law evaluation this tick [s]
