# TCFPP service: Redis (stores + broker), the API and training workers.
#   docker compose up --build                  # one worker
#   docker compose up --build --scale worker=4 # four workers (each trains one job at a time)
#   docker compose --profile monitor up --build # also Flower on 127.0.0.1:5555 (task events)
# Set TCFPP_API_KEYS (comma-separated, or a JSON list) in the environment or an .env file
# to require `Authorization: Bearer <key>`; without it the API has one anonymous tenant.
# The API is published on the host's loopback only (TCFPP_PUBLISH_ADDR, default
# 127.0.0.1); to publish it on every interface set TCFPP_PUBLISH_ADDR=0.0.0.0, which the
# API refuses without TCFPP_API_KEYS (its container exits with the reason).
# TCFPP_REDIS_PASSWORD is required (compose refuses to start without it): Redis asks every
# client for it. TCFPP_REDIS_MAXMEMORY (default 2gb) bounds Redis's memory.

x-tcfpp-env: &tcfpp-env
  TCFPP_REDIS_URL: redis://:${TCFPP_REDIS_PASSWORD:?set TCFPP_REDIS_PASSWORD}@redis:6379/0
  TCFPP_KEY_PREFIX: "tcfpp:"
  TCFPP_API_KEYS: ${TCFPP_API_KEYS:-}
  TCFPP_PUBLIC_ADDR: ${TCFPP_PUBLISH_ADDR:-127.0.0.1}
  TCFPP_MAX_TIMESTEPS: ${TCFPP_MAX_TIMESTEPS:-1000000}

services:
  redis:
    image: redis:7-alpine
    # Append-only persistence, a memory limit, and never evict: a job record or policy must
    # not vanish because memory ran short (writes fail instead, and the API answers 503).
    command:
      - redis-server
      - --appendonly
      - "yes"
      - --appendfsync
      - everysec
      - --maxmemory
      - ${TCFPP_REDIS_MAXMEMORY:-2gb}
      - --maxmemory-policy
      - noeviction
      - --requirepass
      - ${TCFPP_REDIS_PASSWORD:?set TCFPP_REDIS_PASSWORD}
    environment:
      REDISCLI_AUTH: ${TCFPP_REDIS_PASSWORD:?set TCFPP_REDIS_PASSWORD}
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
      - "${TCFPP_PUBLISH_ADDR:-127.0.0.1}:8000:8000"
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
    # Warm shutdown hands a running job back at once (queued again, not counted as a
    # redelivery; the next worker resumes it from its checkpoint).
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
