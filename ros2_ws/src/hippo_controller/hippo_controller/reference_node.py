"""Reference node: a trajectory of ``hippo_core.trajectories`` (default: the paper's infinity curve) on sim time.

``trajectory`` (NAME[:FILE]) and ``trajectory_params`` ("k=v,k=v") name the mission, as the headless
runner's --trajectory and --trajectory-param do (docs/trajectories.md); the infinity curve takes ax,
ay, z_rate, period. Its feasibility against the vehicle's limits is logged when it is loaded, with a
warning when it asks for more than the vehicle has.

On every /clock message it publishes ``setpoint`` (hippo_msgs/TrajectorySetpoint, stamped with that
clock time: position, analytic velocity and acceleration, world frame NED). With ``lookahead_ticks``
(default 1) it also publishes the setpoints of the next ticks right away (the period is inferred from
the last two clock messages; each stamp is published once), so in lockstep the controller finds
it waiting and the tick's critical path is odometry → controller → simulator only. A repeated clock (a
lockstep retransmission: its tick's command did not come) publishes that tick's setpoints again, so
a setpoint lost before the controller's subscription matched cannot stall a tick (issue 20). The whole curve is
published once as ``reference_path`` (nav_msgs/Path, transient local, so RViz and Foxglove get it
whenever they connect) and again after a parameter change. ``reference_marker``
(visualization_msgs/Marker, a sphere at the reference point of the clock's time) goes out at
``visualization_rate`` Hz of sim time (0: off), while somebody subscribes. Frames: ``map_ned`` (``hippo_core.frames_viz``;
the simulator publishes ``map`` (ENU) → ``map_ned`` on /tf_static). Parameters: ax, ay, z_rate, period
(paper: 4 m, 8 m, 0.1 m/s, 60 s), path_duration and path_step for the published curve.
"""
from __future__ import annotations

import numpy as np
from geometry_msgs.msg import PoseStamped
from nav_msgs.msg import Path
from rclpy.node import Node
from rosgraph_msgs.msg import Clock as ClockMsg
from visualization_msgs.msg import Marker

from hippo_msgs.msg import TrajectorySetpoint
from hippo_core import frames_viz as fv
from hippo_core.frames_viz import WORLD_NED as WORLD_FRAME
from hippo_ros.cdr import CdrError, SetpointWriter, read_clock
from hippo_ros.common import (LATCHED, LAZY_PUBLISHERS, PUBLISHED, RELIABLE, ParameterSpec, declare_parameters, run_node,
                              seconds_from_ns, stamp_from_ns, wanted)

from hippo_core.reference import PAPER_AX, PAPER_AY, PAPER_PERIOD, PAPER_Z_RATE
from hippo_core.trajectories import (Trajectory, TrajectoryError, build_trajectory, trajectory_from_path,
                                     trajectory_reference)

TRAJECTORY_PARAMS = ("trajectory", "trajectory_params", "ax", "ay", "z_rate", "period")


def trajectory_of(values) -> Trajectory:
    """The trajectory of a node's parameters (the reference node's and the controller's, which share the names)."""
    return build_trajectory(values["trajectory"], values["trajectory_params"],
                            (values["ax"], values["ay"], values["z_rate"], values["period"]))


TRAJECTORY_SPECS = [
    ParameterSpec("trajectory", "infinity", "the mission: NAME[:FILE] of hippo_core.trajectories (infinity, circle, "
                  "helix, lawnmower, waypoints:FILE; path: the nav_msgs/Path received on 'path', from its header "
                  "stamp; docs/trajectories.md)"),
    ParameterSpec("trajectory_params", "", "its parameters, 'k=v,k=v' (e.g. 'radius=3,speed=0.8'; infinity: ax, ay, "
                  "z_rate, period below)"),
]

PARAMS = TRAJECTORY_SPECS + [
    ParameterSpec("ax", PAPER_AX, "amplitude of x_ref = ax sin(4 pi t / period)", low=-100.0, high=100.0, unit="m"),
    ParameterSpec("ay", PAPER_AY, "amplitude of y_ref = ay sin(2 pi t / period)", low=-100.0, high=100.0, unit="m"),
    ParameterSpec("z_rate", PAPER_Z_RATE, "descent rate, z_ref = z_rate t", low=-10.0, high=10.0, unit="m/s"),
    ParameterSpec("period", PAPER_PERIOD, "period of the figure eight", low=0.0, low_exclusive=True, high=1e5, unit="s"),
    ParameterSpec("path_duration", 100.0, "time span of the published reference_path", low=0.0, low_exclusive=True,
                  high=1e5, unit="s"),
    ParameterSpec("path_step", 0.1, "time step between poses of reference_path", low=1e-3, high=100.0, unit="s"),
    ParameterSpec("tick_period", 0.0, "control period for the lookahead (0: inferred from the last two clock "
                  "messages, so nothing is published ahead of the first tick)", low=0.0, high=1.0, unit="s"),
    ParameterSpec("lookahead_ticks", 1, "also publish the setpoints of the next N ticks (clock period inferred "
                  "from the last two clock messages), so the controller never waits for them; a predicting "
                  "controller (predict_ticks) needs N >= its predict_ticks", low=0, high=100),
    ParameterSpec("visualization_rate", 20.0, "rate of reference_marker (on the clock messages whose time passes a "
                  "multiple of 1/rate, the first one included; 0: off)", low=0.0, high=1e4, unit="Hz of sim time"),
    LAZY_PUBLISHERS,
    ParameterSpec("marker_diameter", 0.1, "diameter of the reference_marker sphere", low=1e-3, high=100.0, unit="m"),
]


class ReferenceNode(Node):
    def __init__(self, **kwargs):
        super().__init__("reference", **kwargs)
        p = declare_parameters(self, PARAMS, validate=self._validate, apply=self._apply)
        self._p = dict(p)
        self._lazy = bool(p["lazy_publishers"])
        self._ref = trajectory_of(p)
        self._report()
        self._buf = np.empty(9)
        self.published = 0
        self._last_clock_ns = None
        self._ahead_ns = -1            # latest stamp already published
        self._pub_sp = self.create_publisher(TrajectorySetpoint, "setpoint", PUBLISHED)
        self._sp_writer = SetpointWriter(WORLD_FRAME)
        self._pub_path = self.create_publisher(Path, "reference_path", LATCHED)
        self._pub_marker = self.create_publisher(Marker, "reference_marker", PUBLISHED)
        self._vis_ns = fv.visualization_period_ns(float(p["visualization_rate"]))
        self._vis_last_ns = None       # clock time of the last reference_marker
        self.markers = 0
        self._marker = Marker()
        self._marker.header.frame_id = WORLD_FRAME
        self._marker.ns, self._marker.id, self._marker.type = "reference", 0, Marker.SPHERE
        self._marker.action = Marker.ADD
        self._marker.pose.orientation.w = 1.0
        self._marker.color.r, self._marker.color.g, self._marker.color.b, self._marker.color.a = 0.1, 0.9, 0.2, 0.9
        # raw: /clock read from its CDR bytes, setpoints written as such (hippo_ros.cdr, docs/reliability.md §4)
        self.create_subscription(ClockMsg, "/clock", self._on_clock, RELIABLE, raw=True)
        self.paths, self.rejected_paths = 0, 0
        self.create_subscription(Path, "path", self._on_path, RELIABLE)
        self._publish_path()

    @property
    def reference(self) -> Trajectory:
        """The trajectory in use (its parameters as set)."""
        return self._ref

    def _report(self):
        feas = self._ref.feasibility()
        log = self.get_logger()
        (log.info if feas.feasible else log.warning)(f"trajectory {self._ref.spec()}: {feas.report()}")

    @staticmethod
    def _validate(values):
        try:
            trajectory_of(values)
        except (TrajectoryError, ValueError, OSError) as exc:
            return str(exc)
        return None

    def _apply(self, changes):
        self._p.update(changes)
        p = self._p
        self._lazy = bool(p["lazy_publishers"])
        if changes.keys() & set(TRAJECTORY_PARAMS):
            self._ref = trajectory_of(p)
            self._report()
        if "visualization_rate" in changes:
            self._vis_ns = fv.visualization_period_ns(float(p["visualization_rate"]))
        if changes.keys() - {"visualization_rate", "marker_diameter", "lazy_publishers"}:
            self._publish_path()

    def _on_path(self, msg):
        """trajectory 'path': a received Path becomes the trajectory; a bad one is warned about and the
        last valid trajectory kept."""
        if self._p["trajectory"] != "path":
            return
        try:
            tr = trajectory_from_path(msg, self._p["trajectory_params"])
        except TrajectoryError as exc:
            self.rejected_paths += 1
            self.get_logger().warning(f"{exc}; the trajectory in use is kept")
            return
        self._ref = tr
        self.paths += 1
        self._report()
        self._publish_path()

    def _publish_path(self):
        path = Path()
        path.header.frame_id = WORLD_FRAME
        step, span = self._p["path_step"], self._p["path_duration"]
        t0 = float(self._ref.description[4]) if self._ref.name == "path" else 0.0   # a received Path's start
        for t in t0 + np.arange(0.0, span + 0.5 * step, step):
            pos, _, _ = self._ref.sample(t)
            ps = PoseStamped()
            ps.header.frame_id = WORLD_FRAME
            ps.header.stamp.sec = int(t)
            ps.header.stamp.nanosec = int(round((t - int(t)) * 1e9)) % 1_000_000_000
            ps.pose.position.x, ps.pose.position.y, ps.pose.position.z = (float(v) for v in pos)
            ps.pose.orientation.w = 1.0
            path.poses.append(ps)
        self._pub_path.publish(path)

    def _on_clock(self, data):
        try:
            ns = read_clock(data)
        except CdrError as exc:
            self.get_logger().warning(f"a /clock message that cannot be read ({exc}); ignored", throttle_duration_sec=1.0)
            return
        repeated = ns == self._last_clock_ns      # a lockstep retransmission: a setpoint may have been lost
        if ns > self._ahead_ns or ns < (self._last_clock_ns or 0) or repeated:
            self._publish_setpoint(ns)          # (a clock that goes back: a new run, start over)
            self._ahead_ns = max(ns, self._ahead_ns) if repeated else ns
        n = int(self._p["lookahead_ticks"])
        step = int(round(self._p["tick_period"] * 1e9))
        if step <= 0 and self._last_clock_ns is not None and ns > self._last_clock_ns:
            step = ns - self._last_clock_ns
        if n > 0 and step > 0:
            for j in range(1, n + 1):
                nxt = ns + j * step
                if nxt > self._ahead_ns or repeated:
                    self._publish_setpoint(nxt)
                    self._ahead_ns = max(nxt, self._ahead_ns)
        self._last_clock_ns = ns
        self._maybe_publish_marker(ns)

    def _maybe_publish_marker(self, ns):
        """reference_marker at the clock's time ns: the first clock, then whenever ns passes a multiple
        of the visualisation period (a clock that goes back: start over); only while somebody subscribes."""
        if not fv.passes_multiple(self._vis_last_ns, ns, self._vis_ns):
            return                               # (a repeated clock, as a retransmitted tick's, too)
        self._vis_last_ns = ns
        if not wanted(self._pub_marker, self._lazy):
            return
        pos, _, _ = self._ref.sample(seconds_from_ns(ns))
        m = self._marker
        m.header.stamp = stamp_from_ns(ns)
        m.pose.position.x, m.pose.position.y, m.pose.position.z = (float(v) for v in pos)
        d = float(self._p["marker_diameter"])
        m.scale.x = m.scale.y = m.scale.z = d
        self._pub_marker.publish(m)
        self.markers += 1

    def _publish_setpoint(self, ns):
        """The setpoint for stamp ``ns``: a pure function of the stamp, so publishing it ahead is exact."""
        trajectory_reference(seconds_from_ns(ns), self._ref.description, self._buf)
        self._pub_sp.publish(self._sp_writer.pack(ns, self._buf.tolist()))
        self.published += 1


def main(args=None):
    raise SystemExit(run_node(ReferenceNode, args))


if __name__ == "__main__":
    main()
