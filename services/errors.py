"""Errors raised by the service layer (the core's own tree is ``tcfpp_core.exceptions``).

The API maps every one of them, and the core's, to an RFC 9457 problem response in one
place (``api/errors.py``).
"""

from __future__ import annotations

__all__ = [
    "Conflict",
    "IdempotencyMismatch",
    "NotFound",
    "Overloaded",
    "QueueFull",
    "QuotaExceeded",
    "RateLimited",
    "ServiceError",
    "Unavailable",
]


class ServiceError(Exception):
    """Base class of the service's own errors.

    Args:
        message: human-readable explanation.
        field: the offending input (a dotted path or a header name), if one applies.
    """

    def __init__(self, message: str, field: str | None = None) -> None:
        super().__init__(message)
        self.message = message
        self.field = field


class NotFound(ServiceError):
    """No such resource for this tenant (another tenant's resource is also "not found")."""


class Conflict(ServiceError):
    """A resource changed too often while the request was being computed; retry it."""


class IdempotencyMismatch(ServiceError):
    """An ``Idempotency-Key`` was reused with a different request body."""


class QueueFull(ServiceError):
    """The tenant has too many unfinished jobs; retry after ``retry_after_s`` seconds."""

    def __init__(self, message: str, retry_after_s: int) -> None:
        super().__init__(message, None)
        self.retry_after_s = retry_after_s


class Unavailable(ServiceError):
    """A backing service (Redis, the broker) does not answer."""


class Overloaded(Unavailable):
    """The planning lanes are full; retry after ``retry_after_s`` seconds (503)."""

    def __init__(self, message: str, retry_after_s: int) -> None:
        super().__init__(message, None)
        self.retry_after_s = retry_after_s


class RateLimited(ServiceError):
    """The tenant sends faster than its rate limit, or holds its share of a lane (429)."""

    def __init__(self, message: str, retry_after_s: int) -> None:
        super().__init__(message, None)
        self.retry_after_s = retry_after_s


class QuotaExceeded(ServiceError):
    """Storing this would take the tenant past its policy storage quota.

    Args:
        used_bytes: what the tenant stores now [bytes].
        quota_bytes: the quota [bytes].
    """

    def __init__(self, message: str, *, used_bytes: int, quota_bytes: int) -> None:
        super().__init__(message, "policy_quota_bytes")
        self.used_bytes = used_bytes
        self.quota_bytes = quota_bytes
