"""Live node (``scripts/launch.sh --live [PORT]``): the run over the Foxglove WebSocket protocol, for
Foxglove Studio (``viewer/``, ``scripts/view.sh --live``) or any other client of the protocol, as
foxglove_bridge serves a ROS graph (the PyPI wheels have no foxglove_bridge).

* Every topic the recorder records (``hippo_bag.recorder_node.TOPICS``, in the node's namespace) is a
  channel from the start: schema encoding ``ros2msg`` with the definition the recorder writes into its
  bags (``hippo_bag.schemas.schema_text``), message encoding ``cdr``. A channel's messages are the CDR
  bytes of a raw subscription, forwarded unchanged, with the log time the recorder gives them (the
  message's sim time stamp, ``message_stamp``), so a live view and the run's bag look the same.
* The ROS subscription of a channel exists only while a client subscribes to it (looked at 10 times a
  second), so the suite's lazy publishers (pose, /tf, markers, ...) publish only while somebody watches,
  and a live node nobody watches costs the run nothing but discovery. While anybody watches, /clock is
  subscribed too and sent as the server's time (the Time capability): Studio 1.48 stamps each message
  it receives with the server's time (it ignores the message's own timestamp), so the plots' time
  axis is the run's sim time. Latched topics (/tf_static, reference_path) are subscribed
  transient local, and their last message is sent again when another client subscribes.
* The server is foxglove-sdk's, on a loopback port of its own, behind ``ws_compat.CompatProxy`` on
  ``address:port`` (default 127.0.0.1:8765), which also accepts the protocol's older name that Studio
  1.48 asks for. ``port_file`` receives ``{"port", "url", "sdk_port"}`` once both listen.
"""
from __future__ import annotations

import json
from collections import deque

from rclpy.clock import Clock, ClockType
from rclpy.node import Node

from hippo_bag.recorder_node import TOPICS, message_stamp
from hippo_bag.schemas import schema_text
from hippo_ros.common import LATCHED, RELIABLE, ParameterSpec, declare_parameters, run_node

from .ws_compat import CompatProxy

WATCH_PERIOD_S = 0.1        # how often the node looks at which channels have clients


class LiveNode(Node):
    def __init__(self, **kwargs):
        super().__init__("live", **kwargs)
        p = declare_parameters(self, [
            ParameterSpec("port", 8765, "the WebSocket port (0: any free one, see port_file)", low=0, high=65535,
                          read_only=True),
            ParameterSpec("address", "127.0.0.1", "the address to listen on (127.0.0.1: this machine only)",
                          read_only=True, validate=lambda v: None if v else "'address' must not be empty"),
            ParameterSpec("port_file", "", "write {port, url, sdk_port} as JSON here once listening ('' = none)",
                          read_only=True),
        ])
        import foxglove
        from foxglove.websocket import Capability

        self._pending = deque()          # (channel id, client id) of new client subscriptions (server thread)
        listener = _Listener(self._pending)
        self.server = foxglove.start_server(name="hippo" + self.get_namespace().rstrip("/"), host="127.0.0.1", port=0,
                                            capabilities=[Capability.Time], server_listener=listener)
        self.proxy = CompatProxy(p["address"], int(p["port"]), self.server.port)
        try:
            self.port = self.proxy.start()
        except OSError as exc:
            self.server.stop()
            raise RuntimeError(f"cannot listen on {p['address']}:{p['port']} ({exc.strerror or exc})") from None
        self.url = f"ws://{p['address']}:{self.port}"
        self.channels = {}
        self._by_id = {}
        self._subs = {}
        self._latched = {}
        self._last_clock_ns = 0
        self.forwarded = 0
        for topic, (_typ, type_name, kind) in TOPICS.items():
            name = self._resolved(topic)
            schema = foxglove.Schema(name=type_name, encoding="ros2msg", data=schema_text(type_name).encode())
            ch = foxglove.Channel(name, schema=schema, message_encoding="cdr")
            self.channels[topic] = ch
            self._by_id[ch.id()] = topic
        self.create_timer(WATCH_PERIOD_S, self._watch, clock=Clock(clock_type=ClockType.STEADY_TIME))
        if p["port_file"]:
            with open(p["port_file"], "w") as fh:
                json.dump({"port": self.port, "url": self.url, "sdk_port": self.server.port}, fh)
        self.get_logger().info(f"live view: {self.url} ({len(self.channels)} channels; Foxglove Studio: "
                               f"?ds=foxglove-websocket&ds.url={self.url})")

    def _resolved(self, topic):
        if topic.startswith("/"):
            return topic
        return f"{self.get_namespace().rstrip('/')}/{topic}"

    def _watch(self):
        """Subscribe the channels that have clients, unsubscribe the ones that lost their last; send the
        latched topics' last message again for a client that subscribed since."""
        wanted = {topic for topic, ch in self.channels.items() if ch.has_sinks()}
        if wanted:
            wanted.add("/clock")         # the server's time: Studio stamps every message it receives with it
        for topic in self.channels:
            if topic in wanted and topic not in self._subs:
                self._subscribe(topic)
            elif topic not in wanted and topic in self._subs:
                self.destroy_subscription(self._subs.pop(topic))
        while self._pending:
            channel_id, _client = self._pending.popleft()
            topic = self._by_id.get(channel_id)
            if topic in self._latched and topic in self._subs:
                data, stamp = self._latched[topic]
                self.channels[topic].log(data, log_time=stamp)

    def _subscribe(self, topic):
        typ, _name, kind = TOPICS[topic]
        ch = self.channels[topic]
        latched = kind == "latched"

        def cb(data, topic=topic, ch=ch, latched=latched):
            stamp = message_stamp(topic, data)
            if stamp is None:
                stamp = self._last_clock_ns
            elif topic == "/clock":
                self._last_clock_ns = stamp
                self.server.broadcast_time(stamp)
            if latched:
                self._latched[topic] = (data, stamp)
            ch.log(data, log_time=stamp)
            self.forwarded += 1

        self._subs[topic] = self.create_subscription(typ, topic, cb, LATCHED if latched else RELIABLE, raw=True)

    def destroy_node(self):
        import resource

        ru = resource.getrusage(resource.RUSAGE_SELF)
        self.get_logger().info(f"forwarded {self.forwarded} messages to {self.proxy.connections} connections; "
                               f"CPU {ru.ru_utime + ru.ru_stime:.2f} s")
        self.proxy.stop()
        self.server.stop()
        super().destroy_node()


class _Listener:
    """foxglove-sdk's ServerListener (called on the server's thread): only queues new subscriptions."""

    def __init__(self, pending: deque):
        self._pending = pending            # (deque.append is thread-safe)

    def on_subscribe(self, client, channel):
        self._pending.append((channel.id, client.id))


def main(args=None):
    raise SystemExit(run_node(LiveNode, args))


if __name__ == "__main__":
    main()
