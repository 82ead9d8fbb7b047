"""hippo_ros: ROS 2 helpers of the hippo nodes (imports rclpy; the science lives in hippo_core).

``common``: QoS profiles, ParameterSpec + declare_parameters, stamp and message conversions,
make_executor, run_node, ``wanted`` (the lazy publishers' test); ``time_guard``: which stamps a node
acts on (none from the future; a new time base when time runs back).
"""
__version__ = "0.1.0"
