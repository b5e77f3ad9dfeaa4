"""FastAPI app: HTTP schemas, routes, server-sent events (issue: job API)."""
