# HippoCampus "hippo3": the lab's current simulation model, from HippoCampusRobotics/hippo_simulation
# @ a9a95c7 (hippo_sim/models/hippo3/urdf/hippo3_params.xacro, hippo3.xacro; the thruster in
# models/thruster/urdf/thruster_params.xacro) and the plugins that read it, HippoCampusRobotics/hippo_gz_plugins
# @ 37d7cc8 (src/hydrodynamics, src/buoyancy, src/thruster). GPL: the numbers are taken, no code.
# Every entry: value, unit, provenance. docs/hippocampus.md §11 says what the suite's model leaves out.
# Signs: the suite's convention (added mass and damping negative, Fossen); the xacro lists magnitudes.
vehicle:
  name: HippoCampus hippo3 (hippo_simulation)
  mass:            {value: 2.31,     unit: kg,     source: "hippo3_params.xacro base_mass"}
  inertia:         {value: [0.0024, 0.010717, 0.010717], unit: kg m^2, source: "hippo3_params.xacro ixx, iyy, izz"}
  added_mass_linear:  {value: [-1.11, -2.8, -2.8],          unit: kg,     source: "hippo3_params.xacro added_mass_linear"}
  added_mass_angular: {value: [-0.00451, -0.0163, -0.0163], unit: kg m^2, source: "hippo3_params.xacro added_mass_angular"}
  # hippo_gz_plugins' hydrodynamics applies damping_linear * v only: no quadratic term
  damping_quadratic_linear:  {value: [0.0, 0.0, 0.0], unit: kg/m,   source: "none in hippo_gz_plugins src/hydrodynamics/hydrodynamics.cpp"}
  damping_quadratic_angular: {value: [0.0, 0.0, 0.0], unit: kg m^2, source: "none in hippo_gz_plugins src/hydrodynamics/hydrodynamics.cpp"}
  damping_linear_linear:  {value: [-5.39, -17.36, -17.36],     unit: kg/s,     source: "hippo3_params.xacro damping_linear (X_u, Y_v, Z_w)"}
  damping_linear_angular: {value: [-0.00174, -0.007, -0.007],  unit: kg m^2/s, source: "hippo3_params.xacro damping_angular (K_p, M_q, N_r)"}
  # buoyancy plugin: 1.01 m g up at 0.01 m above the centre of gravity; the restoring moment is
  # 0.01 m * 1.01 m g = z_g g m with z_g = 0.0101 m. Its net 0.01 m g = 0.227 N of lift is not modelled
  # (the suite's model is neutrally buoyant).
  z_g:             {value: 0.0101,   unit: m,      source: "hippo3.xacro buoyancy origin 0 0 0.01, compensation 1.01"}
  gravity:         {value: 9.81,     unit: m/s^2,  source: "the paper's value (Gazebo's default 9.8)"}
actuators:
  rotor_arm:       {value: 0.068589, unit: m,      source: "hippo3.xacro thrusters at (0, ±r/√2, ±r/√2), thruster_r 0.097"}
  drag_coefficient: {value: 0.01,    unit: m,      source: "thruster_params.xacro torque_constant (roll torque = 0.01 * thrust, thruster.cpp Torque)"}
  motor_limit:     {value: 12.855,   unit: "N per thruster (f = sum of thrusts)", source: "thruster_params.xacro F(n) = 3.313e-3 n^2 + 0.1086 n - 0.8576 at max_rpm 3000 (n = 50 rev/s)"}
