"""tcfpp_core/sim."""
