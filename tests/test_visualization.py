"""Something to look at (issue 13): pose, /tf, /tf_static and markers of the simulator, the reference
marker, namespaced frames, the NED/ENU static transform (against scipy's Rotation), the
visualisation rate, and the Foxglove layout (foxglove/hippo.json) checked against the suite's real
topics and message fields."""
import json
import math
import os
import re
import time

import numpy as np
import pytest
import rclpy
from scipy.spatial.transform import Rotation

from hippo_core import frames_viz as fv
from hippo_ros.common import LATCHED, RELIABLE, make_executor, ns_from_stamp
from ros_harness import Suite, close, domain_id, params

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
LAYOUT = os.path.join(ROOT, "foxglove", "hippo.json")
MSG_DIR = os.path.join(ROOT, "ros2_ws", "src", "hippo_msgs", "msg")


# ---- the pure part: frames, rotation, rate ---------------------------------------------------------

@pytest.mark.unit
def test_static_rotation_maps_ned_to_enu_as_scipy_says():
    rot = Rotation.from_quat(fv.Q_ENU_NED)                 # scipy: (x, y, z, w), as ROS
    assert np.allclose(rot.as_matrix(), fv.R_ENU_NED, atol=1e-12)
    assert abs(np.linalg.norm(fv.Q_ENU_NED) - 1.0) < 1e-12
    rng = np.random.default_rng(3)
    for p in rng.normal(size=(20, 3)) * 10:
        want = np.array([p[1], p[0], -p[2]])               # x_enu = y_ned, y_enu = x_ned, z_enu = -z_ned
        assert np.allclose(rot.apply(p), want, atol=1e-12)
        assert np.allclose(fv.enu_from_ned(p), want, atol=1e-12)
    # a body frame's orientation in NED, seen from map: yaw 0 (north) points along ENU +y,
    # pitch up (theta > 0 in FRD lifts the nose) points the nose to +z
    nose = (rot * Rotation.from_euler("ZYX", [0.0, 0.3, 0.0])).apply([1.0, 0.0, 0.0])
    assert nose[1] > 0.9 and nose[2] > 0.25


@pytest.mark.unit
def test_quaternion_from_matrix_agrees_with_scipy():
    for r in Rotation.random(200, random_state=7):
        q = np.array(fv.quaternion_from_matrix(r.as_matrix()))
        s = r.as_quat()
        assert min(np.max(np.abs(q - s)), np.max(np.abs(q + s))) < 1e-9 and q[3] >= 0
        assert np.allclose(fv.matrix_from_quaternion(*q), r.as_matrix(), atol=1e-12)
    with pytest.raises(ValueError):
        fv.quaternion_from_matrix(np.diag([1.0, 1.0, -1.0]))          # a reflection


@pytest.mark.unit
def test_hull_cylinder_lies_along_body_x():
    rot = Rotation.from_quat(fv.Q_HULL_IN_BODY)
    assert np.allclose(rot.apply([0.0, 0.0, 1.0]), [1.0, 0.0, 0.0], atol=1e-12)   # the cylinder axis (its z)
    d, d2, length = fv.hull_scale()
    assert d == d2 == fv.HULL_DIAMETER and length == fv.HULL_LENGTH
    # the assumed size is neutrally buoyant for the vehicle's mass (1.43 kg, water 1000 kg/m^3), within 10 %
    from hippo_core.params import load_vehicle

    volume = math.pi * (d / 2) ** 2 * length
    assert abs(volume * 1000.0 / load_vehicle().mass - 1.0) < 0.1


@pytest.mark.unit
@pytest.mark.parametrize("ns,override,prefix,frame", [
    ("/", "", "", "base_link_frd"), ("/a", "", "a", "a/base_link_frd"),
    ("/fleet/v2", "", "fleet/v2", "fleet/v2/base_link_frd"), ("/a", "hippo7", "hippo7", "hippo7/base_link_frd"),
    ("/a", "/", "", "base_link_frd"), ("/", "x/", "x", "x/base_link_frd")])
def test_frame_prefix(ns, override, prefix, frame):
    assert fv.frame_prefix(ns, override) == prefix and fv.body_frame(prefix) == frame


@pytest.mark.unit
def test_frame_prefix_parameter_is_checked():
    assert fv.frame_prefix_problem("") is None and fv.frame_prefix_problem("fleet/v2") is None
    assert "letters" in fv.frame_prefix_problem("a b") and "//" in fv.frame_prefix_problem("a//b")


@pytest.mark.unit
@pytest.mark.parametrize("tick_ns,rate", [(10_000_000, 20.0), (10_000_000, 30.0), (5_000_000, 7.0), (10_000_000, 100.0),
                                          (10_000_000, 250.0), (10_000_000, 0.0)])
def test_visualization_ticks(tick_ns, rate):
    vis = fv.visualization_period_ns(rate)
    n = 1000
    due = [k for k in range(n + 1) if fv.visualization_due(k, tick_ns, vis)]
    assert len(due) == fv.visualization_count(n, tick_ns, vis)
    if rate == 0:
        assert due == []
        return
    assert due[0] == 0
    expected = min(rate, 1e9 / tick_ns) * n * tick_ns / 1e9          # every tick at most
    assert abs(len(due) - expected) <= 1.0
    gaps = np.diff(due) * tick_ns
    assert np.all(gaps >= min(vis, tick_ns) - tick_ns) and np.all(gaps <= max(vis, tick_ns) + tick_ns)
    # the reference node's form (last due time, now) picks the same ticks
    last, again = None, []
    for k in range(n + 1):
        if fv.passes_multiple(last, k * tick_ns, vis):
            last = k * tick_ns
            again.append(k)
    assert again == due
    assert not fv.passes_multiple(0, 0, vis) and fv.passes_multiple(5 * tick_ns, 0, vis)    # repeated; a new run


# ---- in-process ROS: the simulator's and the reference's visualisation ------------------------------

class VisProbe:
    """Subscribes to the visualisation topics (relative ones in ``ns``) and keeps what arrives."""

    def __init__(self, ctx, ns="/", static=True):
        from geometry_msgs.msg import PoseStamped
        from nav_msgs.msg import Odometry
        from tf2_msgs.msg import TFMessage
        from visualization_msgs.msg import Marker, MarkerArray

        self.node = rclpy.create_node("vis_probe", namespace=ns, context=ctx)
        self.pose, self.tf, self.tf_static, self.markers, self.ref_marker, self.odom = [], [], [], [], [], []
        n = self.node
        n.create_subscription(PoseStamped, "pose", self.pose.append, RELIABLE)
        n.create_subscription(TFMessage, "/tf", self.tf.append, RELIABLE)
        n.create_subscription(MarkerArray, "markers", self.markers.append, RELIABLE)
        n.create_subscription(Marker, "reference_marker", self.ref_marker.append, RELIABLE)
        n.create_subscription(Odometry, "odometry", self.odom.append, RELIABLE)
        if static:
            self.subscribe_static()

    def subscribe_static(self):
        from tf2_msgs.msg import TFMessage

        self.node.create_subscription(TFMessage, "/tf_static", self.tf_static.append, LATCHED)


def _q(o):
    return np.array([o.x, o.y, o.z, o.w])


def _p(p):
    return np.array([p.x, p.y, p.z])


def test_simulator_and_reference_publish_visualization(suite_factory):
    """A 2 s lockstep run at 100 Hz with visualization_rate 30 Hz (no multiple of the tick): pose,
    /tf and markers on exactly the due ticks, each equal to the odometry of its stamp; one
    /tf_static; reference_marker at the setpoint of its stamp."""
    rate, duration = 30.0, 2.0
    s = suite_factory(sim={"duration": duration, "visualization_rate": rate}, ctl={"control_law": "passive"},
                      ref={"visualization_rate": rate})
    probe = VisProbe(s.ctx, static=False)
    s.add(probe.node)
    s.run_to_end()
    n_ticks = int(round(duration / 0.01))
    vis = fv.visualization_period_ns(rate)
    due_ns = [k * 10_000_000 for k in range(n_ticks + 1) if fv.visualization_due(k, 10_000_000, vis)]
    assert len(due_ns) == fv.visualization_count(n_ticks, 10_000_000, vis) == 61
    s.spin_until(lambda: len(probe.pose) >= 61 and len(probe.tf) >= 61 and len(probe.markers) >= 61
                 and len(probe.ref_marker) >= 61 and len(probe.odom) >= n_ticks + 1, timeout=30.0,
                 what=lambda: f"visualisation ({len(probe.pose)} poses, {len(probe.tf)} tf, {len(probe.markers)} "
                              f"markers, {len(probe.ref_marker)} reference markers)")
    # the static transform: latched, so a subscriber that comes after its only publication still gets it
    probe.subscribe_static()
    s.spin_until(lambda: len(probe.tf_static) >= 1, timeout=10.0, what="/tf_static")
    s.executor.spin_once(timeout_sec=0.2)          # (anything else would arrive now: none may)
    assert len(probe.tf_static) == 1
    assert s.sim.visualizations == 61 and s.ref.markers == 61

    odom = {ns_from_stamp(m.header.stamp): m for m in probe.odom}
    assert [ns_from_stamp(m.header.stamp) for m in probe.pose] == due_ns
    for m in probe.odom:
        assert (m.header.frame_id, m.child_frame_id) == ("map_ned", "base_link_frd")
    for pose in probe.pose:
        o = odom[ns_from_stamp(pose.header.stamp)].pose.pose
        assert pose.header.frame_id == "map_ned"
        assert np.array_equal(_p(pose.pose.position), _p(o.position)) and np.array_equal(_q(pose.pose.orientation),
                                                                                          _q(o.orientation))
    moved = _p(probe.pose[-1].pose.position) - _p(probe.pose[0].pose.position)
    assert np.linalg.norm(moved) > 0.05                                    # a real trajectory, not zeros
    for msg, pose in zip(probe.tf, probe.pose):
        (t,) = msg.transforms
        assert (t.header.frame_id, t.child_frame_id) == ("map_ned", "base_link_frd")
        assert t.header.stamp == pose.header.stamp
        assert np.array_equal(_p(t.transform.translation), _p(pose.pose.position))
        assert np.array_equal(_q(t.transform.rotation), _q(pose.pose.orientation))
    for arr, pose in zip(probe.markers, probe.pose):
        hull = arr.markers[0]
        assert all(m.header.frame_id == "base_link_frd" and m.frame_locked and m.header.stamp == pose.header.stamp
                   for m in arr.markers)
        assert hull.type == hull.CYLINDER and (hull.scale.x, hull.scale.y, hull.scale.z) == fv.hull_scale()
        assert np.allclose(Rotation.from_quat(_q(hull.pose.orientation)).apply([0, 0, 1]), [1, 0, 0])

    # /tf_static: map (ENU) -> map_ned; the vehicle's last position in map is its NED one turned
    (st,) = probe.tf_static[0].transforms
    assert (st.header.frame_id, st.child_frame_id) == ("map", "map_ned")
    assert np.array_equal(_p(st.transform.translation), np.zeros(3))
    rot = Rotation.from_quat(_q(st.transform.rotation))
    p_ned = _p(probe.pose[-1].pose.position)
    assert np.allclose(rot.apply(p_ned), [p_ned[1], p_ned[0], -p_ned[2]], atol=1e-12)
    assert np.allclose(rot.apply([1.0, 2.0, 3.0]), [2.0, 1.0, -3.0], atol=1e-12)

    # reference_marker: a sphere in map_ned at the setpoint of its stamp, on the due clock times
    setpoints = dict(s.probe.setpoints)
    assert [ns_from_stamp(m.header.stamp) for m in probe.ref_marker] == due_ns
    for m in probe.ref_marker:
        assert m.header.frame_id == "map_ned" and m.type == m.SPHERE and m.scale.x > 0
        assert np.array_equal(_p(m.pose.position), np.array(setpoints[ns_from_stamp(m.header.stamp)]))
    assert np.linalg.norm(_p(probe.ref_marker[-1].pose.position)) > 1.0       # the figure eight, not the origin


def test_pose_is_the_true_state_with_noisy_odometry(suite_factory):
    """With odometry noise the visualisation shows the vehicle where it is: the pose equals
    ground_truth/odometry at its stamp, not the noisy odometry."""
    from nav_msgs.msg import Odometry

    s = suite_factory(sim={"duration": 0.5, "odometry_noise": "good"}, ctl={"control_law": "passive"})
    probe = VisProbe(s.ctx, static=False)
    truth = []
    probe.node.create_subscription(Odometry, "ground_truth/odometry", truth.append, RELIABLE)
    s.add(probe.node)
    s.run_to_end()
    s.spin_until(lambda: len(probe.pose) >= 11 and len(truth) >= 51 and len(probe.odom) >= 51, timeout=10.0,
                 what="pose, ground truth and odometry")
    true_at = {ns_from_stamp(m.header.stamp): m.pose.pose for m in truth}
    noisy_at = {ns_from_stamp(m.header.stamp): m.pose.pose for m in probe.odom}
    assert len(probe.pose) == 11
    for pose in probe.pose:
        ns = ns_from_stamp(pose.header.stamp)
        assert np.array_equal(_p(pose.pose.position), _p(true_at[ns].position))
        assert np.array_equal(_q(pose.pose.orientation), _q(true_at[ns].orientation))
        assert not np.array_equal(_p(pose.pose.position), _p(noisy_at[ns].position))


def test_visualization_off_and_the_path_frame(suite_factory):
    """visualization_rate 0: no pose, /tf or markers (the static transform still goes out); the
    reference path is in map_ned."""
    from nav_msgs.msg import Path

    s = suite_factory(sim={"duration": 0.5, "visualization_rate": 0.0}, ctl={"control_law": "pd"},
                      ref={"visualization_rate": 0.0})
    probe = VisProbe(s.ctx)
    paths = []
    probe.node.create_subscription(Path, "reference_path", paths.append, LATCHED)
    s.add(probe.node)
    s.run_to_end()
    s.spin_until(lambda: len(probe.tf_static) == 1 and len(paths) == 1 and len(probe.odom) >= 51, timeout=10.0,
                 what="/tf_static, reference_path and the odometry")
    assert s.sim.visualizations == 0 and s.ref.markers == 0
    assert probe.pose == [] and probe.tf == [] and probe.markers == [] and probe.ref_marker == []
    assert paths[0].header.frame_id == "map_ned" and all(p.header.frame_id == "map_ned" for p in paths[0].poses)


def test_two_simulators_in_namespaces_have_distinct_frames():
    """Simulators in /a and /b (realtime, no controller: zero torque) and one in /c with
    frame_prefix 'hippo7': child frames a/base_link_frd, b/base_link_frd, hippo7/base_link_frd on /tf
    and in their odometry; one shared map_ned."""
    from hippo_sim.simulator_node import SimulatorNode

    ctx = rclpy.Context()
    rclpy.init(context=ctx, domain_id=domain_id())
    ex = make_executor(ctx)
    nodes, probes = [], {}
    try:
        base = {"mode": "realtime", "real_time_factor": 5.0, "duration": 0.5, "visualization_rate": 20.0,
                "command_timeout": 10.0}
        for ns, extra in (("/a", {}), ("/b", {}), ("/c", {"frame_prefix": "hippo7"})):
            nodes.append(SimulatorNode(context=ctx, namespace=ns, parameter_overrides=params({**base, **extra})))
        probes.update({ns: VisProbe(ctx, ns=ns) for ns in ("/a", "/b", "/c")})
        for n in nodes + [p.node for p in probes.values()]:
            ex.add_node(n)
        want = {"/a": "a/base_link_frd", "/b": "b/base_link_frd", "/c": "hippo7/base_link_frd"}
        assert {n.get_namespace(): n.body_frame for n in nodes} == want
        deadline = time.monotonic() + 60.0

        def children():
            return {t.child_frame_id for m in probes["/a"].tf for t in m.transforms}

        while not (all(n.done for n in nodes) and children() == set(want.values())
                   and all(len(p.pose) >= 1 and len(p.odom) >= 1 and len(p.markers) >= 1 for p in probes.values())
                   and len(probes["/a"].tf_static) >= 1):
            assert time.monotonic() < deadline, f"not all frames seen: {children()}"
            ex.spin_once(timeout_sec=0.05)
        for ns, p in probes.items():
            frame = want[ns]
            assert {(m.header.frame_id, m.child_frame_id) for m in p.odom} == {("map_ned", frame)}
            assert {m.header.frame_id for m in p.pose} == {"map_ned"}
            assert {mk.header.frame_id for arr in p.markers for mk in arr.markers} == {frame}
        assert {(t.header.frame_id, t.child_frame_id) for m in probes["/a"].tf for t in m.transforms} == \
            {("map_ned", f) for f in want.values()}
        assert {(t.header.frame_id, t.child_frame_id) for m in probes["/a"].tf_static for t in m.transforms} == \
            {("map", "map_ned")}
    finally:
        close(ctx, ex, nodes + [p.node for p in probes.values()])


def test_bad_frame_prefix_is_rejected():
    from hippo_sim.simulator_node import SimulatorNode

    ctx = rclpy.Context()
    rclpy.init(context=ctx, domain_id=domain_id())
    try:
        with pytest.raises(Exception, match="frame_prefix"):
            SimulatorNode(context=ctx, parameter_overrides=params({"frame_prefix": "a b"}))
    finally:
        ctx.try_shutdown()


# ---- the Foxglove layout: valid JSON, and every topic and field it names exists ---------------------

def _msg_fields_from_file(type_name):
    """Fields {name: type} of a hippo_msgs .msg file (comments and constants skipped)."""
    pkg, _, name = type_name.partition("/msg/")
    fields = {}
    with open(os.path.join(MSG_DIR, name + ".msg")) as fh:
        for line in fh:
            line = line.split("#", 1)[0].strip()
            if not line or "=" in line.split()[-1] or len(line.split()) < 2:
                continue
            typ, field = line.split()[:2]
            fields[field] = typ
    return fields


def _fields(type_name):
    """{field: type} of a message type: hippo_msgs from its .msg file, others from the installed
    Python class (rosidl's own definition)."""
    if type_name.startswith("hippo_msgs/"):
        return _msg_fields_from_file(type_name)
    import importlib

    pkg, _, name = type_name.partition("/msg/")
    cls = getattr(importlib.import_module(f"{pkg}.msg"), name)
    return dict(cls.get_fields_and_field_types())


_PRIMITIVES = {"bool", "boolean", "float32", "float64", "double", "float", "int8", "uint8", "int16", "uint16",
               "int32", "uint32", "int64", "uint64", "string", "octet", "char", "byte"}


def _normalise(typ, context_pkg):
    """'std_msgs/Header' / 'geometry_msgs/Point' / 'Point' / 'sequence<geometry_msgs/TransformStamped>' /
    'double[4]' -> (base type name 'pkg/msg/Name' or a primitive, array length (None: no array; -1: unbounded))."""
    m = re.fullmatch(r"sequence<(.+?)(?:, \d+)?>", typ)
    if m:
        return _normalise(m.group(1), context_pkg)[0], -1
    m = re.fullmatch(r"(.+?)\[(\d*)\]", typ)
    if m:
        return _normalise(m.group(1), context_pkg)[0], int(m.group(2)) if m.group(2) else -1
    if typ in _PRIMITIVES or typ.startswith("string"):
        return typ, None
    if "/" not in typ:
        typ = f"{context_pkg}/{typ}"
    pkg, name = typ.split("/")[0], typ.split("/")[-1]
    return f"{pkg}/msg/{name}", None


def _check_path(topic_types, path):
    """Resolve a Foxglove message path '/topic.a.b[2].c' against the message definitions; returns the
    leaf type (a primitive) or raises AssertionError naming what does not exist."""
    m = re.fullmatch(r"(/[A-Za-z0-9_/]+?)((?:\.[A-Za-z_][A-Za-z0-9_]*(?:\[\d+\])?)*)", path)
    assert m, f"unsupported message path {path!r}"
    topic, rest = m.group(1), m.group(2)
    assert topic in topic_types, f"{path}: topic {topic} is published by none of the suite's nodes"
    typ, length = topic_types[topic], None
    for seg in re.findall(r"\.([A-Za-z_][A-Za-z0-9_]*)(?:\[(\d+)\])?", rest):
        name, index = seg
        assert length is None, f"{path}: indexing needed before .{name}"
        assert "/" in typ, f"{path}: {typ} has no field {name}"
        fields = _fields(typ)
        assert name in fields, f"{path}: {typ} has no field {name!r} (fields: {', '.join(fields)})"
        typ, length = _normalise(fields[name], typ.split("/")[0])
        if index != "":
            assert length is not None, f"{path}: {name} is not an array"
            assert length == -1 or int(index) < length, f"{path}: index {index} out of {name}[{length}]"
            length = None
    assert length is None and "/" not in typ, f"{path}: does not end at a plottable value ({typ})"
    return typ


@pytest.fixture(scope="module")
def suite_topics():
    """{topic: 'pkg/msg/Type'} of everything the simulator, controller and reference publish (the
    nodes are built, not run), with the full odometry and with the vehicle's own senses (the simulator's
    imu, pressure, vision_pose; the estimator's odometry): the layout may use these only."""
    out = {}
    for kw in ({}, {"sim": {"sensing": "vision"}, "est": {"sensing": "vision"}}):
        s = Suite(probe=False, **kw)
        try:
            for node in s.nodes:
                for pub in node.publishers:
                    t = pub.msg_type
                    out[pub.topic_name] = f"{t.__module__.split('.')[0]}/msg/{t.__name__}"
        finally:
            s.close()
    return out


def _layout_references(layout):
    """(topics shown in 3D panels, message paths of Plot / StateTransitions / Indicator panels)."""
    topics, paths = [], []
    for pid, cfg in layout["configById"].items():
        kind = pid.split("!")[0]
        if kind == "3D":
            topics += list(cfg.get("topics", {}))
        elif kind in ("Plot", "StateTransitions"):
            for p in cfg["paths"]:
                try:
                    float(p["value"])                  # a reference line, e.g. the motor limit
                except ValueError:
                    paths.append(p["value"])
        elif kind == "Indicator":
            paths.append(cfg["path"])
        else:
            raise AssertionError(f"panel {pid}: a kind this test does not check")
    return topics, paths


def test_foxglove_layout_references_only_real_topics_and_fields(suite_topics):
    with open(LAYOUT) as fh:
        layout = json.load(fh)                                   # valid JSON
    for topic in ("/pose", "/tf", "/tf_static", "/markers", "/reference_marker", "/reference_path",
                  "/controller_state", "/motor_torques", "/odometry", "/setpoint", "/ground_truth/odometry",
                  "/vision_pose"):
        assert topic in suite_topics, f"{topic} is not published by the suite"
    # the user scripts: their inputs are real topics, their outputs are what the panels may add
    script_outputs = {}
    for node in layout.get("userNodes", {}).values():
        src = node["sourceCode"]
        inputs = json.loads(re.search(r"export const inputs = (\[.*?\]);", src).group(1))
        output = re.search(r'export const output = "([^"]+)";', src).group(1)
        assert output.startswith("/studio_script/")
        assert set(inputs) <= set(suite_topics), f"script {node['name']}: inputs {inputs}"
        fields = re.search(r"type Output = \{(.*?)\};\n", src, re.S).group(1)
        script_outputs[output] = fields
    # every panel is in the layout tree, and every tree leaf is a panel
    leaves = []

    def walk(t):
        if isinstance(t, str):
            leaves.append(t)
        else:
            assert t["direction"] in ("row", "column") and 0 < t.get("splitPercentage", 50) < 100
            walk(t["first"])
            walk(t["second"])

    walk(layout["layout"])
    assert sorted(leaves) == sorted(layout["configById"])

    topics, paths = _layout_references(layout)
    assert topics and paths
    for t in topics:
        assert t in suite_topics, f"3D panel shows {t}, which the suite does not publish"
    checked = 0
    for p in paths:
        out = next((o for o in script_outputs if p.startswith(o + ".")), None)
        if out is not None:
            field = p[len(out) + 1:]
            assert re.search(rf"\b{field}: number\b", script_outputs[out]), f"{p}: the script outputs no {field}"
            continue
        leaf = _check_path(suite_topics, p)
        assert leaf in ("float64", "double", "bool", "boolean"), f"{p}: {leaf}"
        checked += 1
    assert checked >= 20
    # what the issue asks to see
    joined = " ".join(paths)
    for i in range(4):
        assert f"/controller_state.storage[{i}]" in joined and f"/motor_torques.torque[{i}]" in joined
    for i in range(8):
        assert f"/controller_state.gains[{i}]" in joined
    assert "/controller_state.saturating" in joined and "/studio_script/error_norm.error_norm" in joined
    # the limit lines sit at the vehicle's motor limit; the 3D view follows the vehicle in map
    from hippo_core.params import load_vehicle

    lim = load_vehicle().motor_limit
    lines = sorted(float(p["value"]) for cfg in layout["configById"].values() for p in cfg.get("paths", [])
                   if re.fullmatch(r"-?\d+(\.\d*)?", p["value"]))
    assert lines == [-lim, lim]
    (three_d,) = [c for pid, c in layout["configById"].items() if pid.startswith("3D!")]
    assert three_d["followTf"] == fv.body_frame("") and three_d["followMode"] == "follow-position"
    assert three_d["layers"]["grid-map"]["frameId"] == fv.MAP_ENU


def test_layout_path_checker_catches_drift(suite_topics):
    """The checker itself: a wrong field, a wrong topic, an index past a fixed array fail."""
    assert _check_path(suite_topics, "/controller_state.storage[3]") == "float64"
    assert _check_path(suite_topics, "/pose.pose.position.z") == "double"
    for bad in ("/controller_state.error_norm", "/controller_states.storage[0]", "/controller_state.storage[4]",
                "/controller_state.storage", "/pose.pose.position.w", "/tf.transforms.child_frame_id"):
        with pytest.raises(AssertionError):
            _check_path(suite_topics, bad)
