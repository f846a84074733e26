"""Client for the GarmentDreamer service: ``Client`` / ``AsyncClient`` and the ``garmentdreamer-client`` command."""

from garmentdreamer_client.client import AsyncClient, Client
from garmentdreamer_client.errors import ApiError
from garmentdreamer_client.models import (Artifact, Event, Job, JobError, JobPage, Output, StageRun, Waiting,
                                         WebhookDelivery)

__all__ = ["ApiError", "Artifact", "AsyncClient", "Client", "Event", "Job", "JobError", "JobPage", "Output",
           "StageRun", "Waiting", "WebhookDelivery"]
