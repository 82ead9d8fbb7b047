"""hippo_controller: control laws and reference trajectories of the HippoCampus suite (no rclpy here).

Modules
-------
geometry    Γ(a) (direction of a vector), wrapTo2Pi, the slider concave factor (spec §7)
reference   the infinity-shaped reference with analytic velocity and acceleration (spec §6)
laws        kernels of PD (§10), Passive (§8), C-Passive (§9) and C-PD (§11)
gains       gain sets from YAML with provenance and validation
controller  one interface for every law: (t, state, reference) → motor torques + diagnostics
"""
__version__ = "0.1.0"
