"""The HTTP layer: FastAPI routers over the services (`create_app` builds the application)."""

from pacinglab.api.app import create_app

__all__ = ["create_app"]
