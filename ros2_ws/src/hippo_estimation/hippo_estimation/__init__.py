"""hippo_estimation: the navigation estimator node (issue 19, docs/sensing.md)."""
