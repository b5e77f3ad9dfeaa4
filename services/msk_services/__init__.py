"""The application layer: problem specs, optimizer, evaluators, job storage."""
