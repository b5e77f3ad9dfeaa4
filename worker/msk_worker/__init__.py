"""Celery app and tasks, and the Celery-backed evaluator (issue: distributed evaluation)."""
