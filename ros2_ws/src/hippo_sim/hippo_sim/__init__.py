"""hippo_sim: the simulator node (``simulator_node``). The model, the actuators and the plant step
it integrates live in hippo_core; the ROS helpers in hippo_ros."""
__version__ = "0.1.0"
