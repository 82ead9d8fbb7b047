"""Frames and geometry of the visualisation topics (plain numpy, no rclpy): issue 13.

* Frame names. The world frame of the suite is ``map_ned`` (x north, y east, z down), one per world,
  shared by every vehicle; a vehicle's body frame is ``<prefix>/base_link_frd`` (x forward, y right,
  z down), the prefix being the node's namespace without the leading slash, so two vehicles in
  ``/a`` and ``/b`` give ``a/base_link_frd`` and ``b/base_link_frd`` in one transform tree.
  ``map`` is the ENU world of REP-103 (x east, y north, z up): the root of the tree, which viewers
  (Foxglove, RViz) draw with z up.
* The static transform ``map`` → ``map_ned``: a rotation of π about (1, 1, 0)/√2,
  p_map = R p_map_ned with x_enu = y_ned, y_enu = x_ned, z_enu = −z_ned (R is symmetric and its own
  inverse, so the same rotation takes ENU to NED).
* The hull: a cylinder along the body x axis. The vehicle YAML has no dimensions; the assumed size
  (``HULL_LENGTH``, ``HULL_DIAMETER``) is of the order of the HippoCampus mini-AUV, its volume
  π (d/2)² L ≈ 1.43 L, the displaced water of a neutrally buoyant 1.43 kg vehicle.
* The visualisation rate: ``visualization_due`` picks the ticks on which pose, transform and markers
  go out (integer nanoseconds, as the simulator keeps time).
"""
from __future__ import annotations

import math

import numpy as np

from .frames import A_NED_ENU, body_frame_id

WORLD_NED = "map_ned"          # the suite's world frame (odometry header.frame_id, setpoints, path)
MAP_ENU = "map"                # REP-103 world, root of the transform tree
BODY_FRD = "base_link_frd"     # a vehicle's body frame, prefixed by its namespace

HULL_LENGTH = 0.37             # m, assumed (no dimensions in the vehicle YAML)
HULL_DIAMETER = 0.07           # m, assumed

# R_enu_ned: p_enu = R p_ned (columns: the NED axes in ENU coordinates); symmetric and its own inverse,
# so it is the controller's ENU → NED matrix too (``hippo_core.frames``)
R_ENU_NED = A_NED_ENU


def quaternion_from_matrix(R) -> tuple:
    """(x, y, z, w) of a proper rotation matrix (Shepperd's method: the largest of w, x, y, z first);
    w >= 0."""
    R = np.asarray(R, dtype=float)
    if R.shape != (3, 3) or abs(np.linalg.det(R) - 1.0) > 1e-9 or not np.allclose(R @ R.T, np.eye(3), atol=1e-9):
        raise ValueError("not a rotation matrix")
    tr = np.trace(R)
    cands = [tr, R[0, 0], R[1, 1], R[2, 2]]
    i = int(np.argmax(cands))
    if i == 0:
        s = 2.0 * math.sqrt(1.0 + tr)
        w, x, y, z = 0.25 * s, (R[2, 1] - R[1, 2]) / s, (R[0, 2] - R[2, 0]) / s, (R[1, 0] - R[0, 1]) / s
    elif i == 1:
        s = 2.0 * math.sqrt(1.0 + R[0, 0] - R[1, 1] - R[2, 2])
        w, x, y, z = (R[2, 1] - R[1, 2]) / s, 0.25 * s, (R[0, 1] + R[1, 0]) / s, (R[0, 2] + R[2, 0]) / s
    elif i == 2:
        s = 2.0 * math.sqrt(1.0 + R[1, 1] - R[0, 0] - R[2, 2])
        w, x, y, z = (R[0, 2] - R[2, 0]) / s, (R[0, 1] + R[1, 0]) / s, 0.25 * s, (R[1, 2] + R[2, 1]) / s
    else:
        s = 2.0 * math.sqrt(1.0 + R[2, 2] - R[0, 0] - R[1, 1])
        w, x, y, z = (R[1, 0] - R[0, 1]) / s, (R[0, 2] + R[2, 0]) / s, (R[1, 2] + R[2, 1]) / s, 0.25 * s
    if w < 0.0:
        w, x, y, z = -w, -x, -y, -z
    return (float(x) + 0.0, float(y) + 0.0, float(z) + 0.0, float(w) + 0.0)   # + 0.0: no -0.0


def matrix_from_quaternion(x: float, y: float, z: float, w: float) -> np.ndarray:
    """The rotation matrix of a unit quaternion (x, y, z, w)."""
    n = math.sqrt(x * x + y * y + z * z + w * w)
    x, y, z, w = x / n, y / n, z / n, w / n
    return np.array([[1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
                     [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
                     [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)]])


# the rotation of the static transform map -> map_ned (the orientation of map_ned in map)
Q_ENU_NED = quaternion_from_matrix(R_ENU_NED)


def enu_from_ned(p) -> np.ndarray:
    """A point (or vector) of map_ned in map: (y, x, −z)."""
    return R_ENU_NED @ np.asarray(p, dtype=float)


# The hull marker: visualization_msgs CYLINDER has its axis along its own z; this orientation in the
# body frame turns that z onto body x (a rotation of +π/2 about body y).
Q_HULL_IN_BODY = (0.0, math.sqrt(0.5), 0.0, math.sqrt(0.5))


def hull_scale(length: float = HULL_LENGTH, diameter: float = HULL_DIAMETER) -> tuple:
    """Marker scale of the hull cylinder (x, y: diameter; z: length along the cylinder's axis)."""
    if not (length > 0 and diameter > 0):
        raise ValueError("hull length and diameter must be > 0")
    return (float(diameter), float(diameter), float(length))


FRAME_PREFIX_CHARS = set("abcdefghijklmnopqrstuvwxyzABCDEFGHIJKLMNOPQRSTUVWXYZ0123456789_/")


def frame_prefix_problem(value: str):
    """Why ``value`` cannot be the ``frame_prefix`` parameter (None when it can)."""
    bad = sorted(set(value) - FRAME_PREFIX_CHARS)
    if bad:
        return f"'frame_prefix' may hold letters, digits, '_' and '/' only, got {value!r}"
    if "//" in value:
        return f"'frame_prefix' must not contain '//', got {value!r}"
    return None


def frame_prefix(namespace: str, override: str = "") -> str:
    """The body frame's prefix: ``override`` when given ('/' = no prefix), else the namespace
    without its leading slash ('' for the root namespace '/'). Slashes at either end are dropped."""
    raw = override if override else namespace
    return raw.strip("/")


def body_frame(prefix: str) -> str:
    """``<prefix>/base_link_frd``, or ``base_link_frd`` without a prefix (``frames.body_frame_id``, the
    name the controller's wrench carries)."""
    return body_frame_id(prefix, "ned_frd")


def visualization_period_ns(rate_hz: float):
    """Sim-time nanoseconds between visualisation messages; None for rate 0 (off)."""
    if not (rate_hz >= 0 and math.isfinite(rate_hz)):
        raise ValueError(f"visualization rate must be finite and >= 0, got {rate_hz!r}")
    if rate_hz == 0:
        return None
    return max(1, int(round(1e9 / rate_hz)))


def visualization_due(k: int, tick_ns: int, vis_ns) -> bool:
    """Whether tick k (at t_k = k·tick_ns) is one where the visualisation goes out: tick 0 and every
    tick where t_k passes a multiple of vis_ns (so the rate holds on average when vis_ns is no multiple
    of tick_ns, and every tick when vis_ns <= tick_ns). ``vis_ns`` None: never."""
    if vis_ns is None:
        return False
    if k <= 0:
        return k == 0
    return passes_multiple((k - 1) * tick_ns, k * tick_ns, vis_ns)


def passes_multiple(prev_ns, ns: int, vis_ns) -> bool:
    """Whether time ns is due after the last due time prev_ns (None: nothing yet): it passed a
    multiple of vis_ns since, or time went back (a new run). A repeated time is not due."""
    if vis_ns is None:
        return False
    if prev_ns is None or ns < prev_ns:
        return True
    return ns // vis_ns > prev_ns // vis_ns


def visualization_count(n_ticks: int, tick_ns: int, vis_ns) -> int:
    """How many of the ticks 0..n_ticks are due: 1 + min(N, floor(t_N / vis_ns)) (the closed form the
    tests check a run against; at most every tick)."""
    if vis_ns is None:
        return 0
    return 1 + min(n_ticks, (n_ticks * tick_ns) // vis_ns) + 0
