"""The recorder's bags in rosbag2's own layout, checked with an independent reader: ``rosbags`` (pure
Python, its own MCAP parser, CDR deserialiser and rosbag2 metadata parser) opens the bag directory of a
real recorded run, matches metadata.yaml's topics to the .mcap's channels (topic, type, serialisation
format, QoS, type hash) and deserialises every message, hippo_msgs and tf2_msgs included (types
registered from the installed .msg files). Also: metadata.yaml against rosbag2's Jazzy schema, topics
without messages, the directory rules of --record, and the committed single-file golden bag."""
import glob
import json
import os
import types

import pytest
import yaml

from hippo_bag import rosbag2
from hippo_bag.reader import read_bag
from hippo_bag.schemas import type_hash
from hippo_bag.writer import BagWriter
from launching import launch, stop

GOLDEN = os.path.join(os.path.dirname(os.path.abspath(__file__)), "data", "golden_passive.mcap")
DURATION = 3.0
TICKS = int(DURATION * 100) + 1


def _share(pkg):
    for prefix in os.environ.get("AMENT_PREFIX_PATH", "").split(os.pathsep):
        d = os.path.join(prefix, "share", pkg, "msg")
        if prefix and os.path.isdir(d):
            return d
    raise LookupError(f"share/{pkg}/msg not found in AMENT_PREFIX_PATH")


def typestore():
    """rosbags' Jazzy type store plus hippo_msgs, tf2_msgs and hippo_control_msgs from their installed .msg files (a tf2_msgs
    definition that differed from Jazzy's would make ``register`` raise)."""
    from rosbags.typesys import Stores, get_types_from_msg, get_typestore

    store = get_typestore(Stores.ROS2_JAZZY)
    defs = {}
    for pkg in ("hippo_msgs", "tf2_msgs", "hippo_control_msgs"):
        files = sorted(glob.glob(os.path.join(_share(pkg), "*.msg")))
        assert files, pkg
        for f in files:
            with open(f) as fh:
                defs.update(get_types_from_msg(fh.read(), f"{pkg}/msg/{os.path.basename(f)[:-4]}"))
    store.register(defs)
    return store


def read_with_rosbags(path):
    """(connections by topic, decoded messages per topic, log times per topic) of a bag, through rosbags alone."""
    from rosbags.rosbag2 import Reader

    store = typestore()
    decoded, times = {}, {}
    with Reader(path) as r:
        conns = {c.topic: c for c in r.connections}
        assert len(conns) == len(r.connections)                     # one connection per topic
        for c, t, raw in r.messages():
            decoded.setdefault(c.topic, []).append(store.deserialize_cdr(raw, c.msgtype))
            times.setdefault(c.topic, []).append(t)
    return conns, decoded, times


def _resolved(topic):
    return topic if topic.startswith("/") else "/" + topic


# ---- a real recorded run: scripts/launch.sh --record --------------------------------------------------

@pytest.fixture(scope="module")
def recorded(root, tmp_path_factory):
    from ros_harness import fresh_domain_id

    bag = str(tmp_path_factory.mktemp("rosbags") / "run.mcap")      # a .mcap path names the directory 'run'
    p = launch(root, "--law", "passive", "--disturbance", "on", "--duration", str(DURATION), "--record", bag,
               domain=fresh_domain_id())
    try:
        out, err = p.communicate(timeout=300)
    finally:
        stop(p)
    assert p.returncode == 0, err[-3000:]
    summary = json.loads(out.strip().splitlines()[-1])
    return bag[:-5], summary


def test_rosbags_decodes_every_message_and_counts_equal_the_recorders(recorded):
    bag, summary = recorded
    assert summary["bag"] == bag and sorted(os.listdir(bag)) == ["metadata.yaml", "run_0.mcap"]
    conns, decoded, _ = read_with_rosbags(bag)
    counts = {t: len(decoded.get(t, [])) for t in conns}
    # rosbags' counts (messages it deserialised) = the recorder's (what it wrote) = metadata.yaml's = ours
    assert counts == summary["recording"]["messages"]
    assert {t: c.msgcount for t, c in conns.items()} == counts
    ours = read_bag(bag)
    assert ours.complete and not ours.warnings
    assert {t: len(m) for t, m in ours.messages.items()} == {t: n for t, n in counts.items() if n}
    assert counts["/odometry"] >= TICKS and counts["/motor_torques"] >= TICKS - 1 and counts["/reference_path"] >= 1
    # hippo_msgs decoded by rosbags from the installed definitions: the same values as our reader's
    ours_state = [m for _, m in ours.messages["/controller_state"]]
    theirs = decoded["/controller_state"]
    assert [(m.header.stamp.sec, m.header.stamp.nanosec, m.law, list(m.gains), m.saturating) for m in theirs] == \
        [(m.header.stamp.sec, m.header.stamp.nanosec, m.law, list(m.gains), m.saturating) for m in ours_state]


def test_every_subscribed_topic_has_its_channel_with_qos_and_type_hash(recorded):
    from hippo_bag.recorder_node import TOPICS

    bag, summary = recorded
    conns, _, _ = read_with_rosbags(bag)
    assert set(conns) == {_resolved(t) for t in TOPICS}
    for topic, (_, type_name, _) in TOPICS.items():
        c = conns[_resolved(topic)]
        assert c.msgtype == type_name and c.ext.serialization_format == "cdr"
        if c.ext.offered_qos_profiles:        # a publisher was known: its hash (rclpy's) = the installed one
            assert c.digest == type_hash(type_name), topic
    # topics without messages (e.g. /parameter_events without a switch, topics nobody publishes) still have
    # their channel, in the .mcap and in metadata.yaml
    empty = [t for t, n in summary["recording"]["messages"].items() if n == 0]
    meta = rosbag2.read_metadata_file(bag)
    listed = {x["topic_metadata"]["name"]: x for x in meta["topics_with_message_count"]}
    for t in empty:
        assert t in conns and conns[t].msgcount == 0 and listed[t]["message_count"] == 0
    # the offered QoS as Jazzy writes it: the suite's per-tick publishers are reliable and transient local
    odo = listed["/odometry"]["topic_metadata"]["offered_qos_profiles"]
    assert odo and all((q["reliability"], q["durability"], q["history"]) == ("reliable", "transient_local", "unknown")
                       for q in odo)
    assert odo[0]["deadline"] == {"sec": 9223372036, "nsec": 854775807}      # RMW_DURATION_INFINITE
    events = listed["/parameter_events"]["topic_metadata"]["offered_qos_profiles"]
    assert events and {q["durability"] for q in events} == {"volatile"}
    assert listed["/parameter_events"]["topic_metadata"]["type_description_hash"] == \
        type_hash("rcl_interfaces/msg/ParameterEvent")


def test_metadata_yaml_follows_rosbag2s_schema(recorded):
    from mcap.reader import make_reader

    bag, summary = recorded
    meta = rosbag2.read_metadata_file(bag)
    assert rosbag2.schema_problems(meta) == []
    assert meta["version"] == 9 and meta["storage_identifier"] == "mcap" and meta["ros_distro"] == "jazzy"
    assert meta["relative_file_paths"] == ["run_0.mcap"] and os.path.isfile(os.path.join(bag, "run_0.mcap"))
    assert (meta["compression_format"], meta["compression_mode"]) == ("", "")    # chunk compression in the MCAP
    counts = {x["topic_metadata"]["name"]: x["message_count"] for x in meta["topics_with_message_count"]}
    assert counts == summary["recording"]["messages"] and meta["message_count"] == sum(counts.values())
    for x in meta["topics_with_message_count"]:
        assert x["topic_metadata"]["serialization_format"] == "cdr" and x["topic_metadata"]["type"].count("/") == 2
        assert x["topic_metadata"]["type_description_hash"].startswith("RIHS01_")
    _, _, times = read_with_rosbags(bag)
    times = [t for ts in times.values() for t in ts]
    assert meta["starting_time"]["nanoseconds_since_epoch"] == min(times)
    assert meta["duration"]["nanoseconds"] == max(times) - min(times)
    f = meta["files"]
    assert len(f) == 1 and f[0]["path"] == "run_0.mcap" and f[0]["message_count"] == meta["message_count"]
    assert f[0]["starting_time"] == meta["starting_time"] and f[0]["duration"] == meta["duration"]
    # the .mcap: profile ros2, rosbag2's metadata record (the last = metadata.yaml's content), and each
    # channel's offered_qos_profiles / topic_type_hash equal to metadata.yaml's (rosbags matches them)
    with open(os.path.join(bag, "run_0.mcap"), "rb") as fh:
        r = make_reader(fh)
        assert r.get_header().profile == "ros2"
        records = [m for m in r.iter_metadata() if m.name == "rosbag2"]
        summ = r.get_summary()
    assert len(records) == 2 and set(records[-1].metadata) == {"serialized_metadata"}
    assert yaml.safe_load(records[-1].metadata["serialized_metadata"]) == meta
    assert yaml.safe_load(records[0].metadata["serialized_metadata"])["topics_with_message_count"] == []
    listed = {x["topic_metadata"]["name"]: x["topic_metadata"] for x in meta["topics_with_message_count"]}
    for ch in summ.channels.values():
        assert set(ch.metadata) == {"offered_qos_profiles", "topic_type_hash"}
        assert (yaml.safe_load(ch.metadata["offered_qos_profiles"]) or []) == listed[ch.topic]["offered_qos_profiles"]
        assert ch.metadata["topic_type_hash"] == listed[ch.topic]["type_description_hash"]
        assert summ.schemas[ch.schema_id].name == listed[ch.topic]["type"]


# ---- in-process: a topic with a publisher and no message, a topic without a publisher ------------------

@pytest.mark.ros
def test_topics_without_messages_have_channels_with_their_publishers_qos(tmp_path):
    import rclpy
    from geometry_msgs.msg import WrenchStamped
    from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
    from rosgraph_msgs.msg import Clock

    from hippo_bag.recorder_node import TOPICS, RecorderNode
    from hippo_ros.common import make_executor
    from ros_harness import close, fresh_domain_id, params

    ctx = rclpy.Context()
    # a domain of its own: the exact publisher counts and QoS below must not see another test's lingering
    # participants (the suite's other in-process tests publish these topics too)
    rclpy.init(context=ctx, domain_id=fresh_domain_id())
    bag = str(tmp_path / "quiet")
    rec = other = None
    ex = make_executor(ctx)
    try:
        rec = RecorderNode(context=ctx, parameter_overrides=params({"path": bag, "handshake_timeout": 0.0}))
        other = rclpy.create_node("other", context=ctx)
        pub_w = other.create_publisher(WrenchStamped, "wrench_setpoint",
                                       QoSProfile(depth=7, reliability=ReliabilityPolicy.RELIABLE,
                                                  durability=DurabilityPolicy.VOLATILE))
        pub_c = other.create_publisher(Clock, "/clock", QoSProfile(depth=10, reliability=ReliabilityPolicy.RELIABLE,
                                                                   durability=DurabilityPolicy.TRANSIENT_LOCAL))
        ex.add_node(rec)
        ex.add_node(other)

        def spin_until(pred, what, timeout=20.0):
            import time
            deadline = time.monotonic() + timeout
            while not pred():
                assert time.monotonic() < deadline, what
                ex.spin_once(timeout_sec=0.05)

        spin_until(lambda: rec.writer.has_topic("/wrench_setpoint") and pub_c.get_subscription_count(),
                   "the recorder did not make the wrench_setpoint channel")
        for k in range(5):
            m = Clock()
            m.clock.sec = k
            pub_c.publish(m)
        spin_until(lambda: rec.writer.message_counts().get("/clock") == 5, "the recorder did not get 5 clocks")
        want_hash = str(other.get_publishers_info_by_topic("/wrench_setpoint")[0].topic_type_hash)
        assert pub_w.get_subscription_count() == 1
    finally:
        close(ctx, ex, [n for n in (rec, other) if n is not None])     # the recorder's destroy closes the bag
    conns, decoded, times = read_with_rosbags(bag)
    assert set(conns) == {_resolved(t) for t in TOPICS}
    assert [m.clock.sec for m in decoded["/clock"]] == [0, 1, 2, 3, 4] and times["/clock"] == [k * 10 ** 9 for k in range(5)]
    w = conns["/wrench_setpoint"]            # a publisher, no message: its QoS and type hash
    assert w.msgcount == 0 and w.digest == want_hash == type_hash("geometry_msgs/msg/WrenchStamped")
    assert [(q.reliability.name, q.durability.name) for q in w.ext.offered_qos_profiles] == [("RELIABLE", "VOLATILE")]
    m = conns["/markers"]                    # no publisher at all: a channel with no offered QoS
    assert m.msgcount == 0 and m.ext.offered_qos_profiles == [] and m.digest == type_hash(m.msgtype)
    meta = rosbag2.read_metadata_file(bag)
    counts = {x["topic_metadata"]["name"]: x["message_count"] for x in meta["topics_with_message_count"]}
    assert rosbag2.schema_problems(meta) == [] and counts["/clock"] == 5
    assert counts["/wrench_setpoint"] == counts["/markers"] == 0      # (/parameter_events: 'other' may have sent one)


# ---- pure ------------------------------------------------------------------------------------------------

@pytest.mark.unit
def test_rosbags_reads_the_single_file_golden_bag():
    # the committed golden bag is a single .mcap of the former format (QoS as numbers, no rosbag2 record):
    # kept as it is, since the reader must still read such files; rosbags reads it too
    conns, decoded, _ = read_with_rosbags(GOLDEN)
    ours = read_bag(GOLDEN)
    assert {t: len(m) for t, m in decoded.items()} == {t: len(m) for t, m in ours.messages.items()}
    assert len(decoded["/odometry"]) == 51 and len(decoded["/controller_state"]) == 51


@pytest.mark.unit
def test_an_empty_bag_and_the_qos_text(tmp_path):
    w = BagWriter(str(tmp_path / "empty"))
    w.add_topic("/pose", "geometry_msgs/msg/PoseStamped",
                [rosbag2.qos_profile("keep_last", 10, "best_effort", "volatile", 1_500_000_000)], "")
    w.close()
    meta = rosbag2.read_metadata_file(str(tmp_path / "empty"))
    assert rosbag2.schema_problems(meta) == []
    assert meta["message_count"] == 0 and meta["starting_time"]["nanoseconds_since_epoch"] == 2 ** 63 - 1
    conns, decoded, _ = read_with_rosbags(str(tmp_path / "empty"))
    assert decoded == {} and conns["/pose"].msgcount == 0
    q = conns["/pose"].ext.offered_qos_profiles[0]
    assert (q.history.name, q.depth, q.reliability.name, q.deadline.sec, q.deadline.nsec) == \
        ("KEEP_LAST", 10, "BEST_EFFORT", 1, 500_000_000)
    assert rosbag2.qos_text([]) == "[]"
    text = rosbag2.qos_text([rosbag2.qos_profile(1, 5, 1, 1)])
    assert text.startswith("- history: keep_last\n  depth: 5\n  reliability: reliable\n  durability: transient_local\n")
    with pytest.raises(ValueError):
        rosbag2.qos_profile("keep_most", 1, 1, 1)
    broken = dict(meta, version=8, files=[{"path": 3}])
    problems = rosbag2.schema_problems(broken)
    assert any("version 8" in p for p in problems) and any("files[0]" in p for p in problems)


@pytest.mark.unit
def test_bag_directory_rules(tmp_path):
    from hippo_bringup.launch import LaunchError, bag_path

    assert rosbag2.bag_directory("a/run.mcap") == "a/run" and rosbag2.bag_directory("a/run/") == "a/run"
    assert rosbag2.bag_directory("a/run") == "a/run" and rosbag2.storage_file_name("a/run") == "run_0.mcap"
    # an existing bag directory is replaced (as a recording to an existing .mcap overwrote it) ...
    old = BagWriter(str(tmp_path / "b"))
    old.write("/clock", "rosgraph_msgs/msg/Clock", bytes([0, 1, 0, 0]) + bytes(8), 0)
    old.close()
    BagWriter(str(tmp_path / "b")).close()
    assert rosbag2.read_metadata_file(str(tmp_path / "b"))["message_count"] == 0
    # ... anything else is refused and left alone
    (tmp_path / "notes").mkdir()
    (tmp_path / "notes" / "keep.txt").write_text("mine")
    with pytest.raises(FileExistsError, match="is not a bag directory"):
        BagWriter(str(tmp_path / "notes"))
    (tmp_path / "file").write_text("x")
    with pytest.raises(FileExistsError, match="is not a directory"):
        BagWriter(str(tmp_path / "file"))
    assert (tmp_path / "notes" / "keep.txt").read_text() == "mine" and (tmp_path / "file").read_text() == "x"
    # launch.sh --record PATH
    s = types.SimpleNamespace(law="pd", disturbance="off", rate="100.0")
    assert bag_path(str(tmp_path / "x.mcap"), s) == str(tmp_path / "x")
    assert bag_path(str(tmp_path / "b"), s) == str(tmp_path / "b")                 # an existing bag: replaced
    named = bag_path(str(tmp_path / "notes"), s)                                   # a directory: a bag inside
    assert os.path.dirname(named) == str(tmp_path / "notes") and os.path.basename(named).startswith("pd_dist-off_100Hz_")
    assert not named.endswith(".mcap")
    assert os.path.dirname(bag_path(str(tmp_path / "new") + "/", s)) == str(tmp_path / "new")
    with pytest.raises(LaunchError, match="is not a bag directory"):
        bag_path(str(tmp_path / "notes.mcap"), s)
    with pytest.raises(LaunchError, match="exists and is not a directory"):
        bag_path(str(tmp_path / "file.mcap"), s)
