# HippoCampus mini-AUV, the parameter set of Fan & Werner (paper §II, ref. [20]) as hard-coded in the
# authors' Simulink plant (docs: model-spec §3 and §4). Every entry: value, unit, provenance.
# The vehicle is neutrally buoyant (weight = buoyancy); only the restoring moment z_g*g*m acts.
vehicle:
  name: HippoCampus (Fan & Werner parameter set)
  mass:            {value: 1.43,    unit: kg,       source: "model-spec §3"}
  inertia:         {value: [0.00241, 0.01072, 0.01072], unit: kg m^2, source: "model-spec §3 (I_x, I_y, I_z)"}
  added_mass_linear:  {value: [-1.11, -2.80, -2.80],       unit: kg,     source: "model-spec §3 (X_udot, Y_vdot, Z_wdot)"}
  added_mass_angular: {value: [-0.0018, -0.0095, -0.0095], unit: kg m^2, source: "model-spec §3 (K_pdot, M_qdot, N_rdot)"}
  damping_quadratic_linear:  {value: [-4.56, -17.36, -17.36],  unit: kg/m,   source: "model-spec §3 (X_u|u|, Y_v|v|, Z_w|w|)"}
  damping_quadratic_angular: {value: [-0.0028, -0.0476, -0.0476], unit: kg m^2, source: "model-spec §3 (K_p|p|, M_q|q|, N_r|r|)"}
  z_g:             {value: 0.05,    unit: m,        source: "model-spec §3 (centre of gravity below centre of buoyancy)"}
  gravity:         {value: 9.81,    unit: m/s^2,    source: "model-spec §3"}
actuators:
  rotor_arm:       {value: 0.0481,  unit: m,        source: "model-spec §4 (h_a)"}
  drag_coefficient: {value: 0.0024, unit: "1",      source: "model-spec §4 (C_d, rotor drag-torque coefficient)"}
  motor_limit:     {value: 3.0,     unit: "motor torque units (f = sum of motor torques, N)", source: "paper §V, model-spec §4"}
