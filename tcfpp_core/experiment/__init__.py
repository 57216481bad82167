"""tcfpp_core/experiment."""
