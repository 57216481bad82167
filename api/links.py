"""The ``links`` of the API's resources: the URLs a client follows next.

The service layer returns views without URLs; the routes add these, so that only the edge
that serves the paths knows them.
"""

from __future__ import annotations

from typing import Any

from services.policy_store import policy_id_for_job

__all__ = ["with_job_links", "with_mission_links", "with_policy_links"]


def with_job_links(view: dict[str, Any]) -> dict[str, Any]:
    """``view`` (a ``TrainingJob`` from :mod:`services.jobs`) with its ``links``: itself and,
    once it succeeded, its policy and the policy's download."""
    links = {"self": f"/v1/training-jobs/{view['id']}"}
    result = view.get("result")
    if view["status"] == "succeeded" and result:
        pid = result.get("policy_id") or policy_id_for_job(view["id"])
        links["policy"] = f"/v1/policies/{pid}"
        links["policy_download"] = f"/v1/policies/{pid}/download"
    return {**view, "links": links}


def with_policy_links(view: dict[str, Any]) -> dict[str, Any]:
    """``view`` (a ``Policy`` from :mod:`services.policies`) with its ``links``."""
    pid = view["id"]
    return {
        **view,
        "links": {
            "self": f"/v1/policies/{pid}",
            "download": f"/v1/policies/{pid}/download",
            "rollout": f"/v1/policies/{pid}/rollout",
            "job": f"/v1/training-jobs/{view['job_id']}",
        },
    }


def with_mission_links(view: dict[str, Any]) -> dict[str, Any]:
    """``view`` (a ``Mission`` from :mod:`services.missions`) with its ``links``, and each
    leg's training job with its own."""
    mid = view["id"]
    legs = []
    for leg in view.get("legs", []):
        job = leg.get("training_job")
        if job and job.get("id"):
            job = {**job, "links": {"self": f"/v1/training-jobs/{job['id']}"}}
            leg = {**leg, "training_job": job}
        legs.append(leg)
    return {
        **view,
        "legs": legs,
        "links": {
            "self": f"/v1/missions/{mid}",
            "legs": f"/v1/missions/{mid}/legs",
            "progress": f"/v1/missions/{mid}/progress",
            "picture": f"/v1/missions/{mid}?format=png",
        },
    }
