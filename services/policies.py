"""Policy use cases: describe, download and replay a stored policy.

A policy is only ever loaded from our own store, after its sha256 is checked; the API
never accepts a zip from outside (loading one would unpickle it).
"""

from __future__ import annotations

import tempfile
from datetime import UTC, datetime
from pathlib import Path
from typing import Any

from services.context import ServiceContext
from services.planning import parse_problem
from services.policy_store import PolicyInfo
from tcfpp_core.exceptions import InfeasibleGoal

__all__ = ["delete_policy", "download_policy", "get_policy", "policy_view", "rollout_policy"]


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
    from tcfpp_core.learning.pipeline import replay_policy

    info, data = ctx.policies.data(policy_id, tenant)
    problem = None
    if problem_data is not None:
        problem = parse_problem(
            problem_data, max_obstacles=ctx.settings.max_obstacles, where="problem"
        )
    with tempfile.TemporaryDirectory(prefix="tcfpp-rollout-") as tmp:
        path = Path(tmp) / "policy.zip"
        path.write_bytes(data)
        try:
            plan = replay_policy(path, problem)
        except InfeasibleGoal as exc:
            raise InfeasibleGoal(exc.message, "problem.goal") from None
    return {"policy_id": info.id, **plan.to_dict()}
