"""hippo_experiments: headless closed-loop runs (paper and sampled modes), metrics, figures."""
__version__ = "0.1.0"
