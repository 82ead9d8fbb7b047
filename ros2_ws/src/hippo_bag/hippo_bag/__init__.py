"""hippo_bag: recording into bag directories in rosbag2's layout (recorder_node, the only module that
imports rclpy; writer, rosbag2: metadata.yaml and rosbag2's records) and analysis from the bag (schemas,
reader, analysis, report: mcap + mcap-ros2-support + PyYAML only)."""
__version__ = "0.1.0"
