"""hippo_viewer: watching a run. ``view`` (scripts/view.sh: a bag's screenshots in Foxglove Studio 1.48,
headless; imports no rclpy), ``live_node`` (scripts/launch.sh --live: the run over the Foxglove WebSocket
protocol) and ``ws_compat`` (the protocol's two names on one port). See docs/viewer.md."""
__version__ = "0.1.0"
