"""tcfpp_core/geometry."""
