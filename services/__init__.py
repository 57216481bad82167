"""Use cases of the planning service, composing ``tcfpp_core`` (no HTTP, no Celery here).

``planning`` (reference paths, evaluations, maps), ``jobs`` (submit, get, list, cancel),
``training`` (a worker running one job), ``policies`` (describe, download, replay),
``recovery`` (publishing lost jobs again), over the Redis stores ``job_store`` and
``policy_store`` and the job queue's ``dispatch.Dispatcher`` protocol. See
``docs/service.md``.
"""
