# DUPLEX with PostgreSQL and Redis: `docker compose -f docker/compose.yaml up -d --build`,
# more workers with `--scale worker=N`. Read docker/README.md first: on 0.0.0.0 the API needs a
# key for every request (DUPLEX_AUTH=auto means keys off loopback), so create one.
name: duplex

# The three DUPLEX services run the same image with the same settings; only the command differs.
x-duplex: &duplex
  image: duplex:local
  build:
    context: ..
    dockerfile: docker/Dockerfile
  # The planner wheel (up-fast-downward) has no Linux arm64 build.
  platform: linux/amd64
  # tini as PID 1 reaps the planner processes a timeout kills.
  init: true
  environment:
    - DATABASE_URL=postgresql+asyncpg://duplex:${POSTGRES_PASSWORD:-duplex}@postgres:5432/duplex
    - REDIS_URL=redis://redis:6379/0
    # Passed through from the shell (or docker/.env) when set there, left unset otherwise, so
    # the defaults of app/config.py apply: the offline extractor when no fast model is named.
    - DUPLEX_FAST_LLM_BASE_URL
    - DUPLEX_FAST_LLM_MODEL
    - DUPLEX_FAST_LLM_API_KEY
    - DUPLEX_SLOW_LLM_BASE_URL
    - DUPLEX_SLOW_LLM_MODEL
    - DUPLEX_SLOW_LLM_API_KEY
    - DUPLEX_LLM_TIMEOUT_S
    - DUPLEX_LLM_MAX_RETRIES
    - DUPLEX_MAX_REPAIR_ROUNDS
    - DUPLEX_FAST_PLANNER_TIME_LIMIT_S
    - DUPLEX_SLOW_PLANNER_TIME_LIMIT_S
    - DUPLEX_PLANNER_MEMORY_LIMIT_MB
    - DUPLEX_PLANNER_CONCURRENCY
    - DUPLEX_WORKER_CONCURRENCY
    - DUPLEX_WEBHOOK_SECRET
    - DUPLEX_LOG_LEVEL

services:
  postgres:
    image: postgres:16-alpine
    environment:
      POSTGRES_USER: duplex
      POSTGRES_DB: duplex
      POSTGRES_PASSWORD: ${POSTGRES_PASSWORD:-duplex}
    volumes:
      - pgdata:/var/lib/postgresql/data
    # No published port: only the services of this project reach the database.
    healthcheck:
      test: ["CMD", "pg_isready", "-U", "duplex", "-d", "duplex"]
      interval: 5s
      timeout: 5s
      retries: 10
    restart: unless-stopped

  redis:
    image: redis:7-alpine
    # The queue only: job state lives in PostgreSQL and the sweeper re-enqueues what a lost
    # Redis forgot, so Redis keeps no volume.
    healthcheck:
      test: ["CMD", "redis-cli", "ping"]
      interval: 5s
      timeout: 5s
      retries: 10
    restart: unless-stopped

  migrate:
    <<: *duplex
    command: ["duplex", "migrate"]
    depends_on:
      postgres:
        condition: service_healthy
    # One-shot: the image's HTTP healthcheck means nothing here.
    healthcheck:
      disable: true
    restart: "no"

  api:
    <<: *duplex
    command: ["duplex", "serve", "--host", "0.0.0.0", "--port", "8000"]
    depends_on:
      migrate:
        condition: service_completed_successfully
      postgres:
        condition: service_healthy
      redis:
        condition: service_healthy
    ports:
      - "8000:8000"
    healthcheck:
      test: ["CMD", "python", "-c", "import urllib.request; urllib.request.urlopen('http://127.0.0.1:8000/healthz', timeout=4)"]
      interval: 30s
      timeout: 5s
      start_period: 20s
      retries: 3
    restart: unless-stopped

  worker:
    <<: *duplex
    command: ["duplex", "worker"]
    depends_on:
      migrate:
        condition: service_completed_successfully
      postgres:
        condition: service_healthy
      redis:
        condition: service_healthy
    # Scaled with --scale worker=N: no container_name and no published ports, which would
    # clash between replicas. It serves no HTTP, so the image's healthcheck is off.
    healthcheck:
      disable: true
    restart: unless-stopped

volumes:
  pgdata:
