"""hippo_sim: the HippoCampus AUV simulation core (no rclpy here).

Modules
-------
params       vehicle parameters from YAML (units, provenance, validation), packed for the kernels
model        6-DOF model of model-spec §3: R(Θ), T(Θ), M, C(v), D(v), g(η), ẋ = f(x, τ)
actuators    allocation L, L⁻¹ and per-motor saturation (spec §4)
disturbance  the paper's disturbance signal d(t) and its two injections (spec §5)
integrators  fixed-step ode3 (Bogacki–Shampine) and RK4 plant steps
"""
__version__ = "0.1.0"
