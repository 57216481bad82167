"""tcfpp_core/maps."""
