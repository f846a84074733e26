"""The service's worker side: settings, job records, artifact stores and the Celery tasks (one per stage).

Everything here except ``worker.tasks`` is importable by the API process; none of it imports torch.
"""
