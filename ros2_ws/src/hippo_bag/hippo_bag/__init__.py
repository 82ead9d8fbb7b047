"""hippo_bag: MCAP recording (recorder_node, the only module that imports rclpy) and analysis
from the bag (schemas, writer, reader, analysis, report: mcap + mcap-ros2-support only)."""
__version__ = "0.1.0"
