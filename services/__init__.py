"""Use cases of the planning service, composing ``tcfpp_core`` (no HTTP, no Celery here).

``planning`` (reference paths, evaluations, maps), ``jobs`` (submit, get, list, cancel),
``training`` (a worker running one job), ``policies`` (describe, download, replay), over
the Redis stores ``job_store`` and ``policy_store``. See ``docs/service.md``.
"""
