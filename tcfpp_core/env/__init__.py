"""tcfpp_core/env."""
