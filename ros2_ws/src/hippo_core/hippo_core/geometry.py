"""Geometry helpers of the controllers, model-spec §7 (paper §I notation, §III-A Definition 1)."""
import math

from hippo_core._jit import njit

EPS = 2.220446049250313e-16   # MATLAB eps, used where the authors' model adds it
TWO_PI = 2.0 * math.pi


@njit
def direction(a1, a2, a3):
    """Γ(a) of spec §7 (paper: a = ‖a‖ Γ(θ_a, ψ_a)), as in the authors' ``vectortodirect``.

    a1 is replaced by |a1|, ψ_a = atan2(a2, |a1|), θ_a = asin(−a3/√(‖a‖² + eps)), and
    Γ = [cosθ_a cosψ_a, cosθ_a sinψ_a, −sinθ_a]: a unit vector with Γ_1 ≥ 0 and Γ(0) = [1, 0, 0].
    """
    b1 = abs(a1)
    psi_a = math.atan2(a2, b1)
    theta_a = math.asin(-a3 / math.sqrt(b1 * b1 + a2 * a2 + a3 * a3 + EPS))
    ct = math.cos(theta_a)
    return ct * math.cos(psi_a), ct * math.sin(psi_a), -math.sin(theta_a)


@njit
def matlab_mod(a, m):
    """MATLAB mod(a, m) = a − floor(a/m)·m, in [0, m) for m > 0 (also when a/m underflows to −0)."""
    r = a - math.floor(a / m) * m
    if r < 0.0:
        r += m
    return r


@njit
def wrap_to_2pi(lam):
    """MATLAB wrapTo2Pi: mod(λ, 2π) in [0, 2π], positive exact multiples of 2π give 2π (spec §7)."""
    r = matlab_mod(lam, TWO_PI)
    if r == 0.0 and lam > 0.0:
        r = TWO_PI
    return r


@njit
def wrap_to_pi(a):
    """atan2(sin a, cos a): the angle a in (−π, π] (the yaw wrap of ŷ3, spec §8 Σ3)."""
    return math.atan2(math.sin(a), math.cos(a))


@njit
def slider(rho, k_min, k_max, beta, eta):
    """Slider-like concave factor f_c(ρ) = (β k_min ρ + η k_max)/(β ρ + η) (paper §III-A, α = 1; spec §7).

    f_c(0) = k_max, f_c → k_min as ρ → ∞, monotone in between; pole at ρ = −η/β.
    """
    return (beta * k_min * rho + eta * k_max) / (beta * rho + eta)
