"""Allocation L, L⁻¹ and saturation (spec §4)."""
import numpy as np
from hypothesis import given
from hypothesis import strategies as st

from hippo_core.actuators import (SAT_CLIP, SAT_SCALE, allocation_inverse, allocation_matrix, motors_from_wrench,
                                 saturate, wrench_from_motors)
from hippo_core.params import P_HA, P_TMAX

big = st.floats(-1e6, 1e6, allow_nan=False)


def test_allocation_inverse(P):
    L, Li = allocation_matrix(P), allocation_inverse(P)
    assert np.allclose(L @ Li, np.eye(4), atol=1e-12)
    assert np.allclose(Li, np.linalg.inv(L), rtol=1e-12)
    # the rows of L are orthogonal (which gives the closed-form inverse)
    G = L @ L.T
    assert np.allclose(G - np.diag(np.diag(G)), 0.0, atol=1e-15)


@given(big, big, big, big)
def test_motor_mapping_roundtrip(P, f, tr, tp, ty):
    T = np.empty(4)
    motors_from_wrench(f, tr, tp, ty, P, T)
    assert np.allclose(T, allocation_inverse(P) @ np.array([f, tr, tp, ty]), rtol=1e-12, atol=1e-9)
    assert np.allclose(wrench_from_motors(T, P), [f, tr, tp, ty], rtol=1e-9, atol=1e-6)


@given(st.lists(big, min_size=4, max_size=4), st.sampled_from([SAT_CLIP, SAT_SCALE]))
def test_saturation_never_exceeded(P, T, mode):
    lim = P[P_TMAX]
    T = np.array(T)
    out = np.empty(4)
    flag = saturate(T, P, mode, out)
    assert np.all(np.abs(out) <= lim)
    assert flag == bool(np.any(np.abs(T) > lim))
    if mode == SAT_CLIP:
        assert np.array_equal(out, np.clip(T, -lim, lim))
    elif flag:
        # direction preserving: out is a positive multiple of T with the largest entry at the limit
        s = np.max(np.abs(T)) / lim
        assert np.allclose(out, T / s, rtol=1e-12)
        assert np.isclose(np.max(np.abs(out)), lim)
    if not flag:
        assert np.array_equal(out, T)


def test_large_yaw_demand_kills_thrust(P):
    """Spec §4: a very large yaw demand saturates every motor in the yaw pattern: f = τ_roll = τ_pitch = 0."""
    T = np.empty(4)
    motors_from_wrench(1.0, 0.0, 0.0, 1e3, P, T)
    out = np.empty(4)
    assert saturate(T, P, SAT_CLIP, out)
    lim = P[P_TMAX]
    assert np.array_equal(out, [lim, -lim, -lim, lim])
    f, tr, tp, ty = wrench_from_motors(out, P)
    assert f == 0.0 and tr == 0.0 and tp == 0.0
    assert np.isclose(ty, 4 * lim * P[P_HA])          # τ_yaw = h_a (T1 − T2 − T3 + T4), every motor at its limit
