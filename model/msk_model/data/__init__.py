"""Committed model tables derived by the project's own tools (see tools/)."""
