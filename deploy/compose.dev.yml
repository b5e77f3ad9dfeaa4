# Development override: publish Redis on the host's loopback so that a solve on the host
# can fan out to containerised workers:
#   docker compose -f docker-compose.yml -f deploy/compose.dev.yml up -d --scale worker=2 redis worker
#   .venv/bin/msk solve examples/paper-squat-jump.json --out runs/paper --broker redis://127.0.0.1:6379/0
services:
  redis:
    ports:
      - "127.0.0.1:${MSK_REDIS_PORT:-6379}:6379"
