# TCFPP service: Redis (stores + broker), the API and training workers.
#   docker compose up --build                  # one worker
#   docker compose up --build --scale worker=4 # four workers (each trains one job at a time)
#   docker compose --profile monitor up --build # also Flower on 127.0.0.1:5555 (task events)
# Set TCFPP_API_KEYS (comma-separated) in the environment or an .env file to require
# `Authorization: Bearer <key>`; without it the API has one anonymous tenant.

x-tcfpp-env: &tcfpp-env
  TCFPP_REDIS_URL: redis://redis:6379/0
  TCFPP_KEY_PREFIX: "tcfpp:"
  TCFPP_API_KEYS: ${TCFPP_API_KEYS:-}
  TCFPP_MAX_TIMESTEPS: ${TCFPP_MAX_TIMESTEPS:-1000000}

services:
  redis:
    image: redis:7-alpine
    # Append-only persistence, and never evict: a job record or policy must not vanish
    # because memory ran short (writes fail loudly instead).
    command:
      - redis-server
      - --appendonly
      - "yes"
      - --appendfsync
      - everysec
      - --maxmemory-policy
      - noeviction
    volumes:
      - redis-data:/data
    healthcheck:
      test: ["CMD", "redis-cli", "ping"]
      interval: 5s
      timeout: 3s
      retries: 10
    restart: unless-stopped

  api:
    build: .
    image: tcfpp:latest
    command: ["tcfpp", "serve", "--host", "0.0.0.0", "--port", "8000", "--workers", "2"]
    environment:
      <<: *tcfpp-env
    ports:
      - "8000:8000"
    depends_on:
      redis:
        condition: service_healthy
    healthcheck:
      test: ["CMD", "python", "-c", "import urllib.request; urllib.request.urlopen('http://127.0.0.1:8000/healthz')"]
      interval: 10s
      timeout: 3s
      retries: 5
    restart: unless-stopped

  worker:
    image: tcfpp:latest
    command: ["tcfpp", "worker", "--concurrency", "1"]
    environment:
      <<: *tcfpp-env
    depends_on:
      redis:
        condition: service_healthy
      api:
        condition: service_started
    # Warm shutdown lets a running job finish; past this its message is redelivered.
    stop_grace_period: 60s
    restart: unless-stopped

  # Optional (profile "monitor"): Flower shows the workers and every task's events (sent,
  # received, started, succeeded, ...). It loads the workers' Celery app, so it shares
  # their broker, key prefix and queue. Bound to localhost: Flower's UI can revoke tasks,
  # put a proxy with authentication in front of it before exposing it.
  flower:
    profiles: ["monitor"]
    build:
      context: .
      args:
        EXTRAS: "[monitor]"
    image: tcfpp-monitor:latest
    command: ["celery", "--app", "worker.tasks", "flower", "--address=0.0.0.0", "--port=5555"]
    environment:
      <<: *tcfpp-env
    ports:
      - "127.0.0.1:5555:5555"
    depends_on:
      redis:
        condition: service_healthy
    restart: unless-stopped

volumes:
  redis-data:
