"""hippo_core: the science of the hippo suite, ROS-free (imports numpy, numba and yaml only).

Modules
-------
params       vehicle parameters from YAML (units, provenance, validation), packed for the kernels
model        6-DOF model of model-spec §3: R(Θ), T(Θ), M, C(v), D(v), g(η), ẋ = f(x, τ)
actuators    allocation L, L⁻¹ and per-motor saturation (spec §4)
disturbance  the paper's disturbance signal d(t) and its two injections (spec §5)
integrators  ode3 (Bogacki–Shampine) coefficients and the RK4 plant substeps
geometry     Γ(a), wrapTo2Pi, the slider concave factor (spec §7)
reference    the infinity-shaped reference with analytic derivatives (spec §6)
laws         kernels of PD (§10), Passive (§8), C-Passive (§9) and C-PD (§11)
gains        gain sets from YAML with provenance and validation
design       the named option and state records of the controller and the plant
step         the one controller step and the one plant step (numba)
controller   ``Controller``: the controller step with its state, for the node, the headless loop, the tests
plant        ``Plant``: the plant step with its state, for the simulator node and the headless loop
closed_loop  the paper's continuous-time loop and the sampled loop (controller step + plant step)
conventions  frames, quaternions, yaw unwrapping, stamps, odometry → state (duck-typed messages)
metrics      tracking metrics of a run
"""
__version__ = "0.1.0"
