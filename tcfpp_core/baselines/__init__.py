"""tcfpp_core/baselines."""
