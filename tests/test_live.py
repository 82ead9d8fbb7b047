"""The live view (issue 21, docs/viewer.md): scripts/launch.sh --live PORT serves the run over the Foxglove
WebSocket protocol. A WebSocket client (tornado's, under both names of the protocol) sees every topic the
recorder records advertised with the recorder's ros2msg schema, and receives each topic at its rate: every
tick of the per-tick topics, every visualisation period of the others, in sim time; the latched topics on
subscribing. Foxglove Studio 1.48 in headless Chromium connects to the same port, and two screenshots of
its 3D view, 2 s apart, show the hull carried along: the world moved under the followed hull.

One live run (realtime, stopped at the end) serves every test of the module."""
import asyncio
import json
import os
import socket
import struct
import time

import pytest

from hippo_bag.recorder_node import TOPICS
from hippo_bag.schemas import schema_text
from launching import launch, stop
from ros_harness import fresh_domain_id
from screens import centroid, grid_mask, hull_mask, panel, path_mask, view

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
LAYOUT = os.path.join(ROOT, "foxglove", "hippo.json")
PER_TICK = ("/odometry", "/ground_truth/odometry", "/setpoint", "/motor_commands", "/motor_torques",
            "/controller_state", "/clock", "/wrench_setpoint")
CONTROLLER_TOPICS = ("/motor_commands", "/controller_state", "/wrench_setpoint")   # answers to the ticks it got
PER_VIS = ("/pose", "/tf", "/markers", "/reference_marker")      # visualization_rate: 20 Hz of sim time
LATCHED = ("/tf_static", "/reference_path")


def _free_port():
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


@pytest.fixture(scope="module")
def live_run():
    port = _free_port()
    p = launch(ROOT, "--mode", "realtime", "--duration", "900", "--live", str(port), domain=fresh_domain_id())
    deadline = time.monotonic() + 120.0
    try:
        while True:
            assert p.poll() is None, p.communicate()[1][-3000:]
            try:
                socket.create_connection(("127.0.0.1", port), timeout=1.0).close()
                break
            except OSError:
                assert time.monotonic() < deadline, "the live node did not listen within 120 s"
                time.sleep(0.2)
        yield port, p
    finally:
        stop(p)


async def _session(port, protocol, want_topics, until):
    """Connect, subscribe to ``want_topics`` (None: all), read until ``until(stamps)``: (the server's
    advertised channels by topic, {topic: [message timestamps]}, {topic: first payload}, subprotocol)."""
    from tornado.websocket import websocket_connect

    c = await websocket_connect(f"ws://127.0.0.1:{port}", subprotocols=[protocol])
    channels, stamps, first, subs = {}, {}, {}, {}
    deadline = time.monotonic() + 90.0
    try:
        while not (channels and until(stamps)):
            assert time.monotonic() < deadline, f"not enough messages within 90 s: { {t: len(s) for t, s in stamps.items()} }"
            msg = await asyncio.wait_for(c.read_message(), 30.0)
            assert msg is not None, "the server closed the connection"
            if isinstance(msg, str):
                m = json.loads(msg)
                if m["op"] == "advertise":
                    new = [ch for ch in m["channels"] if want_topics is None or ch["topic"] in want_topics]
                    channels.update({ch["topic"]: ch for ch in m["channels"]})
                    for ch in new:
                        subs[len(subs) + 1] = ch["topic"]
                    c.write_message(json.dumps({"op": "subscribe", "subscriptions": [
                        {"id": sid, "channelId": channels[t]["id"]} for sid, t in subs.items()]}))
            elif msg[0] == 1:                          # MessageData: subscription id, timestamp, payload
                sid, ts = struct.unpack_from("<IQ", msg, 1)
                stamps.setdefault(subs[sid], []).append(ts)
                first.setdefault(subs[sid], bytes(msg[13:]))
        return channels, stamps, first, c.selected_subprotocol
    finally:
        c.close()


def _spans(stamps, topics, seconds):
    return all(t in stamps and stamps[t][-1] - stamps[t][0] >= seconds * 1e9 for t in topics)


@pytest.mark.launch
def test_client_sees_every_topic_and_gets_each_at_its_rate(live_run):
    port, _ = live_run
    channels, stamps, first, proto = asyncio.run(
        _session(port, "foxglove.websocket.v1", None, lambda st: _spans(st, PER_TICK + PER_VIS, 3.0)
                 and all(t in st for t in LATCHED)))
    assert proto == "foxglove.websocket.v1"                 # Studio 1.48's name of the protocol, answered
    want = {t if t.startswith("/") else "/" + t: name for t, (_, name, _) in TOPICS.items()}
    assert set(channels) == set(want)
    for topic, ch in channels.items():
        assert (ch["encoding"], ch["schemaEncoding"], ch["schemaName"]) == ("cdr", "ros2msg", want[topic])
        assert ch["schema"] == schema_text(want[topic])       # what the recorder writes into its bags
    # at their rate: in a window of 2 s of sim time every tick (10 ms) of a per-tick topic, every 50 ms of
    # the visualisation topics, none twice and none missing
    lo = max(s[0] for t, s in stamps.items() if t in PER_TICK + PER_VIS) + 200_000_000
    lo -= lo % 50_000_000
    for topics, period in ((PER_TICK, 10_000_000), (PER_VIS, 50_000_000)):
        for t in topics:
            got = sorted(s for s in stamps[t] if lo <= s < lo + 2_000_000_000)
            grid = list(range(lo, lo + 2_000_000_000, period))
            if t in CONTROLLER_TOPICS:
                # realtime: the controller answers the ticks it is given; starved (a full CI run, a browser
                # test beside it) it skips some (a CI run: 25 ticks of /motor_commands while /odometry was
                # complete), which is no fault of the relay: every one it sent, once
                assert len(got) == len(set(got)) and set(got) <= set(grid), (t, got[:3])
                assert len(got) >= 0.75 * len(grid), (t, len(got), len(grid))
                continue
            assert got == grid, (t, len(got), got[:3], got[-3:])
    # the bytes are the ROS messages: the odometry decodes with the advertised schema
    from mcap.records import Schema
    from mcap_ros2.decoder import DecoderFactory

    schema = Schema(id=1, name=want["/odometry"], encoding="ros2msg", data=channels["/odometry"]["schema"].encode())
    odom = DecoderFactory().decoder_for("cdr", schema)(first["/odometry"])
    assert (odom.header.frame_id, odom.child_frame_id) == ("map_ned", "base_link_frd")


@pytest.mark.launch
def test_a_second_client_gets_the_latched_topics_under_the_sdk_name(live_run):
    """foxglove.sdk.v1 passes the compatibility port unchanged; a later client still gets /tf_static and
    the reference path, which went out once at the start (the node sends their last message again)."""
    port, _ = live_run
    channels, stamps, first, proto = asyncio.run(
        _session(port, "foxglove.sdk.v1", set(LATCHED), lambda st: all(t in st for t in LATCHED)))
    assert proto == "foxglove.sdk.v1" and set(stamps) == set(LATCHED)


@pytest.mark.viewer
def test_studio_shows_the_hull_moving(live_run, viewer_tools, tmp_path):
    """Studio on the live port with the project's layout, two screenshots 2 s apart. The 3D panel follows
    the vehicle's position (its camera keeps its orientation and its distance: the vehicle also descends,
    0.1 m/s, so a fixed camera would see it shrink): the hull is in the middle of both, and the world has
    moved under it: the map's grid and the reference path in other places."""
    port, _ = live_run
    out = str(tmp_path / "live.png")
    code, report, err = view("--live", f"ws://127.0.0.1:{port}", "--count", "2", "--interval", "2",
                             "--screenshot", out, "--timeout", "400")
    assert code == 0 and report["ok"], (report, err[-3000:])
    assert report["console_errors"] == []
    box = report["panels"]["3D!hippo"]["box"]
    shots = [panel(s["file"], box) for s in report["screenshots"]]
    hulls = [hull_mask(p) for p in shots]
    assert all(h.sum() > 300 for h in hulls), [int(h.sum()) for h in hulls]
    height, width = hulls[0].shape
    for h in hulls:
        cx, cy = centroid(h)
        assert abs(cx - width / 2) < width / 4 and abs(cy - h.shape[0] / 2) < height / 4, (cx, cy)
    # the world under it: the map's grid and the reference path, fixed in the map, in other places
    world = [grid_mask(p) | path_mask(p) for p in shots]
    assert all(w.sum() > 1000 for w in world), [int(w.sum()) for w in world]
    overlap = (world[0] & world[1]).sum() / (world[0] | world[1]).sum()
    assert overlap < 0.5, f"the grid's and the path's pixels overlap {overlap:.0%} between the captures: no motion"


@pytest.mark.unit
def test_compat_port_renames_only_the_old_protocol_name():
    from hippo_viewer.ws_compat import NEW, OLD, rename_request, rename_response

    def request(protocols):
        return (f"GET / HTTP/1.1\r\nHost: 127.0.0.1\r\nUpgrade: websocket\r\nsec-websocket-protocol: {protocols}\r\n"
                "Sec-WebSocket-Key: x\r\n\r\n").encode()

    out, renamed = rename_request(request(OLD))
    assert renamed and out == request(NEW)
    for offered in (NEW, f"{OLD}, {NEW}", "other.v1"):
        assert rename_request(request(offered)) == (request(offered), False)
    answer = f"HTTP/1.1 101 Switching Protocols\r\nSec-WebSocket-Protocol: {NEW}\r\nUpgrade: websocket\r\n\r\n".encode()
    assert rename_response(answer) == answer.replace(NEW.encode(), OLD.encode())
    assert rename_response(answer.replace(NEW.encode(), b"x.v1")) == answer.replace(NEW.encode(), b"x.v1")


@pytest.mark.unit
def test_live_option_plans_the_node_only_when_asked():
    """Off, the run is the same three nodes as before (no live node, nothing else changed); --live takes
    an optional port (8765 without one), a port outside 0..65535 is an error naming the option."""
    from hippo_bringup import launch as L

    def nodes(*argv):
        s = L.settings_from(L.parse_args(list(argv)))
        return {n.name: n for n in L.plan(s, "/tmp/RUN", None, "7")}, s

    plain, s = nodes("--law", "pd")
    assert set(plain) == {"simulator", "controller", "reference"} and s.live_port is None
    for argv, port in ((["--live"], 8765), (["--live", "0"], 0), (["--live", "9001", "--quiet"], 9001),
                       (["--live", "--quiet"], 8765)):
        got, s = nodes("--law", "pd", *argv)
        assert set(got) == set(plain) | {"live"} and s.live_port == port, argv
        assert [n.params for k, n in got.items() if k != "live"] == [n.params for n in plain.values()]
        live = dict(got["live"].params)
        assert (live["port"], live["port_file"], got["live"].nice) == (port, "/tmp/RUN/live.json", 10)
    assert nodes("--live", "--quiet")[1].quiet
    with pytest.raises(L.UsageError, match="--live"):
        nodes("--live", "70000")
