"""Frame conventions of the controller's messages: NED/FRD (the core's) and ENU/FLU (REP-103).

Plain numpy and math, no rclpy. The hippo core works in a world frame NED (x north, y east, z down)
and a body frame FRD (x forward, y right, z down); REP-103 users and the HippoCampus stack publish
odometry in a world frame ENU (``map``: x east, y north, z up) and a body frame FLU
(``base_link``: x forward, y left, z up). Two constant rotations relate them:

    A = R_NED←ENU = [[0, 1, 0], [1, 0, 0], [0, 0, −1]]     (x_n = y_e, y_n = x_e, z_n = −z_e)
    B = R_FRD←FLU = diag(1, −1, −1)                         (x forward stays, y and z flip)

Both are proper rotations (det = +1: π about (x̂+ŷ)/√2 and π about x̂) and their own inverses
(A = Aᵀ = A⁻¹, B = Bᵀ = B⁻¹), so

* a world-frame vector (position, the setpoint's velocity and acceleration) maps by A, both ways;
* a body-frame vector maps by B, both ways; axial vectors (angular rate, torque) map like polar ones
  because the rotations are proper. nav_msgs/Odometry carries its twist in the child (body) frame
  (REP-105; ``hippo_core.conventions``), so linear velocity and angular rate both map by B;
* an orientation (body → world) maps as R_ned_frd = A · R_enu_flu · B, in quaternions
  q_ned_frd = q_A ⊗ q_enu_flu ⊗ q_B with q_A = (√½, √½, 0, 0), q_B = (1, 0, 0, 0) (x, y, z, w).
  q_A ⊗ q_A = q_B ⊗ q_B = −1, so the same product converts back: every conversion here is an
  involution, ``to_core_*`` and ``from_core_*`` are one function under two names.

Quaternions are (x, y, z, w) as in geometry_msgs, Hamilton product; q and −q are one orientation.
"""
from __future__ import annotations

import math

import numpy as np

CONVENTIONS = ("ned_frd", "enu_flu")
BODY_SUFFIX = {"ned_frd": "frd", "enu_flu": "flu"}

A_NED_ENU = np.array([[0.0, 1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, -1.0]])
B_FRD_FLU = np.diag([1.0, -1.0, -1.0])
_S = math.sqrt(0.5)


def check_convention(convention: str) -> None:
    if convention not in CONVENTIONS:
        raise ValueError(f"unknown frame convention '{convention}'; valid: {', '.join(CONVENTIONS)}")


def world_vector(v, convention: str = "enu_flu"):
    """A world-frame 3-vector between ENU and NED (either way; unchanged for ned_frd)."""
    x, y, z = (float(c) for c in v)
    return (x, y, z) if convention == "ned_frd" else (y, x, -z)


def body_vector(v, convention: str = "enu_flu"):
    """A body-frame 3-vector (velocity, rate, force, torque) between FLU and FRD (either way)."""
    x, y, z = (float(c) for c in v)
    return (x, y, z) if convention == "ned_frd" else (x, -y, -z)


def orientation(q, convention: str = "enu_flu"):
    """The body → world quaternion (x, y, z, w) between ENU/FLU and NED/FRD (either way):
    q_A ⊗ q ⊗ q_B, written out (the sign is chosen so that the identity maps to w > 0)."""
    x, y, z, w = (float(c) for c in q)
    if convention == "ned_frd":
        return x, y, z, w
    return _S * (x + y), _S * (x - y), _S * (w - z), _S * (w + z)


def odometry_values(values, convention: str = "enu_flu"):
    """The 13 numbers of an odometry (``hippo_core.conventions.odometry_values``: world position,
    body → world quaternion x y z w, body linear velocity, body angular rate) in the other
    convention (either way; a tuple of floats)."""
    v = tuple(float(c) for c in values)
    if len(v) != 13:
        raise ValueError(f"an odometry has 13 values (position, quaternion, linear, angular), got {len(v)}")
    if convention == "ned_frd":
        return v
    return (world_vector(v[0:3], convention) + orientation(v[3:7], convention)
            + body_vector(v[7:10], convention) + body_vector(v[10:13], convention))


def setpoint_values(values, convention: str = "enu_flu"):
    """A setpoint's position, velocity, acceleration (9 world-frame numbers) in the other convention."""
    v = tuple(float(c) for c in values)
    if len(v) != 9:
        raise ValueError(f"a setpoint has 9 values (position, velocity, acceleration), got {len(v)}")
    return world_vector(v[0:3], convention) + world_vector(v[3:6], convention) + world_vector(v[6:9], convention)


def wrench_from_core(U, convention: str = "ned_frd"):
    """(force, torque) in the convention's body frame of the core's wrench U = [f, τ_roll, τ_pitch, τ_yaw]
    (FRD: the thrust f along body x, the torques about body x, y, z)."""
    f, tr, tp, ty = (float(c) for c in U)
    return (f, 0.0, 0.0), body_vector((tr, tp, ty), convention)


def wrench_to_core(force, torque, convention: str = "ned_frd"):
    """The core's [f, τ_roll, τ_pitch, τ_yaw] of a body wrench in ``convention`` (the model's thrust acts
    along body x only; a lateral force has no place in U and is dropped)."""
    f = body_vector(force, convention)[0]
    return (f,) + body_vector(torque, convention)


# the names the controller node uses: into the core, out of the core (the same involutions)
to_core_odometry = from_core_odometry = odometry_values
to_core_setpoint = from_core_setpoint = setpoint_values


def body_frame_id(namespace: str, convention: str) -> str:
    """``<ns>/base_link_frd`` (or ``_flu``) for a node namespace ('/', '/hippo', 'hippo'); the root
    namespace gives ``base_link_frd``."""
    check_convention(convention)
    ns = namespace.strip("/")
    name = f"base_link_{BODY_SUFFIX[convention]}"
    return f"{ns}/{name}" if ns else name


__all__ = ["CONVENTIONS", "A_NED_ENU", "B_FRD_FLU", "check_convention", "world_vector", "body_vector", "orientation",
           "odometry_values", "setpoint_values", "wrench_from_core", "wrench_to_core", "to_core_odometry",
           "from_core_odometry", "to_core_setpoint", "from_core_setpoint", "body_frame_id"]
