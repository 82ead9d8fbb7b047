"""hippo_bringup: starting the hippo suite as separate processes.

``launch``: the launcher behind ``scripts/launch.sh`` (``python -m hippo_bringup.launch --help``).
It imports no rclpy: it starts the nodes (``ros2 run`` or the same ament-index look-up), waits for
the run and reports it.
"""
__version__ = "0.1.0"
