"""Vehicle model (spec §3): kinematics, C(v), energy, and the scalar kernel against the matrix form."""
import math

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from hippo_core.step import advance_plant as _advance
from hippo_core.model import (coriolis_matrix, damping_forces, euler_rate_matrix, euler_rate_matrix_inv,
                             mechanical_energy, restoring_forces, rotation_matrix, vehicle_derivative)

ang = st.floats(-math.pi, math.pi, allow_nan=False)
pitch = st.floats(-1.4, 1.4, allow_nan=False)
vel = st.floats(-3, 3, allow_nan=False)
# Tiers (tests/conftest.py): no test here runs a closed-loop simulation (run(Scenario(...))), so all are
# unit; one that does gets @pytest.mark.closed_loop.


@given(ang, pitch, st.floats(-20, 20, allow_nan=False))
def test_rotation_is_orthonormal_right_handed(phi, theta, psi):
    R = rotation_matrix(phi, theta, psi)
    assert np.allclose(R.T @ R, np.eye(3), atol=1e-12)
    assert abs(np.linalg.det(R) - 1.0) < 1e-12


def test_rotation_matches_zyx_composition():
    phi, theta, psi = 0.3, -0.4, 2.1
    Rx = np.array([[1, 0, 0], [0, math.cos(phi), -math.sin(phi)], [0, math.sin(phi), math.cos(phi)]])
    Ry = np.array([[math.cos(theta), 0, math.sin(theta)], [0, 1, 0], [-math.sin(theta), 0, math.cos(theta)]])
    Rz = np.array([[math.cos(psi), -math.sin(psi), 0], [math.sin(psi), math.cos(psi), 0], [0, 0, 1]])
    assert np.allclose(rotation_matrix(phi, theta, psi), Rz @ Ry @ Rx, atol=1e-14)


@given(ang, pitch)
def test_euler_rate_inverse(phi, theta):
    assert np.allclose(euler_rate_matrix(phi, theta) @ euler_rate_matrix_inv(phi, theta), np.eye(3), atol=1e-9)


@given(st.lists(vel, min_size=6, max_size=6))
def test_coriolis_is_skew_symmetric(P, v):
    C = coriolis_matrix(np.array(v), P)
    assert np.allclose(C, -C.T, atol=0.0)
    assert abs(np.array(v) @ C @ np.array(v)) < 1e-12


@settings(max_examples=100)
@given(st.lists(st.floats(-2, 2), min_size=12, max_size=12), st.lists(st.floats(-3, 3), min_size=4, max_size=4))
def test_scalar_kernel_matches_matrix_form(P, xs, tau):
    """ẋ of the hand-written kernel equals Ẋ = Rν, Θ̇ = Tω, M v̇ = τ − C v − D v − g (eq. (1))."""
    x = np.array(xs)
    x[4] = np.clip(x[4], -1.4, 1.4)
    f, tr, tp, ty = tau[0], 0.01 * tau[1], 0.2 * tau[2], 0.2 * tau[3]
    xdot = np.empty(12)
    vehicle_derivative(x, f, tr, tp, ty, P, xdot)
    v = x[6:12]
    M = np.diag(P[0:6])
    taus = np.array([f, 0, 0, tr, tp, ty])
    vdot = np.linalg.solve(M, taus - coriolis_matrix(v, P) @ v - damping_forces(v, P) - restoring_forces(x[3], x[4], P))
    assert np.allclose(xdot[0:3], rotation_matrix(x[3], x[4], x[5]) @ v[0:3], atol=1e-12)
    assert np.allclose(xdot[3:6], euler_rate_matrix(x[3], x[4]) @ v[3:6], atol=1e-10)
    assert np.allclose(xdot[6:12], vdot, rtol=1e-10, atol=1e-9)


def advance_plant(t0, x, period, n_sub, f, tr, tp, ty, P, dist, injection):
    """The plant step's RK4 advance with the wrench held (work arrays made here)."""
    _advance(t0, x, period, n_sub, f, tr, tp, ty, P, dist, injection, *(np.empty(12) for _ in range(5)))


@settings(max_examples=25, deadline=None)
@given(st.lists(vel, min_size=6, max_size=6), ang, st.floats(-1.0, 1.0))
def test_unforced_damped_vehicle_never_gains_energy(vehicle, v0, phi0, theta0):
    """With τ = 0 and no disturbance, dE/dt = −vᵀD(v)v ≤ 0 for E = ½vᵀMv + W(1 − cosφ cosθ)."""
    P = vehicle.packed()
    x = np.zeros(12)
    x[3], x[4] = phi0, theta0
    x[6:12] = v0
    energies = [mechanical_energy(x, P)]
    for k in range(200):
        advance_plant(k * 0.01, x, 0.01, 10, 0.0, 0.0, 0.0, 0.0, P, 0.0, 0)
        energies.append(mechanical_energy(x, P))
    e = np.array(energies)
    assert np.all(np.diff(e) <= 1e-12 * max(1.0, e[0]))
    # and with the restoring moment removed (z_g = 0) the kinetic energy alone never grows
    P0 = vehicle.replace(z_g=0.0).packed()
    x = np.zeros(12)
    x[6:12] = v0
    kin = [mechanical_energy(x, P0)]
    for k in range(100):
        advance_plant(k * 0.01, x, 0.01, 10, 0.0, 0.0, 0.0, 0.0, P0, 0.0, 0)
        kin.append(mechanical_energy(x, P0))
    assert np.all(np.diff(kin) <= 1e-12 * max(1.0, kin[0]))


def test_linear_damping_is_linear_and_dissipates():
    """hippo3's damping (docs/hippocampus.md §11) is linear in the speed: the surge drag of 2u is twice
    that of u (the paper's, quadratic, four times), and the unforced vehicle still never gains energy."""
    from hippo_core.model import body_forces
    from hippo_core.params import load_vehicle

    for name, ratio in (("hippo3", 2.0), ("hippocampus", 4.0)):
        P = load_vehicle(name).packed()
        x1, x2 = np.zeros(12), np.zeros(12)
        x1[6], x2[6] = 0.4, 0.8
        assert math.isclose(body_forces(x2, P, 0.0, 0.0, 0.0, 0.0)[0] / body_forces(x1, P, 0.0, 0.0, 0.0, 0.0)[0],
                            ratio, rel_tol=1e-12)
    P = load_vehicle("hippo3").packed()
    x = np.zeros(12)
    x[6:12] = (0.5, -0.3, 0.2, 1.0, -0.5, 0.8)
    e = [mechanical_energy(x, P)]
    for k in range(100):
        advance_plant(k * 0.01, x, 0.01, 10, 0.0, 0.0, 0.0, 0.0, P, 0.0, 0)
        e.append(mechanical_energy(x, P))
    assert np.all(np.diff(e) <= 1e-12 * e[0]) and e[-1] < 0.5 * e[0]


def test_total_inertia_matches_spec(vehicle):
    assert np.allclose(vehicle.M, [2.54, 4.23, 4.23, 0.00421, 0.02022, 0.02022], atol=1e-12)
    assert math.isclose(vehicle.restoring_moment, 0.701415, rel_tol=1e-12)


def test_constant_input_rk4_converges(P):
    """Halving the RK4 substep changes a 2 s open-loop trajectory by less than 1e-9 m."""
    def go(n_sub):
        x = np.zeros(12)
        x[6], x[11] = 0.5, 0.3
        for k in range(200):
            advance_plant(k * 0.01, x, 0.01, n_sub, 4.0, 0.01, 0.1, -0.2, P, 1.0, 0)
        return x
    a, b = go(10), go(20)
    assert np.max(np.abs(a[0:3] - b[0:3])) < 1e-9
