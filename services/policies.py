"""Policy use cases: list, describe, download and replay the stored policies.

A policy is only ever loaded from our own store, after its sha256 is checked; the API
never accepts a zip from outside (loading one would unpickle it).
"""

from __future__ import annotations

import re
import tempfile
from datetime import UTC, datetime
from pathlib import Path
from typing import Any

from services.context import ServiceContext
from services.jobs import decode_page_token, encode_page_token
from services.planning import dumps, parse_problem
from services.policy_store import PolicyInfo
from tcfpp_core.exceptions import InfeasibleGoal

__all__ = [
    "delete_policy",
    "download_policy",
    "get_policy",
    "list_policies",
    "policy_view",
    "replay",
    "replay_json",
    "rollout_policy",
]


def policy_view(info: PolicyInfo) -> dict[str, Any]:
    """The JSON form of a stored policy (the API's ``Policy``; the API adds its ``links``)."""
    meta = info.metadata
    return {
        "id": info.id,
        "job_id": info.job_id,
        "sha256": info.sha256,
        "size_bytes": info.size_bytes,
        "created_at": datetime.fromtimestamp(info.created_at, UTC).isoformat(),
        "format": meta.get("format"),
        "algorithm": meta.get("algorithm"),
        "problem_hash": meta.get("problem_hash"),
        "training": meta.get("training"),
        "seed": meta.get("seed"),
        "timesteps": meta.get("timesteps"),
        "reference_path": meta.get("reference_path"),
        "versions": meta.get("versions"),
    }


def get_policy(ctx: ServiceContext, *, tenant: str, policy_id: str) -> dict[str, Any]:
    """One policy's description; ``NotFound`` for an unknown id or another tenant's."""
    return policy_view(ctx.policies.info(policy_id, tenant))


_CURSOR_RE = re.compile(r"^\d+(\.\d+)?(e[+-]?\d+)?:pol_[0-9a-f]{32}$")
"""A policy page position: ``<expiry>:<policy id>``."""


def list_policies(
    ctx: ServiceContext, *, tenant: str, limit: int, page_token: str | None
) -> dict[str, Any]:
    """The tenant's stored policies, newest first, ``limit`` per page (``next_page_token``
    gives the next page; ``null`` on the last)."""
    after = None
    if page_token:
        score, pid = decode_page_token(page_token, _CURSOR_RE).split(":", 1)
        after = (float(score), pid)
    infos, last = ctx.policies.page(tenant, limit=limit, after=after)
    return {
        "items": [policy_view(i) for i in infos],
        "next_page_token": None if last is None else encode_page_token(f"{last[0]!r}:{last[1]}"),
    }


def delete_policy(ctx: ServiceContext, *, tenant: str, policy_id: str) -> None:
    """Delete a policy (its bytes leave the tenant's quota); ``NotFound`` as for a get."""
    ctx.policies.delete(policy_id, tenant)


def download_policy(ctx: ServiceContext, *, tenant: str, policy_id: str) -> tuple[bytes, str]:
    """The stable-baselines3 zip and its sha256 (checked)."""
    info, data = ctx.policies.data(policy_id, tenant)
    return data, info.sha256


def rollout_policy(
    ctx: ServiceContext,
    *,
    tenant: str,
    policy_id: str,
    problem_data: dict[str, Any] | None,
) -> dict[str, Any]:
    """Replay a policy with the settings it was trained with: the plan and its tracking.

    Without ``problem_data`` the policy replays the problem it was trained on (the answer
    then equals its training job's plan). With one (say, the same map from another start),
    the reference path and guide are planned for it first.
    """
    info, data = ctx.policies.data(policy_id, tenant)
    return replay(info.id, data, problem_data, ctx.settings.max_obstacles)


def replay(
    policy_id: str, data: bytes, problem_data: dict[str, Any] | None, max_obstacles: int
) -> dict[str, Any]:
    """:func:`rollout_policy` on a policy's checked zip ``data`` (no store needed: what a
    planning worker process runs)."""
    from tcfpp_core.learning.pipeline import replay_policy

    problem = None
    if problem_data is not None:
        problem = parse_problem(problem_data, max_obstacles=max_obstacles, where="problem")
    with tempfile.TemporaryDirectory(prefix="tcfpp-rollout-") as tmp:
        path = Path(tmp) / "policy.zip"
        path.write_bytes(data)
        try:
            plan = replay_policy(path, problem)
        except InfeasibleGoal as exc:
            raise InfeasibleGoal(exc.message, "problem.goal") from None
    return {"policy_id": policy_id, **plan.to_dict()}


def replay_json(
    policy_id: str, data: bytes, problem_data: dict[str, Any] | None, max_obstacles: int
) -> bytes:
    """:func:`replay` as JSON bytes."""
    return dumps(replay(policy_id, data, problem_data, max_obstacles))
