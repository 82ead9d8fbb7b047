"""hippo_experiments: headless closed-loop runs (paper and sampled modes) on the hippo_core loops,
sweeps and figures (no rclpy)."""
__version__ = "0.1.0"
