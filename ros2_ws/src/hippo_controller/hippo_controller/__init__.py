"""hippo_controller: the controller and reference nodes and the parameter tool. The laws, gains,
references and the controller step they run live in hippo_core; the ROS helpers in hippo_ros."""
__version__ = "0.1.0"
