"""The simulation system in a browser: an HTTP API (FastAPI) and the page it serves."""

from .app import STATIC_FILES, WebConfig, create_app

__all__ = ["WebConfig", "create_app", "STATIC_FILES"]
