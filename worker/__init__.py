"""The queue edge: the Celery app (``worker.celery_app``) and its thin tasks (``worker.tasks``)."""
