# Gains of the control laws: the four of the authors' simulation (model-spec §8–§11; paper §V) and the
# HippoCampus stack's own cascade (docs/hippocampus.md).
# A number is a constant gain; a mapping {k_min, k_max, beta, eta} is the slider concave factor
# f_c(ρ) = (β k_min ρ + η k_max)/(β ρ + η) of the storage function named in `storage` (spec §7, §9).
# Vectors are diagonals, in body-axis order (roll/x, pitch/y, yaw/z).
pd:
  source: "model-spec §10 (hard-coded in the authors' PDController; not given in the paper)"
  k_pos: {value: 8, unit: 1/s, meaning: "v_des = k_pos ||e||"}
  k_vel: {value: 8, unit: kg/s, meaning: "f = k_vel (v_des - u)"}
  K_p: {value: [10, 10, 10], unit: N m, meaning: "attitude error e_R gain"}
  K_d: {value: [1, 1, 1], unit: N m s, meaning: "rate error gain"}
  K_omega: {value: [1, 2, 2], unit: 1/s, meaning: "omega_des = K_omega (Theta_des - Theta)"}
passive:
  source: "paper §V and simulation_para.m (model-spec §8)"
  Q1: {value: 8, unit: 1/s, meaning: "nu* = -Q1 y1"}
  Q2: {value: 10, unit: "kg^2/s", meaning: "dV2/dt = -Q2 y2^2"}
  Q3: {value: [0.01, 5, 8], unit: 1/s}
  Q4: {value: [0.001, 0.1, 0.1], unit: "kg^2 m^4/s", meaning: "rate loop dy4/dt = -M2^-2 Q4 y4: 56.4, 244.6, 244.6 1/s"}
concave_passive:
  source: "paper §IV-D/§V and simulation_para.m (model-spec §9; the paper's Q3 second entry lacks k_min = 5)"
  Q1: {storage: V1, k_min: 8, k_max: 50, beta: 1, eta: 0.01}
  Q2: {storage: V2, k_min: 10, k_max: 80, beta: 1, eta: 0.02}
  Q3:
    - {storage: V3, k_min: 0.01, k_max: 1, beta: 1, eta: 1}
    - {storage: V3, k_min: 5, k_max: 20, beta: 1, eta: 0.01}
    - {storage: V3, k_min: 8, k_max: 30, beta: 1, eta: 0.02}
  Q4:
    - {storage: V4, k_min: 0.001, k_max: 0.01, beta: 1, eta: 1}
    - {storage: V4, k_min: 0.1, k_max: 10, beta: 0.01, eta: 0.02}
    - {storage: V4, k_min: 0.1, k_max: 10, beta: 0.01, eta: 0.02}
concave_pd:
  source: "model-spec §11 (in the authors' model, not in the paper)"
  k_pos: {storage: "||e||^2", k_min: 8, k_max: 20, beta: 1, eta: 0.01}
  k_vel: {storage: "2 v_des", k_min: 8, k_max: 20, beta: 1, eta: 0.01}
  K_p:
    - {storage: "2 e_R1", k_min: 10, k_max: 10, beta: 1, eta: 0.01}
    - {storage: "2 e_R2", k_min: 10, k_max: 10, beta: 1, eta: 0.01}
    - {storage: "2 e_R3", k_min: 10, k_max: 20, beta: 1, eta: 0.01}
  K_d:
    - {storage: "2 e_w1", k_min: 1, k_max: 1, beta: 1, eta: 0.01}
    - {storage: "2 e_w2", k_min: 1, k_max: 1, beta: 1, eta: 0.01}
    - {storage: "2 e_w3", k_min: 1, k_max: 1, beta: 1, eta: 0.01}
  K_omega: {value: [0, 0, 0], unit: 1/s, meaning: "omega_des = 0 in the authors' concave PD"}
hippocampus:
  source: "HippoCampusRobotics/hippo_control @ d80d7ae (GPL; facts only), docs/hippocampus.md"
  position_gain: {value: 1.0, unit: N/m, meaning: "F_d = k_p (X_ref - X) + ...",
                  source: "include/hippo_control/trajectory_tracking/tracking_controller.hpp:26 (position_gain{1.0})"}
  velocity_gain: {value: 1.0, unit: N s/m, meaning: "F_d = ... + k_v (dX_ref - dX) + ...",
                  source: "include/hippo_control/trajectory_tracking/tracking_controller.hpp:27 (velocity_gain{1.0})"}
  feed_forward: {value: 0.0, unit: "1", meaning: "F_ff = k_ff (M_u ddX_ref + |X_u|u|| |dX_ref| dX_ref); 0: none",
                 source: "src/trajectory_tracking/tracking_controller.cpp:87 (the node passes Eigen::Vector3d::Zero())"}
  K_p: {value: [5.0, 10.0, 10.0], unit: "N (mixer units: motor thrust per unit of e_R)", meaning: "tau_sp = -K_p e_R - K_d omega",
        source: "config/attitude_control/geometric_hippocampus_default.yaml:5,8,11 (gain.roll/pitch/yaw.p)"}
  K_d: {value: [1.0, 1.0, 1.0], unit: "N s/rad (mixer units)", meaning: "rate gain, omega_d = 0",
        source: "config/attitude_control/geometric_hippocampus_default.yaml:6,9,12 (gain.roll/pitch/yaw.d)"}
hippocampus_tuned:
  source: "the hippocampus cascade with gains from a documented search on the paper's reference: python -m hippo_experiments.tune --objective robust (seed 0: 200 log-uniform trials, 200 refined; each trial the mean of three 100 s runs, robust design, tank noise: nominal, with the disturbance, with mismatch F = 0.2, seed 0), rounded to 3 digits; docs/hippocampus.md §10"
  position_gain: {value: 35.0, unit: N/m}
  velocity_gain: {value: 7.71, unit: N s/m}
  feed_forward: {value: 1.0, unit: "1"}
  K_p: {value: [4.06, 40.8, 146.0], unit: "N (mixer units)"}
  K_d: {value: [0.273, 12.3, 28.1], unit: "N s/rad (mixer units)"}
