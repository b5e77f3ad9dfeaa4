"""The API's routes, one router per tag: ``meta`` (service), ``jobs``, ``results``,
``events`` and the ``dashboard``."""
