"""Frame and angle conventions of the suite's messages (plain numpy, no rclpy).

The conversions here read messages by attribute only (duck typing), so the same function serves a
node's rclpy message and a message decoded from a bag without ROS (``hippo_bag``).

* World frame ``map_ned``: x north, y east, z down. Body frame ``<ns>/base_link_frd``: x forward,
  y right, z down (names and the static ``map`` (ENU) → ``map_ned`` transform: ``hippo_core.frames_viz``).
* nav_msgs/Odometry carries the pose as the quaternion of the ZYX Euler angles (φ, θ, ψ),
  q = q_z(ψ) ⊗ q_y(θ) ⊗ q_x(φ) (body → world), and the twist in the body frame
  (u, v, w, p, q, r), as REP-103/REP-105 prescribe for the child frame.
* The model integrates ψ unwrapped; a quaternion only knows ψ mod 2π. ``YawUnwrapper`` restores the
  continuous angle on the receiving side from consecutive samples (valid while |Δψ| < π per sample).
* A source in REP-103's ENU world and FLU body frames (the HippoCampus stack's ``map`` and
  ``base_link``) is converted to these by ``hippo_core.frames`` (the controller's ``frame_convention``).
"""
import math

import numpy as np

def quaternion_from_euler(phi: float, theta: float, psi: float):
    """(x, y, z, w) of q = q_z(ψ) q_y(θ) q_x(φ)."""
    cf, sf = math.cos(0.5 * phi), math.sin(0.5 * phi)
    ct, st = math.cos(0.5 * theta), math.sin(0.5 * theta)
    cp, sp = math.cos(0.5 * psi), math.sin(0.5 * psi)
    w = cf * ct * cp + sf * st * sp
    x = sf * ct * cp - cf * st * sp
    y = cf * st * cp + sf * ct * sp
    z = cf * ct * sp - sf * st * cp
    return x, y, z, w


def euler_from_quaternion(x: float, y: float, z: float, w: float):
    """ZYX Euler angles (φ, θ, ψ) of a unit quaternion, ψ ∈ (−π, π], θ ∈ [−π/2, π/2]."""
    n = math.sqrt(x * x + y * y + z * z + w * w)
    x, y, z, w = x / n, y / n, z / n, w / n
    phi = math.atan2(2.0 * (w * x + y * z), 1.0 - 2.0 * (x * x + y * y))
    s = 2.0 * (w * y - z * x)
    theta = math.asin(max(-1.0, min(1.0, s)))
    psi = math.atan2(2.0 * (w * z + x * y), 1.0 - 2.0 * (y * y + z * z))
    return phi, theta, psi


class YawUnwrapper:
    """Continuous yaw from wrapped samples: picks the branch nearest the previous output."""

    def __init__(self):
        self._last = None

    def reset(self) -> None:
        self._last = None

    def __call__(self, psi_wrapped: float) -> float:
        if self._last is None:
            self._last = psi_wrapped
            return psi_wrapped
        k = round((self._last - psi_wrapped) / (2.0 * math.pi))
        out = psi_wrapped + 2.0 * math.pi * k
        self._last = out
        return out


def state_is_finite(x) -> bool:
    return bool(np.all(np.isfinite(np.asarray(x, dtype=float))))


def ns_from_stamp(stamp) -> int:
    """Integer nanoseconds of a builtin_interfaces/Time (sec, nanosec)."""
    return int(stamp.sec) * 1_000_000_000 + int(stamp.nanosec)


def odometry_values(msg):
    """The 13 numbers of a nav_msgs/Odometry: position (3), quaternion x y z w (4), body twist (6)."""
    p, q, tw = msg.pose.pose.position, msg.pose.pose.orientation, msg.twist.twist
    return (p.x, p.y, p.z, q.x, q.y, q.z, q.w, tw.linear.x, tw.linear.y, tw.linear.z,
            tw.angular.x, tw.angular.y, tw.angular.z)


def odometry_problem(values):
    """Why the odometry values cannot be a state (a non-finite entry, a zero quaternion), or None."""
    if not all(math.isfinite(v) for v in values):
        return "not finite"
    qx, qy, qz, qw = values[3:7]
    if qx * qx + qy * qy + qz * qz + qw * qw < 1e-12:
        return "a zero quaternion"
    return None


def state_from_values(v, yaw: YawUnwrapper) -> np.ndarray:
    """The model state x (12,) of the 13 odometry values (``odometry_values``, NED/FRD; other
    conventions: ``hippo_core.frames``), ψ unwrapped by ``yaw`` from consecutive samples."""
    phi, theta, psi = euler_from_quaternion(*v[3:7])
    return np.array([v[0], v[1], v[2], phi, theta, yaw(psi), *v[7:13]], dtype=float)


def state_from_odometry(msg, yaw: YawUnwrapper) -> np.ndarray:
    """The model state x (12,) of a nav_msgs/Odometry (pose in the world frame, twist in the body
    frame), ψ unwrapped by ``yaw`` from consecutive messages. Check ``odometry_problem`` first."""
    return state_from_values(odometry_values(msg), yaw)


def values_from_state(x):
    """The 13 odometry values (NED/FRD) of a model state x (12,): the inverse of ``state_from_values``
    (ψ wrapped by the quaternion)."""
    q = quaternion_from_euler(float(x[3]), float(x[4]), float(x[5]))
    return (float(x[0]), float(x[1]), float(x[2])) + tuple(q) + tuple(float(v) for v in x[6:12])
