"""The Celery application factory: configuration from settings, the task registered."""

from __future__ import annotations

from celery import Celery

from msk_worker.settings import WorkerSettings
from msk_worker.tasks import Budget, register


def create_app(settings: WorkerSettings, *, main: str = "msk") -> Celery:
    """A configured Celery app with the evaluation task (nothing is connected yet)."""
    app = Celery(main)
    app.conf.update(settings.celery_config())
    register(app, threads=settings.threads,
             budget=Budget(settings.max_steps_per_simulation,
                           settings.max_simulations_per_message))
    return app
