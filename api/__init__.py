"""The FastAPI app: routes under ``/v1``, health and metrics, and the web viewer. Never imports torch."""
