# msk-opt on one machine: Redis (broker + results), PostgreSQL (jobs), the API, the
# coordinator (runs the SQP of queued jobs) and simulation workers.
#
#   docker compose up -d --build                    # everything, one worker
#   docker compose up -d --scale worker=4           # four workers (no fixed names or ports)
#   docker compose --profile monitoring up -d       # plus Flower on 127.0.0.1:5555
#
# Settings are environment variables read once at start (worker/msk_worker/settings.py).
# MSK_WORKER_THREADS x worker replicas should not exceed the machine's cores.
name: msk-opt

x-env: &env
  # results go to the broker's Redis too (MSK_RESULT_BACKEND unset): every coordinator
  # and worker must agree on it, and the default is the one nobody can get wrong
  MSK_BROKER_URL: redis://redis:6379/0
  MSK_QUEUE: msk.simulations
  MSK_DATABASE_URL: postgresql://msk:${POSTGRES_PASSWORD:-msk}@postgres:5432/msk

x-app: &app
  image: ${MSK_IMAGE:-msk-opt:latest}
  build:
    context: .
    dockerfile: deploy/Dockerfile
  restart: unless-stopped
  environment:
    <<: *env
  depends_on:
    redis:
      condition: service_healthy

services:
  redis:
    image: redis:7.4-alpine
    # a broker must never drop a message to make room: no eviction, and a fixed ceiling
    command: ["redis-server", "--maxmemory", "1gb", "--maxmemory-policy", "noeviction",
              "--appendonly", "yes", "--save", ""]
    restart: unless-stopped
    volumes:
      - redis-data:/data
    healthcheck:
      test: ["CMD", "redis-cli", "ping"]
      interval: 5s
      timeout: 3s
      retries: 10

  postgres:
    image: postgres:16-alpine
    restart: unless-stopped
    environment:
      POSTGRES_USER: msk
      POSTGRES_PASSWORD: ${POSTGRES_PASSWORD:-msk}
      POSTGRES_DB: msk
    volumes:
      - postgres-data:/var/lib/postgresql/data
    healthcheck:
      test: ["CMD-SHELL", "pg_isready -U msk -d msk"]
      interval: 5s
      timeout: 3s
      retries: 10

  api:
    <<: *app
    # distributed mode (MSK_BROKER_URL is set): serves the API and dashboard; the
    # coordinator and workers run the jobs. Set MSK_API_TOKEN to guard every POST.
    command: ["msk", "serve", "--host", "0.0.0.0", "--port", "8000"]
    environment:
      <<: *env
      MSK_API_TOKEN: ${MSK_API_TOKEN:-}
      # Host names served besides localhost and 127.0.0.1 (comma-separated), e.g. the
      # name this machine is reached by when the port is published beyond loopback
      MSK_ALLOWED_HOSTS: ${MSK_ALLOWED_HOSTS:-}
    ports:
      - "127.0.0.1:${MSK_API_PORT:-8000}:8000"
    depends_on:
      redis:
        condition: service_healthy
      postgres:
        condition: service_healthy
    healthcheck:
      test: ["CMD", "python", "-c",
             "import urllib.request; urllib.request.urlopen('http://127.0.0.1:8000/health', timeout=3)"]
      interval: 10s
      timeout: 5s
      retries: 5
      start_period: 20s

  coordinator:
    <<: *app
    # run directories (SQP state after every iteration) survive a restart on a volume;
    # results, exports and replays go to PostgreSQL
    command: ["msk", "coordinator", "--runs", "/var/lib/msk/runs"]
    volumes:
      - coordinator-runs:/var/lib/msk/runs
    depends_on:
      redis:
        condition: service_healthy
      postgres:
        condition: service_healthy
      worker:
        condition: service_started

  worker:
    <<: *app
    command: ["msk", "worker", "--concurrency", "1"]
    environment:
      <<: *env
      MSK_WORKER_THREADS: ${MSK_WORKER_THREADS:-2}
    # longer than a message may run (MSK_TASK_TIME_LIMIT_S, 600 s): a stopped worker
    # finishes its batch (warm shutdown) instead of losing it
    stop_signal: SIGTERM
    stop_grace_period: 11m
    healthcheck:
      test: ["CMD-SHELL", "celery -A msk_worker.app inspect ping -d celery@$$HOSTNAME --timeout 5"]
      interval: 30s
      timeout: 10s
      retries: 3
      start_period: 30s

  flower:
    <<: *app
    profiles: ["monitoring"]
    command: ["celery", "-A", "msk_worker.app", "flower", "--port=5555"]
    ports:
      - "127.0.0.1:${MSK_FLOWER_PORT:-5555}:5555"

volumes:
  redis-data:
  postgres-data:
  coordinator-runs:
