"""Simulator node: integrates the core model and publishes odometry, applied torques and /clock.

Topics, parameters, modes and formats in full: docs/modules.md#simulator-node.
"""
from __future__ import annotations

import json
import math
import time

import numpy as np
from geometry_msgs.msg import PoseStamped, PoseWithCovarianceStamped, TransformStamped, Vector3Stamped
from nav_msgs.msg import Odometry
from rclpy.clock import Clock, ClockType
from rclpy.node import Node
from rosgraph_msgs.msg import Clock as ClockMsg
from sensor_msgs.msg import FluidPressure, Imu
from tf2_msgs.msg import TFMessage
from visualization_msgs.msg import Marker, MarkerArray

from hippo_control_msgs.msg import ActuatorControls
from hippo_msgs.msg import MotorCommands

from hippo_core.actuators import SATURATION_MODES
from hippo_core.conventions import quaternion_from_euler, values_from_state
from hippo_core import frames_viz as fv
from hippo_core.currents import DEFAULT_CURRENT_MAX, current_vector, current_walk
from hippo_core.disturbance import INJECTIONS
from hippo_core.integrators import sample_time
from hippo_core.design import noise_sigmas
from hippo_core.params import load_vehicle, mismatched, vehicle_file_problem
from hippo_core.plant import Plant
from hippo_core.thrusters import load_thrusters
from hippo_ros.cdr import CdrError, ClockWriter, MotorCommandsWriter, OdometryWriter, read_motor_commands
from hippo_msgs.msg import SensorTick
from hippo_ros.sensors import SensorMessages, profile_from_params, sensing_parameters
from hippo_ros.common import (LATCHED, LAZY_PUBLISHERS, PUBLISHED, RELIABLE, ParameterSpec, declare_parameters,
                              ns_from_stamp, reason_of, run_node, stamp_from_ns, wanted)


def _set_pose(pose, x):
    """geometry_msgs/Pose of the state x: position (NED) and the quaternion of (φ, θ, ψ)."""
    pose.position.x, pose.position.y, pose.position.z = float(x[0]), float(x[1]), float(x[2])
    qx, qy, qz, qw = quaternion_from_euler(x[3], x[4], x[5])
    pose.orientation.x, pose.orientation.y, pose.orientation.z, pose.orientation.w = qx, qy, qz, qw


def _check_state(v):
    if len(v) != 12:
        return f"'initial_state' needs 12 values (x y z phi theta psi u v w p q r), got {len(v)}"
    if abs(v[4]) >= math.pi / 2:
        return "'initial_state' pitch must satisfy |theta| < pi/2 (Euler singularity)"
    return None


PARAMS = [
    ParameterSpec("mode", "lockstep", "lockstep: advance only when the tick's command arrived; realtime: wall-clock paced",
                  choices=("lockstep", "realtime"), read_only=True),
    ParameterSpec("control_period", 0.01, "control period Ts: one tick of odometry and command", low=1e-4, high=1.0,
                  read_only=True, unit="s"),
    ParameterSpec("physics_step", 1e-3, "largest RK4 plant substep within a control period", low=1e-6, high=0.1,
                  read_only=True, unit="s"),
    ParameterSpec("duration", 100.0, "sim time after which the node exits cleanly (0: run until stopped)",
                  low=0.0, high=1e6, read_only=True, unit="s"),
    ParameterSpec("initial_state", [0.0] * 12, "x(0) = [x y z phi theta psi u v w p q r] (NED m, rad, body m/s, rad/s)",
                  length=12, validate=_check_state, read_only=True),
    ParameterSpec("disturbance", False, "apply the paper's disturbance d(t) (model-spec §5)"),
    ParameterSpec("disturbance_scale", 1.0, "factor on d(t)", low=0.0, high=100.0),
    ParameterSpec("disturbance_injection", "acceleration", "d as an acceleration on v (authors' model) or as a force",
                  choices=tuple(INJECTIONS), read_only=True),
    ParameterSpec("saturation", "clip", "actuator saturation: per-motor clip (paper) or direction-preserving scale",
                  choices=tuple(SATURATION_MODES), read_only=True),
    ParameterSpec("vehicle_file", "", "vehicle parameter YAML ('' = the paper's HippoCampus; or a bundled name: hippo3)", validate=vehicle_file_problem,
                  read_only=True),
    ParameterSpec("real_time_factor", 1.0, "realtime mode: sim seconds per wall second", low=0.01, high=1000.0,
                  read_only=True),
    ParameterSpec("future_tolerance", 3, "a motor command stamped more than this many control periods ahead of "
                  "the simulation time is rejected (counted, warned about, never applied): a controller on another "
                  "clock, or a stamp that lies", low=0, high=100000, read_only=True),
    ParameterSpec("command_timeout", 0.1, "realtime mode: older commands are replaced by zero torque", low=1e-3,
                  high=10.0, unit="s (wall)"),
    ParameterSpec("retransmit_timeout", 0.5, "lockstep: re-publish the tick when its command is this late",
                  low=0.01, high=60.0, unit="s (wall)"),
    ParameterSpec("start_timeout", 60.0, "lockstep: give up when no controller appears within this time",
                  low=0.1, high=3600.0, unit="s (wall)"),
    ParameterSpec("odometry_noise", "none", "noise of the published odometry (the true state goes to "
                  "ground_truth/odometry): none, good, tank, harsh or 'sp,sa_deg,sv,sr_deg' (m, deg, m/s, deg/s; "
                  "white Gaussian per component, seeded)", read_only=True, validate=reason_of(noise_sigmas)),
    ParameterSpec("odometry_bias_walk", [0.0, 0.0, 0.0, 0.0], "random-walk biases of the odometry: sigma per "
                  "sqrt(s) of position, attitude, linear velocity, angular rate (m, rad, m/s, rad/s)", length=4,
                  low=0.0, high=10.0, read_only=True),
    ParameterSpec("motor_lag", [0.0, 0.0], "the motors' first-order lag: spin-up and spin-down time constants "
                  "(0: instant)", length=2, low=0.0, high=10.0, unit="s", read_only=True),
    ParameterSpec("mismatch", 0.0, "model mismatch: seeded random factors on the plant's parameters (mass, inertia, "
                  "added mass x U(1-F,1+F), damping x U(1-1.5F,1+1.5F), restoring moment x U(1-F,1+F))", low=0.0,
                  high=0.59, read_only=True),
    ParameterSpec("seed", 0, "seed of the odometry noise and of the mismatch draw", low=0, high=2 ** 31 - 1,
                  read_only=True),
    ParameterSpec("current", "", "the water's current (docs/currents.md): 'SPEED,HEADING_DEG[,ELEVATION_DEG]' (m/s; "
                  "heading the direction it flows toward, 0 north, 90 east; elevation + up); '': none", read_only=True,
                  validate=reason_of(current_vector)),
    ParameterSpec("current_walk", "", "a seeded first-order Gauss-Markov current about that mean: 'MU,SIGMA' (1/s: one "
                  "over the correlation time; m/s: the stationary sigma per component); '': constant", read_only=True,
                  validate=reason_of(current_walk)),
    ParameterSpec("current_max", DEFAULT_CURRENT_MAX, "bound on the current's speed", low=0.0, low_exclusive=True,
                  high=10.0, unit="m/s", read_only=True),
    ParameterSpec("thrusters", "ideal", "how a command becomes thrust (docs/hippocampus.md §7): ideal (the thrust "
                  "is the command), hippocampus (the stack's quadratic curve scaled to the motor limit, its dead band, "
                  "reverse at 0.78, a 50 ms rotor lag, a 110 ms transport delay added to command_delay_ticks) or a "
                  "YAML file of the profile's fields", read_only=True, validate=reason_of(load_thrusters)),
    ParameterSpec("command_input", "motor_commands", "the command the simulator follows: motor_commands "
                  "(hippo_msgs/MotorCommands, motor units) or thruster_command (the HippoCampus stack's "
                  "hippo_control_msgs/ActuatorControls, channels 0-3 in [-1, 1], times the motor limit, through "
                  "the thrusters; docs/hippocampus.md §8)", choices=("motor_commands", "thruster_command"),
                  read_only=True),
    ParameterSpec("command_delay_ticks", 0, "a command acts this many control periods after its tick "
                  "(zero torque until then): command latency, deterministic in lockstep", low=0, high=100,
                  read_only=True),
    ParameterSpec("wait_for_recorder", False, "lockstep: start only when the node 'recorder' subscribes to "
                  "'motor_torques' (it does so last, after its other topics matched), keep at most "
                  "recorder_window ticks ahead of what it has written, and end only when it has the last tick",
                  read_only=True),
    ParameterSpec("recorder_window", 50, "lockstep with wait_for_recorder: publish tick k only when the recorder "
                  "reports (recorder_progress) every topic written up to tick k - window; below the publishers' "
                  "history of 100, so a recorder that falls behind slows the run instead of losing messages "
                  "(0: never wait)", low=0, high=90, read_only=True),
    ParameterSpec("recorder_timeout", 30.0, "lockstep with wait_for_recorder: at the end, wait this long for the "
                  "recorder to report the last tick before giving up (the bag may then miss the end)",
                  low=0.0, high=3600.0, unit="s (wall)", read_only=True),
    ParameterSpec("summary_file", "", "write the run summary (JSON) here at the end ('' = log only)", read_only=True),
    ParameterSpec("visualization_rate", 20.0, "rate of pose, /tf and markers (the true state; ticks at t_k "
                  "passing a multiple of 1/rate, tick 0 included; 0: off)", low=0.0, high=1e4, unit="Hz of sim time"),
    LAZY_PUBLISHERS,
    ParameterSpec("frame_prefix", "", "prefix of the body frame <prefix>/base_link_frd ('': the node's namespace "
                  "without its leading slash, none in '/'; '/': no prefix)", read_only=True,
                  validate=fv.frame_prefix_problem),
] + sensing_parameters()


def _static_world_transform() -> TFMessage:
    """/tf_static: map (ENU) → map_ned, a pure rotation (``hippo_core.frames_viz.Q_ENU_NED``)."""
    t = TransformStamped()
    t.header.frame_id = fv.MAP_ENU
    t.child_frame_id = fv.WORLD_NED
    r = t.transform.rotation
    r.x, r.y, r.z, r.w = fv.Q_ENU_NED
    return TFMessage(transforms=[t])


def _hull_markers(body: str) -> MarkerArray:
    """The hull (a cylinder along body x, ``frames_viz.hull_scale``) and an arrow at its nose, in the
    body frame, frame-locked (they move with the transform); the stamp is set per publication."""
    hull = Marker()
    hull.header.frame_id = body
    hull.ns, hull.id, hull.type, hull.action = "hull", 0, Marker.CYLINDER, Marker.ADD
    hull.pose.orientation.x, hull.pose.orientation.y, hull.pose.orientation.z, hull.pose.orientation.w = \
        fv.Q_HULL_IN_BODY
    hull.scale.x, hull.scale.y, hull.scale.z = fv.hull_scale()
    hull.color.r, hull.color.g, hull.color.b, hull.color.a = 1.0, 0.85, 0.0, 0.9
    hull.frame_locked = True
    nose = Marker()
    nose.header.frame_id = body
    nose.ns, nose.id, nose.type, nose.action = "hull", 1, Marker.ARROW, Marker.ADD
    nose.pose.position.x = 0.5 * fv.HULL_LENGTH
    nose.pose.orientation.w = 1.0
    nose.scale.x, nose.scale.y, nose.scale.z = 0.15, 0.02, 0.02      # length, shaft and head diameter
    nose.color.r, nose.color.g, nose.color.b, nose.color.a = 1.0, 0.2, 0.1, 1.0
    nose.frame_locked = True
    return MarkerArray(markers=[hull, nose])


class SimulatorNode(Node):
    def __init__(self, **kwargs):
        super().__init__("simulator", **kwargs)
        p = declare_parameters(self, PARAMS, apply=self._apply)
        self._mode = p["mode"]
        self._dist_on = bool(p["disturbance"])
        self._dist_scale = float(p["disturbance_scale"])
        vehicle = mismatched(load_vehicle(p["vehicle_file"] or None), p["mismatch"], p["seed"])
        self.sensing = profile_from_params(p)
        self._sensed = not self.sensing.ideal
        self.plant = Plant(p["control_period"], vehicle=vehicle, x0=p["initial_state"],
                           max_substep=p["physics_step"], disturbance_scale=self._dist_scale if self._dist_on else 0.0,
                           injection=p["disturbance_injection"], saturation=p["saturation"],
                           delay_ticks=int(p["command_delay_ticks"]), motor_lag=tuple(p["motor_lag"]),
                           noise=p["odometry_noise"], bias_walk=tuple(p["odometry_bias_walk"]), seed=int(p["seed"]),
                           sensing=self.sensing, current=p["current"], current_walk=p["current_walk"],
                           current_max=float(p["current_max"]), thrusters=p["thrusters"])
        self._current_on = bool(p["current"].strip() or p["current_walk"].strip())
        sp, sa, sv, sr = (float(v) for v in self.plant.noise_sigma)
        self._pose_cov = np.diag([sp * sp] * 3 + [sa * sa] * 3).reshape(-1)   # 0: ground truth (no noise)
        self._twist_cov = np.diag([sv * sv] * 3 + [sr * sr] * 3).reshape(-1)
        self._measured = (-1, None)     # (tick, measured state): one draw per tick, retransmissions reuse it
        self._sample = (-1, None)       # (tick, sensor samples): the same for the sensors
        self._period_ns = self.plant.period_ns
        self._future_ns = int(p["future_tolerance"]) * self._period_ns
        self._Ts = self._period_ns / 1e9
        self._n_ticks = int(round(p["duration"] / self._Ts)) if p["duration"] > 0 else None
        self._rtf = float(p["real_time_factor"])
        self._cmd_timeout = float(p["command_timeout"])
        self._retransmit = float(p["retransmit_timeout"])
        self._start_timeout = float(p["start_timeout"])
        self._summary_file = p["summary_file"]
        self._wait_for_recorder = bool(p["wait_for_recorder"]) and self._mode == "lockstep"
        self._rec_window = int(p["recorder_window"])
        self._rec_timeout = float(p["recorder_timeout"])
        self._rec_progress_ns = -1      # every topic written up to this stamp (the recorder says)
        self._held = False              # the current tick waits for the recorder
        self._ending_since = None       # the last tick went out; waiting for the recorder to have it
        self.recorder_waits = 0
        self._rec_said = -1e9

        self._prefix = fv.frame_prefix(self.get_namespace(), p["frame_prefix"])
        self.body_frame = fv.body_frame(self._prefix)
        self._vis_ns = fv.visualization_period_ns(float(p["visualization_rate"]))
        self._vis_k = -1                 # the last tick whose visualisation went out (once per tick)
        self.visualizations = 0

        self.k = 0
        self.done = False
        self.exit_code = 0
        self.rejected_commands = 0
        self.future_commands = 0
        self.zero_torque_ticks = 0
        self.retransmissions = 0
        self.interrupted = False
        self._latest_cmd = None          # (torque (4,), wall time received) for realtime
        self._stale_warned = False
        self._started = False
        self._t_wall0 = None
        self._t_wall_end = None
        self._t_created = time.monotonic()
        self._wait_since = None
        self._pending_applied = None

        self._pub_odom = self.create_publisher(Odometry, "odometry", PUBLISHED)
        self._pub_truth = self.create_publisher(Odometry, "ground_truth/odometry", PUBLISHED)
        self._pub_torque = self.create_publisher(MotorCommands, "motor_torques", PUBLISHED)
        self._pub_clock = self.create_publisher(ClockMsg, "/clock", PUBLISHED)
        self._pub_pose = self.create_publisher(PoseStamped, "pose", PUBLISHED)
        self._pub_tf = self.create_publisher(TFMessage, "/tf", PUBLISHED)
        self._pub_markers = self.create_publisher(MarkerArray, "markers", PUBLISHED)
        self._pub_tf_static = self.create_publisher(TFMessage, "/tf_static", LATCHED)
        self._pub_current = self.create_publisher(Vector3Stamped, "current", PUBLISHED) if self._current_on else None
        self._current_msg = Vector3Stamped()
        self._current_msg.header.frame_id = fv.WORLD_NED
        self._pub_tf_static.publish(_static_world_transform())
        if self._sensed:                # the vehicle's senses instead of the odometry (docs/sensing.md §5)
            self._pub_imu = self.create_publisher(Imu, "imu", PUBLISHED)
            self._pub_pressure = self.create_publisher(FluidPressure, "pressure", PUBLISHED)
            self._pub_fix = self.create_publisher(PoseWithCovarianceStamped, "vision_pose", PUBLISHED)
            self._pub_sensor_tick = self.create_publisher(SensorTick, "sensor_tick", PUBLISHED)
            self._sensor_msgs = SensorMessages(self.sensing, fv.WORLD_NED, self.body_frame)
            self._sensor_tick = SensorTick()
        # the tick's messages written as CDR bytes (hippo_ros.cdr; docs/reliability.md §4)
        self._odom_w = OdometryWriter(fv.WORLD_NED, self.body_frame, self._pose_cov, self._twist_cov)
        self._truth_w = OdometryWriter(fv.WORLD_NED, self.body_frame)
        self._clock_w = ClockWriter()
        self._torque_w = MotorCommandsWriter()
        # ground truth, applied torques and the visualisation go out only while somebody subscribes
        # (hippo_ros.common.wanted, lazy_publishers): a plain lockstep run needs /clock and odometry only
        self._lazy = bool(p["lazy_publishers"])
        self._pose_msg = PoseStamped()
        self._pose_msg.header.frame_id = fv.WORLD_NED
        self._tf_msg = TFMessage(transforms=[TransformStamped()])
        self._tf_msg.transforms[0].header.frame_id = fv.WORLD_NED
        self._tf_msg.transforms[0].child_frame_id = self.body_frame
        self._markers = _hull_markers(self.body_frame)
        self._command_input = p["command_input"]
        if self._command_input == "thruster_command":
            self._limit = float(self.plant.vehicle.motor_limit)
            self._sub_cmd = self.create_subscription(ActuatorControls, "thruster_command", self._on_thruster_command,
                                                     RELIABLE)
        else:
            self._sub_cmd = self.create_subscription(MotorCommands, "motor_commands", self._on_command, RELIABLE,
                                                     raw=True)
        if self._wait_for_recorder:
            self.create_subscription(ClockMsg, "recorder_progress", self._on_recorder_progress, RELIABLE)
        steady = Clock(clock_type=ClockType.STEADY_TIME)
        if self._mode == "lockstep":
            self._timer = self.create_timer(0.01, self._lockstep_watchdog, clock=steady)
        else:
            self._timer = self.create_timer(self._Ts / self._rtf, self._realtime_tick, clock=steady)
        self.get_logger().info(
            f"{self._mode} simulation: Ts = {self._Ts:g} s, {self.plant.n_sub} RK4 substeps, "
            f"duration = {p['duration']:g} s, disturbance {'on' if self._dist_on else 'off'}")

    # ---- parameters ------------------------------------------------------------------------
    def _apply(self, changes):
        """Run-time changes (validated by the specs): disturbance on/off and scale, the timeouts."""
        if "disturbance" in changes:
            self._dist_on = bool(changes["disturbance"])
        if "disturbance_scale" in changes:
            self._dist_scale = float(changes["disturbance_scale"])
        self.plant.set_disturbance(self._dist_scale if self._dist_on else 0.0)
        if "command_timeout" in changes:
            self._cmd_timeout = float(changes["command_timeout"])
        if "retransmit_timeout" in changes:
            self._retransmit = float(changes["retransmit_timeout"])
        if "visualization_rate" in changes:
            self._vis_ns = fv.visualization_period_ns(float(changes["visualization_rate"]))
        if "lazy_publishers" in changes:
            self._lazy = bool(changes["lazy_publishers"])

    # ---- publishing ------------------------------------------------------------------------
    @property
    def t(self) -> float:
        return sample_time(self.k, self._period_ns)

    @property
    def x(self) -> np.ndarray:
        return self.plant.x

    @property
    def started(self) -> bool:
        """The first tick has gone out."""
        return self._started

    @property
    def period_ns(self) -> int:
        return self._period_ns

    def _publish_clock(self):
        ns = self.k * self._period_ns
        self._pub_clock.publish(self._clock_w.pack(ns))

    def _publish_tick(self, clock=True):
        ns = self.k * self._period_ns
        if clock:
            self._publish_clock()
        if self._sensed:
            self._publish_sensors(ns)
        else:
            if self._measured[0] != self.k:
                self._measured = (self.k, self.plant.measure(ns))
            self._pub_odom.publish(self._odom_w.pack(ns, values_from_state(self._measured[1])))
        self._wait_since = time.monotonic()
        if wanted(self._pub_truth, self._lazy):
            self._pub_truth.publish(self._truth_w.pack(ns, values_from_state(self.x)))
        self._publish_applied()
        if self._vis_k != self.k and fv.visualization_due(self.k, self._period_ns, self._vis_ns):
            self._vis_k = self.k            # once per tick: a retransmitted tick does not repeat it
            self._publish_visualization(stamp_from_ns(ns))

    def _publish_sensors(self, ns):
        """The samples of tick k (drawn once; a retransmitted tick repeats them): the fix delivered now,
        the pressure, the IMU, then the tick's SensorTick saying how many of each."""
        if self._sample[0] != self.k:
            self._sample = (self.k, self.plant.sense(ns)[0].copy())
        r = self._sample[1]
        m = self._sensor_msgs
        if r["fix"]:
            self._pub_fix.publish(m.fix_msg(r))
        if r["has_pressure"]:
            self._pub_pressure.publish(m.pressure_msg(r, ns))
        for j in range(int(r["n_sub"])):            # an IMU faster than the tick: the samples since the last
            self._pub_imu.publish(m.imu_msg(r, ns, j))
        if r["imu"]:
            self._pub_imu.publish(m.imu_msg(r, ns))
        t = self._sensor_tick
        t.header.stamp = stamp_from_ns(ns)
        t.imu, t.pressure, t.fixes = int(r["imu"]) + int(r["n_sub"]), int(r["has_pressure"]), int(r["fix"])
        self._pub_sensor_tick.publish(t)

    def _publish_visualization(self, stamp):
        """pose, /tf and markers of the true state x(t_k) (after the odometry: off the critical path),
        each only while somebody subscribes."""
        if not (wanted(self._pub_pose, self._lazy) or wanted(self._pub_tf, self._lazy) or wanted(self._pub_markers, self._lazy)):
            return
        pose = self._pose_msg
        pose.header.stamp = stamp
        _set_pose(pose.pose, self.x)
        if wanted(self._pub_pose, self._lazy):
            self._pub_pose.publish(pose)
        tf = self._tf_msg.transforms[0]
        tf.header.stamp = stamp
        p, q = pose.pose.position, pose.pose.orientation
        tr, rot = tf.transform.translation, tf.transform.rotation
        tr.x, tr.y, tr.z = p.x, p.y, p.z
        rot.x, rot.y, rot.z, rot.w = q.x, q.y, q.z, q.w
        if wanted(self._pub_tf, self._lazy):
            self._pub_tf.publish(self._tf_msg)
        if wanted(self._pub_markers, self._lazy):
            for m in self._markers.markers:
                m.header.stamp = stamp
            self._pub_markers.publish(self._markers)
        self.visualizations += 1

    def _publish_applied(self):
        """The applied (saturated) torques of the tick just integrated, stamped with that tick."""
        if self._pending_applied is None:
            return
        k, torque_sat = self._pending_applied
        self._pending_applied = None
        if self._pub_current is not None and wanted(self._pub_current, self._lazy):
            m = self._current_msg                 # the current that acted over the tick (ground truth, NED)
            m.header.stamp = stamp_from_ns(k * self._period_ns)
            m.vector.x, m.vector.y, m.vector.z = (float(v) for v in self.plant.current)
            self._pub_current.publish(m)
        if not wanted(self._pub_torque, self._lazy):
            return
        self._pub_torque.publish(self._torque_w.pack(k * self._period_ns, torque_sat))

    # ---- commands --------------------------------------------------------------------------
    def _valid_torque(self, vals):
        if len(vals) != 4:
            return None, f"expected 4 motor torques, got {len(vals)}"
        if not all(math.isfinite(v) for v in vals):
            return None, f"non-finite motor torque in {vals}"
        return np.array(vals, dtype=float), None

    def _reject(self, reason, stamp_ns):
        self.rejected_commands += 1
        self.get_logger().warning(f"rejected motor command stamped {stamp_ns / 1e9:.4f} s: {reason} "
                                  f"({self.rejected_commands} rejected so far); it is not applied",
                                  throttle_duration_sec=1.0)

    def _on_thruster_command(self, msg):
        """The stack's ActuatorControls: channels 0-3 (HIPPO_PORT_TOP, STARBOARD_TOP, STARBOARD_BOT, PORT_BOT:
        the model's motors 1-4) in [−1, 1], as commands of ±the motor limit; out of range or not finite:
        rejected with the reason and counted, as a bad motor command."""
        ns = msg.header.stamp.sec * 1_000_000_000 + msg.header.stamp.nanosec
        u = [float(v) for v in msg.control[:4]]
        if all(math.isfinite(v) for v in u) and any(abs(v) > 1.0 for v in u):
            self._reject(f"thruster command {u} outside [-1, 1]", ns)
            return self._command_values(ns, [math.nan] * 4, counted=True)
        return self._command_values(ns, [v * self._limit for v in u])

    def _on_command(self, data):
        try:
            ns, vals = read_motor_commands(data)
        except CdrError as exc:
            self.rejected_commands += 1
            self.get_logger().warning(f"rejected a motor command that cannot be read ({exc})", throttle_duration_sec=1.0)
            return
        self._command_values(ns, vals)

    def _command_values(self, ns, vals, counted=False):
        """A command of tick ns (motor units): rejected when ahead of time or not valid (``counted``: its
        rejection was counted already), else applied (lockstep: the tick's; realtime: held)."""
        if self._started and ns > self.k * self._period_ns + self._future_ns:
            self.future_commands += 1
            self._reject(f"more than future_tolerance = {self._future_ns // self._period_ns} periods ahead of "
                         f"the simulation time t = {self.t:.4f} s", ns)
            return
        torque, reason = self._valid_torque(vals)
        if self._mode == "realtime":
            if reason and not counted:
                self._reject(reason, ns)
            elif not reason:
                self._latest_cmd = (torque, time.monotonic())
            return
        if reason and not counted:
            self._reject(reason, ns)          # counted and warned about whatever its stamp
        if self.done or self._ending_since is not None or not self._started or ns != self.k * self._period_ns:
            return                    # a duplicate answer to a retransmitted tick, a late one, or the final state's
        if reason:
            torque = np.zeros(4)
            self.zero_torque_ticks += 1
        self._step(torque, clock_first=True)
        if self._ending_since is None and not self.done:
            self._publish_or_hold()

    # ---- the recorder's pace (lockstep, wait_for_recorder) -----------------------------------
    def _recorder_allows(self) -> bool:
        """Tick k may go out when the recorder has written every topic up to tick k − window: the
        publishers keep 100 messages, so nothing it has not taken yet can be overwritten."""
        if not self._wait_for_recorder or self._rec_window == 0:
            return True
        return (self.k - self._rec_window) * self._period_ns <= self._rec_progress_ns

    def _publish_or_hold(self):
        if self._recorder_allows():
            self._publish_tick(clock=False)
            return
        if not self._held:
            self.recorder_waits += 1
            now = time.monotonic()
            if now - self._rec_said >= 5.0:        # (rclpy's own throttle inspects the stack on every call)
                self._rec_said = now
                self.get_logger().info(f"waiting for the recorder (it has t <= {self._rec_progress_ns / 1e9:.2f} s, "
                                       f"tick t = {self.t:.2f} s; {self.recorder_waits} waits so far)")
        self._held = True
        self._wait_since = None              # no retransmission while the recorder holds the tick

    def _on_recorder_progress(self, msg):
        self._rec_progress_ns = max(self._rec_progress_ns, ns_from_stamp(msg.clock))
        if self._held and self._recorder_allows():
            self._held = False
            self._publish_tick(clock=False)
            if self._ending_since is not None:
                self._ending_since = time.monotonic()
        if self._ending_since is not None:
            self._try_finish()

    def _try_finish(self):
        """End once the recorder has every topic of the last tick (or after recorder_timeout)."""
        if self._held:
            return
        have_all = not self._wait_for_recorder or self._rec_progress_ns >= self.k * self._period_ns
        if have_all or time.monotonic() - self._ending_since > self._rec_timeout:
            if not have_all:
                self.get_logger().warning(f"the recorder did not report the last tick within "
                                          f"{self._rec_timeout:g} s: the bag may miss the end")
            self._finish()

    # ---- integration -----------------------------------------------------------------------
    def _step(self, torque, clock_first=False):
        """The plant step over [t_k, t_{k+1}) under the requested ``torque``, then advance k.

        With ``clock_first`` /clock = t_{k+1} goes out before the integration, so the reference
        computes its setpoint while the plant is integrated (the odometry follows).
        """
        t0_ns = self.k * self._period_ns
        self.k += 1
        last = self._n_ticks is not None and self.k >= self._n_ticks
        if clock_first and not last:
            self._publish_clock()
        finite = self.plant.step(t0_ns, torque)
        self._pending_applied = (self.k - 1, self.plant.applied)
        if not finite:
            self.get_logger().error(f"simulation diverged: non-finite state at t = {self.t:.4f} s "
                                    f"(x = {self.x.tolist()}); stopping without publishing it")
            self.exit_code = 1
            self._publish_applied()
            self._finish()
            return
        if last:
            self._ending_since = time.monotonic()
            if self._wait_for_recorder:
                self._publish_clock()
                self._publish_or_hold()   # the final state, so every recorder sees x(T)
                self._try_finish()
            else:
                self._publish_tick()
                self._finish()

    def _recorder_subscribed(self) -> bool:
        """The recorder (node 'recorder') subscribes to motor_torques last, after its other topics matched."""
        try:
            infos = self.get_subscriptions_info_by_topic(self._pub_torque.topic_name)
        except Exception:  # noqa: BLE001 - graph not ready yet
            return False
        return any(i.node_name == "recorder" for i in infos)

    def _lockstep_watchdog(self):
        if self.done:
            return
        now = time.monotonic()
        if not self._started:
            recorder_ok = not self._wait_for_recorder or self._recorder_subscribed()
            reader = self._pub_sensor_tick if self._sensed else self._pub_odom     # the estimator, or the controller
            if reader.get_subscription_count() >= 1 and self._sub_cmd.get_publisher_count() >= 1 and recorder_ok:
                self._started = True
                self._t_wall0 = now
                self._publish_tick()
            elif now - self._t_created > self._start_timeout:
                self.get_logger().error(f"no controller matched within {self._start_timeout:g} s "
                                        f"(need a subscriber of 'odometry' and a publisher of '{self._command_input}'"
                                        + (", and the recorder on 'motor_torques')" if self._wait_for_recorder else ")"))
                self.exit_code = 1
                self._finish()
            return
        if self._ending_since is not None:
            self._try_finish()
            return
        if self._wait_since is not None and now - self._wait_since > self._retransmit:
            self.retransmissions += 1
            self.get_logger().warning(f"no command for t = {self.t:.4f} s after {self._retransmit:g} s: "
                                      "publishing the tick again", throttle_duration_sec=5.0)
            self._publish_tick()

    def _realtime_tick(self):
        if self.done:
            return
        if not self._started:
            self._started = True
            self._t_wall0 = time.monotonic()
            self._publish_tick()
            return
        now = time.monotonic()
        torque = np.zeros(4)
        if self._latest_cmd is not None and now - self._latest_cmd[1] <= self._cmd_timeout:
            torque = self._latest_cmd[0]
            self._stale_warned = False
        else:
            self.zero_torque_ticks += 1
            if not self._stale_warned:
                self._stale_warned = True
                self.get_logger().warning(f"no motor command within {self._cmd_timeout:g} s at t = {self.t:.3f} s: "
                                          "applying zero torque")
        self._step(torque)
        if not self.done:
            self._publish_tick()

    # ---- end -------------------------------------------------------------------------------
    def summary(self) -> dict:
        end = self._t_wall_end if self._t_wall_end is not None else time.monotonic()
        wall = (end - self._t_wall0) if self._t_wall0 is not None else 0.0
        sim = self.t
        return {"sim_time_s": round(sim, 9), "wall_time_s": round(wall, 3),
                "real_time_factor": round(sim / wall, 2) if wall > 0 else None, "ticks": self.k,
                "rejected_commands": self.rejected_commands, "zero_torque_ticks": self.zero_torque_ticks,
                "retransmissions": self.retransmissions,
                "future_commands": self.future_commands, "recorder_waits": self.recorder_waits, "mode": self._mode,
                "diverged": self.exit_code != 0, "stopped_early": self.interrupted}

    def destroy_node(self):
        if not self.done:              # stopped from outside (Ctrl-C, SIGTERM): still leave a summary
            self.interrupted = True
            self._finish()
        super().destroy_node()

    def _finish(self):
        if self.done:
            return
        self.done = True
        self._t_wall_end = time.monotonic()
        self._timer.cancel()
        # the process may exit right after this: let every reader (a recorder behind, at its lower
        # priority) acknowledge the last messages first; 1 s in all, since a dead reader never acks
        from rclpy.duration import Duration

        deadline = time.monotonic() + 1.0
        for pub in (self._pub_odom, self._pub_truth, self._pub_clock, self._pub_torque, self._pub_pose, self._pub_tf,
                    self._pub_markers, self._pub_tf_static):
            left = deadline - time.monotonic()
            if left <= 0:
                break
            try:
                pub.wait_for_all_acked(Duration(seconds=left))
            except Exception:  # noqa: BLE001 - context already shut down
                pass
        s = self.summary()
        self.get_logger().info("run finished: " + json.dumps(s))
        if self._summary_file:
            with open(self._summary_file, "w") as fh:
                json.dump(s, fh)


def main(args=None):
    raise SystemExit(run_node(SimulatorNode, args))


if __name__ == "__main__":
    main()
