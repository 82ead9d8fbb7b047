# Thruster profiles of the plant (--thrusters, the simulator's `thrusters`; docs/hippocampus.md §7).
# A command c of a motor (motor units, as motor_commands carry it) is the normalised rotor speed
# u = c / T_max clipped to [-1, 1]; the rotor follows u with the first-order lag; its thrust is
# T_max F(|u| n_max) / F(n_max), F(n) = a n^2 + b n + c floored at 0 (the dead band), times `reverse`
# for u < 0; the command acts `delay` s late (rounded to whole ticks, added to the command latency).
# `ideal` has no curve: the thrust is the command (today's plant, bit for bit).
ideal:
  curve: {value: null}
hippocampus:
  curve:   {value: [3.313e-3, 0.1086, -0.8576], unit: "N s^2, N s, N (F in N of n in rev/s)",
            source: "HippoCampusRobotics/hippo_control config/actuator_mixer/hippocampus_default.yaml:39-41"}
  n_max:   {value: 50.0, unit: rev/s, source: "hippo_control config/actuator_mixer/hippocampus_default.yaml:44"}
  reverse: {value: 0.78, unit: "1 (reverse over forward thrust)",
            source: "Blue Robotics T200 at 16 V: 40.2 N reverse / 51.5 N forward (public performance data, 2019)"}
  lag:     {value: 0.05, unit: s, meaning: "rotor speed time constant, spin-up and spin-down",
            source: "uuv_simulator first-order thruster model, RexROV tau = 0.05 s (hippo_simulation's thruster plugin: 0 by default)"}
  delay:   {value: 0.11, unit: s, meaning: "command to ESC output",
            source: "measured on a T200, 110 +- 10 ms (Blue Robotics forum thread 11112)"}
