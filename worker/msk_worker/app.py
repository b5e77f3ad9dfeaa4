"""The worker entry point: ``celery -A msk_worker.app worker -Q msk.simulations``.

Importing this module reads the environment (msk_worker.settings) once and
builds ``app``; nothing else in the project imports it.
"""

from __future__ import annotations

from msk_worker.celery_app import create_app
from msk_worker.settings import WorkerSettings

settings = WorkerSettings.from_env()
app = create_app(settings)
