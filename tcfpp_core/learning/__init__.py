"""tcfpp_core/learning."""
