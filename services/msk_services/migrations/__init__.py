"""Alembic migrations of the SQL job store (``msk_services.sqlstore`` runs them on open)."""
