"""Γ(a), wrapTo2Pi and the slider concave factor (spec §7)."""
import math

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from hippo_core.geometry import direction, slider, wrap_to_2pi, wrap_to_pi

finite = st.floats(-50, 50, allow_nan=False, allow_infinity=False)


@given(finite, finite, finite)
def test_direction_is_unit_vector_with_nonnegative_first_entry(a1, a2, a3):
    g = np.array(direction(a1, a2, a3))
    assert abs(np.linalg.norm(g) - 1.0) < 1e-12
    assert g[0] >= -1e-15


@given(finite, finite, finite)
def test_direction_points_along_abs_a1_a2_a3(a1, a2, a3):
    """Γ(a) = [|a1|, a2, a3]/‖a‖ up to the authors' formula's conditioning near the vertical:
    asin(−a3/√(‖a‖² + eps)) deviates by up to √eps/‖a‖ from the eps, and asin near ±1 loses a
    horizontal component below √(2 ulp) ≈ 2.1e-8 to rounding."""
    a = np.array([abs(a1), a2, a3])
    n = np.linalg.norm(a)
    if n < 1e-6:
        return
    assert np.allclose(direction(a1, a2, a3), a / n, rtol=0.0, atol=3e-8 + 2.0 * np.sqrt(2.2e-16) / n)


def test_direction_of_zero_is_surge_axis():
    assert np.allclose(direction(0.0, 0.0, 0.0), (1.0, 0.0, 0.0), atol=0.0)


@given(st.floats(-100, 100, allow_nan=False))
def test_wrap_to_2pi_range_and_congruence(lam):
    r = wrap_to_2pi(lam)
    assert 0.0 <= r <= 2 * math.pi
    k = (lam - r) / (2 * math.pi)
    assert abs(k - round(k)) < 1e-9


def test_wrap_to_2pi_matlab_edge_cases():
    assert wrap_to_2pi(0.0) == 0.0
    assert wrap_to_2pi(2 * math.pi) == 2 * math.pi          # positive multiples map to 2π
    assert wrap_to_2pi(-2 * math.pi) == 0.0
    assert wrap_to_2pi(-math.pi) == math.pi                  # ψ_d(0) = wrapTo2Pi(atan2(−0, −0)) = π
    assert wrap_to_2pi(math.atan2(-0.0, -0.0)) == math.pi


@given(st.floats(-50, 50, allow_nan=False))
def test_wrap_to_pi(a):
    r = wrap_to_pi(a)
    assert -math.pi <= r <= math.pi
    assert abs(math.sin(r) - math.sin(a)) < 1e-9 and abs(math.cos(r) - math.cos(a)) < 1e-9


slider_params = st.tuples(st.floats(0.001, 50), st.floats(0.0, 100), st.floats(0.001, 10), st.floats(0.001, 10))


@settings(max_examples=200)
@given(slider_params, st.lists(st.floats(0, 1e4, allow_nan=False), min_size=2, max_size=20))
def test_slider_runs_monotonically_from_kmax_to_kmin(params, rhos):
    k_min, extra, beta, eta = params
    k_max = k_min + extra
    assert math.isclose(slider(0.0, k_min, k_max, beta, eta), k_max, rel_tol=1e-12)
    rhos = sorted(rhos)
    vals = [slider(r, k_min, k_max, beta, eta) for r in rhos]
    for a, b in zip(vals, vals[1:]):
        assert b <= a + 1e-9 * k_max              # non-increasing in ρ
    for v in vals:
        assert k_min - 1e-9 * k_max <= v <= k_max + 1e-9 * k_max
    far = slider(1e12, k_min, k_max, beta, eta)
    assert abs(far - k_min) <= 1e-6 * max(1.0, k_max)


@given(slider_params, st.floats(0, 1e3))
def test_slider_times_rho_is_concave(params, rho):
    """Definition 1: F(ρ) = f_c(ρ) ρ is concave (second difference ≤ 0)."""
    k_min, extra, beta, eta = params
    k_max = k_min + extra
    def F(r):
        return slider(r, k_min, k_max, beta, eta) * r
    d = 1e-3 * (1 + rho)
    second = F(rho + 2 * d) - 2 * F(rho + d) + F(rho)
    assert second <= 1e-7 * max(1.0, k_max * (rho + 2 * d))
