"""tcfpp_core/homotopy."""
