"""Distributed evaluation on Celery workers over Redis (docs/decisions/0011).

- ``settings``: WorkerSettings (environment read once, at an entry point) and the
  Celery configuration they imply.
- ``celery_app.create_app``: a configured app with the evaluation task;
  ``app``: the worker entry point (``celery -A msk_worker.app worker``).
- ``tasks``: the task body (a batch of simulations of one spec).
- ``codec``: batches and results as exact JSON payloads.
- ``evaluator.CeleryEvaluator``: the coordinator's Evaluator (split, send, collect,
  resend what is lost or late).
- ``run``: ``msk worker``; ``local``: worker processes on this machine, for tests and
  benchmarks; ``bench``: ``msk bench distributed``.

Importing this package imports none of them (and reads no environment).
"""
