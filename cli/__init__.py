"""The ``tcfpp`` command line: a thin edge over ``services`` (exit code 2 on bad input)."""
