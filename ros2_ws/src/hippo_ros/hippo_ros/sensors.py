"""The vehicle's senses on ROS (issue 19, docs/sensing.md §5): the sensing parameters the simulator,
the estimator and the controller share, and the conversions between a tick's samples
(``hippo_core.sensing.SENSOR_SAMPLE``) and the standard messages: sensor_msgs/Imu on ``imu``,
sensor_msgs/FluidPressure on ``pressure``, geometry_msgs/PoseWithCovarianceStamped on ``vision_pose``
(stamped when the fix was taken), and hippo_msgs/SensorTick on ``sensor_tick`` (lockstep: what the
tick delivered)."""
from __future__ import annotations

import math

import numpy as np
from geometry_msgs.msg import PoseWithCovarianceStamped
from sensor_msgs.msg import FluidPressure, Imu

from hippo_core.conventions import euler_from_quaternion, quaternion_from_euler
from hippo_core.sensing import SensingProfile, load_sensing, sensing_overrides, sensor_sample

from .common import ParameterSpec, ns_from_stamp, reason_of, stamp_from_ns

UNKNOWN = 1e6      # the variance of what a fix does not measure (vision: roll and pitch), rad²


def sensing_parameters():
    """The sensing profile and its single overrides, as node parameters (read-only)."""
    return [
        ParameterSpec("sensing", "ideal", "what the vehicle measures: ideal (the full odometry), mocap, vision, apriltag, vision_current or a "
                      "profile YAML (docs/sensing.md); not ideal: the simulator publishes imu, pressure and "
                      "vision_pose instead of odometry, and the estimator makes the odometry", read_only=True,
                      validate=reason_of(load_sensing)),
        ParameterSpec("vision_rate", 0.0, "rate of the pose fixes (0: the profile's)", low=0.0, high=1000.0,
                      unit="Hz", read_only=True),
        ParameterSpec("vision_delay", -1.0, "delay of a fix from when it was taken (-1: the profile's)", low=-1.0,
                      high=1.0, unit="s", read_only=True),
        ParameterSpec("vision_sigma", [-1.0, -1.0], "σ of a fix's position and angles (-1: the profile's)", length=2,
                      low=-1.0, high=100.0, unit="m, deg", read_only=True),
        ParameterSpec("vision_outage", [-1.0, -1.0], "mean time between outages and their mean length (0,0: none; "
                      "-1: the profile's)", length=2, low=-1.0, high=1e6, unit="s", read_only=True),
    ]


def profile_from_params(p) -> SensingProfile:
    """The SensingProfile of the parameters ``sensing_parameters`` declared (ValueError with the reason)."""
    prof = load_sensing(p["sensing"])
    sig, out = list(p["vision_sigma"]), list(p["vision_outage"])
    return sensing_overrides(prof, vision_rate=p["vision_rate"] or None,
                             vision_delay=None if p["vision_delay"] < 0 else p["vision_delay"],
                             vision_sigma=None if min(sig) < 0 else sig, vision_outage=None if min(out) < 0 else out)


class SensorMessages:
    """The messages of a tick's samples, built once per node (their covariances from the profile)."""

    def __init__(self, profile: SensingProfile, world_frame: str, body_frame: str):
        self.imu = Imu()
        self.imu.header.frame_id = body_frame
        self.imu.orientation_covariance[0] = -1.0              # no orientation estimate (REP-145)
        self.imu.angular_velocity_covariance = np.diag([profile.gyro_noise ** 2] * 3).reshape(-1).tolist()
        self.imu.linear_acceleration_covariance = np.diag([profile.accel_noise ** 2] * 3).reshape(-1).tolist()
        self.pressure = FluidPressure()
        self.pressure.header.frame_id = body_frame
        self.pressure.variance = float(profile.pressure_noise ** 2)
        self.fix = PoseWithCovarianceStamped()
        self.fix.header.frame_id = world_frame
        sa = math.radians(profile.fix_sigma_angle) ** 2
        att = [sa] * 3 if profile.fix == "mocap" else [UNKNOWN, UNKNOWN, sa]
        self.fix.pose.covariance = np.diag([profile.fix_sigma_position ** 2] * 3 + att).reshape(-1).tolist()

    def imu_msg(self, r, ns: int, j: int = -1) -> Imu:
        """The tick's own IMU sample (j = -1, stamped ns), or its j-th sub-tick sample (an IMU faster than
        the tick, stamped when it was taken)."""
        m = self.imu
        if j < 0:
            gyro, accel = r["gyro"], r["accel"]
        else:
            gyro, accel, ns = r["sub_gyro"][j], r["sub_accel"][j], int(r["sub_stamp_ns"][j])
        m.header.stamp = stamp_from_ns(ns)
        m.angular_velocity.x, m.angular_velocity.y, m.angular_velocity.z = (float(v) for v in gyro)
        a = m.linear_acceleration
        a.x, a.y, a.z = (float(v) for v in accel)
        return m

    def pressure_msg(self, r, ns: int) -> FluidPressure:
        m = self.pressure
        m.header.stamp = stamp_from_ns(ns)
        m.fluid_pressure = float(r["pressure"])
        return m

    def fix_msg(self, r) -> PoseWithCovarianceStamped:
        m = self.fix
        m.header.stamp = stamp_from_ns(int(r["fix_stamp_ns"]))
        p, q = m.pose.pose.position, m.pose.pose.orientation
        p.x, p.y, p.z = (float(v) for v in r["fix_position"])
        q.x, q.y, q.z, q.w = quaternion_from_euler(*(float(v) for v in r["fix_attitude"]))
        return m


def sample_from_messages(imu=None, pressure=None, fix=None, full_pose: bool = False, sub_imu=()):
    """A SENSOR_SAMPLE record of a tick's messages (any of them None: not in the tick); ``sub_imu``: the
    IMU messages between the last tick and this one, oldest first (an IMU faster than the tick)."""
    s = sensor_sample()
    r = s[0]
    n = min(len(sub_imu), len(r["sub_stamp_ns"]))
    r["n_sub"] = n
    for j, m in enumerate(sub_imu[:n]):
        w, a = m.angular_velocity, m.linear_acceleration
        r["sub_stamp_ns"][j] = ns_from_stamp(m.header.stamp)
        r["sub_gyro"][j] = (w.x, w.y, w.z)
        r["sub_accel"][j] = (a.x, a.y, a.z)
    if imu is not None:
        r["imu"] = 1
        w, a = imu.angular_velocity, imu.linear_acceleration
        r["gyro"][:] = (w.x, w.y, w.z)
        r["accel"][:] = (a.x, a.y, a.z)
    if pressure is not None:
        r["has_pressure"] = 1
        r["pressure"] = pressure.fluid_pressure
    if fix is not None:
        p, q = fix.pose.pose.position, fix.pose.pose.orientation
        r["fix"] = 1
        r["fix_full"] = 1 if full_pose else 0
        r["fix_stamp_ns"] = ns_from_stamp(fix.header.stamp)
        r["fix_position"][:] = (p.x, p.y, p.z)
        r["fix_attitude"][:] = euler_from_quaternion(q.x, q.y, q.z, q.w)
    return s


__all__ = ["sensing_parameters", "profile_from_params", "SensorMessages", "sample_from_messages", "UNKNOWN"]
