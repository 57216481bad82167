"""The HTTP edge: FastAPI app (``api.app:create_app``), one router per resource."""
