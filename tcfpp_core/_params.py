"""Building frozen parameter dataclasses from JSON objects of overrides."""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import fields, replace
from typing import Any, TypeVar

from tcfpp_core.exceptions import InvalidOption

__all__ = ["params_from_overrides"]

P = TypeVar("P")


def params_from_overrides(cls: type[P], data: Mapping[str, Any] | None, prefix: str) -> P:
    """``cls()`` with the fields named in ``data`` replaced.

    The dataclass validates its own values in ``__post_init__`` (raising
    :class:`InvalidOption` naming the field); this adds the ``prefix`` to that field.

    Raises:
        InvalidOption: ``data`` is not an object, names an unknown field, or holds a bad
            value; the field is named as ``prefix.key``.
    """
    if data is None:
        return cls()
    if not isinstance(data, Mapping):
        raise InvalidOption("must be an object", prefix)
    names = {f.name for f in fields(cls)}  # type: ignore[arg-type]
    for key in data:
        if key not in names:
            raise InvalidOption(
                f"unknown option; known options are {sorted(names)}", f"{prefix}.{key}"
            )
    try:
        return replace(cls(), **dict(data))  # type: ignore[type-var]
    except InvalidOption as exc:
        raise InvalidOption(exc.message, f"{prefix}.{exc.field}") from None
