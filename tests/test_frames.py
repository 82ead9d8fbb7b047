"""ENU/FLU ↔ NED/FRD conversions of hippo_core.frames: round trips, and agreement with an independent
rotation (scipy.spatial.transform.Rotation builds the orientation matrices; the expected maps are
written as matrices here, not taken from the module)."""
import math

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st
from scipy.spatial.transform import Rotation

from hippo_core import frames
from hippo_core.conventions import YawUnwrapper, euler_from_quaternion, quaternion_from_euler, state_from_values

# the two frames written down from their definitions (x_n = y_e, y_n = x_e, z_n = -z_e; FRD = FLU with y, z flipped)
A = np.array([[0.0, 1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, -1.0]])
B = np.diag([1.0, -1.0, -1.0])

finite = st.floats(-1e3, 1e3, allow_nan=False, allow_infinity=False)
vec3 = st.tuples(finite, finite, finite)
unit = st.floats(-1.0, 1.0, allow_nan=False)
quat = st.tuples(unit, unit, unit, unit).filter(lambda q: sum(c * c for c in q) > 1e-2)


def _unit(q):
    q = np.asarray(q, dtype=float)
    return q / np.linalg.norm(q)


def _matrix(q):
    return Rotation.from_quat(_unit(q)).as_matrix()       # scipy: (x, y, z, w), scalar last, as geometry_msgs


def test_the_frame_matrices_are_proper_rotations_and_involutions():
    for M in (frames.A_NED_ENU, frames.B_FRD_FLU):
        assert np.isclose(np.linalg.det(M), 1.0)
        assert np.array_equal(M @ M, np.eye(3)) and np.array_equal(M, M.T)
    assert np.array_equal(frames.A_NED_ENU, A) and np.array_equal(frames.B_FRD_FLU, B)


@given(vec3)
def test_world_and_body_vectors_map_by_the_matrices_and_round_trip(v):
    assert np.allclose(frames.world_vector(v), A @ np.array(v), rtol=0, atol=0)
    assert np.allclose(frames.body_vector(v), B @ np.array(v), rtol=0, atol=0)
    assert frames.world_vector(frames.world_vector(v)) == tuple(float(c) for c in v)
    assert frames.body_vector(frames.body_vector(v)) == tuple(float(c) for c in v)
    assert frames.world_vector(v, "ned_frd") == tuple(float(c) for c in v)


@given(quat)
def test_orientation_agrees_with_scipy_rotation(q):
    """R_ned_frd = A R_enu_flu B with R from scipy, for the converted quaternion; and back."""
    q_ned = frames.orientation(q)
    assert math.isclose(float(np.linalg.norm(q_ned)), float(np.linalg.norm(q)), rel_tol=1e-12)
    assert np.allclose(_matrix(q_ned), A @ _matrix(q) @ B, atol=1e-12)
    back = np.array(frames.orientation(q_ned))
    assert np.allclose(back, np.array(q, dtype=float), atol=1e-12)         # an involution, sign included


@given(quat, vec3, vec3)
def test_kinematics_hold_in_both_conventions(q, v_body, w_body):
    """The world-frame velocity R(q) ν and the world-frame rate R(q) ω of one motion are the same
    physical vectors in both conventions (A maps one onto the other)."""
    vals = (1.0, 2.0, 3.0) + tuple(q) + tuple(v_body) + tuple(w_body)
    ned = frames.to_core_odometry(vals, "enu_flu")
    R_enu, R_ned = _matrix(q), _matrix(ned[3:7])
    assert np.allclose(R_ned @ np.array(ned[7:10]), A @ (R_enu @ np.array(v_body)), atol=1e-9)
    assert np.allclose(R_ned @ np.array(ned[10:13]), A @ (R_enu @ np.array(w_body)), atol=1e-9)
    assert np.allclose(ned[0:3], A @ np.array([1.0, 2.0, 3.0]))


@given(st.tuples(*([finite] * 3)), quat, vec3, vec3)
def test_odometry_round_trip(p, q, v, w):
    vals = tuple(p) + tuple(_unit(q)) + tuple(v) + tuple(w)
    back = frames.from_core_odometry(frames.to_core_odometry(vals, "enu_flu"), "enu_flu")
    assert np.allclose(back, vals, rtol=1e-15, atol=1e-12)
    assert frames.to_core_odometry(vals, "ned_frd") == tuple(float(c) for c in vals)


@given(st.tuples(*([finite] * 9)))
def test_setpoint_round_trip_and_matrix(sp):
    ned = frames.to_core_setpoint(sp, "enu_flu")
    for i in range(3):
        assert np.array_equal(ned[3 * i:3 * i + 3], A @ np.array(sp[3 * i:3 * i + 3]))
    assert frames.from_core_setpoint(ned, "enu_flu") == tuple(float(c) for c in sp)


@given(st.tuples(*([finite] * 4)))
def test_wrench_in_both_body_frames(U):
    force, torque = frames.wrench_from_core(U, "ned_frd")
    assert force == (U[0], 0.0, 0.0) and torque == tuple(U[1:4])
    force_flu, torque_flu = frames.wrench_from_core(U, "enu_flu")
    assert np.array_equal(force_flu, B @ np.array(force)) and np.array_equal(torque_flu, B @ np.array(torque))
    assert frames.wrench_to_core(force_flu, torque_flu, "enu_flu") == tuple(float(c) for c in U)


def test_known_orientations():
    """Facing north level: yaw 0 in NED/FRD is yaw +90 deg in ENU/FLU; facing east is yaw 0 in ENU."""
    north_ned = quaternion_from_euler(0.0, 0.0, 0.0)
    phi, theta, psi = euler_from_quaternion(*frames.orientation(north_ned))
    assert np.allclose((phi, theta, psi), (0.0, 0.0, math.pi / 2), atol=1e-12)
    east_enu = (0.0, 0.0, 0.0, 1.0)
    assert np.allclose(euler_from_quaternion(*frames.orientation(east_enu)), (0.0, 0.0, math.pi / 2), atol=1e-12)
    # nose 10 deg up (NED pitch +10 deg) is a rotation about the left axis by -10 deg in FLU: ENU pitch -10 deg
    up = quaternion_from_euler(0.0, math.radians(10.0), 0.0)
    _, theta_enu, _ = euler_from_quaternion(*frames.orientation(up))
    assert math.isclose(theta_enu, -math.radians(10.0), abs_tol=1e-12)
    # roll to starboard (NED roll +) is roll + about the forward axis in FLU too (x is forward in both)
    roll = quaternion_from_euler(math.radians(20.0), 0.0, 0.0)
    phi_enu, _, _ = euler_from_quaternion(*frames.orientation(roll))
    assert math.isclose(phi_enu, math.radians(20.0), abs_tol=1e-12)


@given(st.floats(-1.5, 1.5), st.floats(-1.4, 1.4), st.floats(-3.1, 3.1), vec3)
def test_state_through_enu_odometry_is_the_state(phi, theta, psi, v):
    """A model state, sent as ENU/FLU odometry and converted back, is the state (to rounding)."""
    from hippo_core.conventions import values_from_state

    x = np.array([1.0, -2.0, 3.0, phi, theta, psi, *v, 0.1, -0.2, 0.3])
    enu = frames.from_core_odometry(values_from_state(x), "enu_flu")
    got = state_from_values(frames.to_core_odometry(enu, "enu_flu"), YawUnwrapper())
    assert np.allclose(got, x, atol=1e-9)


def test_body_frame_ids_are_namespaced():
    assert frames.body_frame_id("/", "ned_frd") == "base_link_frd"
    assert frames.body_frame_id("/hippo", "ned_frd") == "hippo/base_link_frd"
    assert frames.body_frame_id("/a/b", "enu_flu") == "a/b/base_link_flu"
    with pytest.raises(ValueError, match="valid: ned_frd, enu_flu"):
        frames.body_frame_id("/", "nwu")
