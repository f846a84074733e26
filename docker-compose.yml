# The distributed setup: Redis (broker + progress fan-out), PostgreSQL (job records), an S3 server (artifacts),
# the API and a CPU worker; a GPU worker (NVIDIA runtime) and Flower behind profiles. Every setting comes from the
# environment (GARMENTDREAMER_*, see the README's settings table); put overrides in a .env file next to this one.
#
#   GARMENTDREAMER_API_KEYS=change-me GARMENTDREAMER_S3_SECRET_ACCESS_KEY=change-me-too docker compose up --build
#   ... --profile gpu up      also the GPU worker (hosts with an NVIDIA GPU and its container runtime)
#   ... --profile monitoring  also Flower, on 127.0.0.1:5555 only; set FLOWER_BASIC_AUTH=user:password for a login
#   open http://localhost:8000/ (viewer), http://localhost:8000/docs (API)
#
# Images are pinned to the versions the service is tested with; the S3 server and Flower publish on loopback only
# (S3_PUBLISH_ADDRESS=0.0.0.0 exposes presigned downloads to other machines, with a public endpoint URL to match).

x-service-env: &service-env
  GARMENTDREAMER_DATA_DIR: /var/lib/garmentdreamer
  # bodies, the cloth engine's compiled kernels and sewn garments, on each worker's volume: a restarted worker
  # neither recompiles (~2 min) nor sews again what it sewed before
  GARMENTDREAMER_CACHE_DIR: /var/lib/garmentdreamer/cache
  GARMENTDREAMER_DATABASE_URL: postgresql+psycopg2://garmentdreamer:${POSTGRES_PASSWORD:-garmentdreamer}@postgres:5432/garmentdreamer
  GARMENTDREAMER_BROKER_URL: redis://redis:6379/0
  GARMENTDREAMER_REDIS_URL: redis://redis:6379/1
  GARMENTDREAMER_STORE: s3
  GARMENTDREAMER_S3_BUCKET: ${GARMENTDREAMER_S3_BUCKET:-garmentdreamer}
  GARMENTDREAMER_S3_ENDPOINT_URL: http://s3:8333
  # what browsers and SDK clients reach for presigned downloads
  GARMENTDREAMER_S3_PUBLIC_ENDPOINT_URL: ${GARMENTDREAMER_S3_PUBLIC_ENDPOINT_URL:-http://localhost:8333}
  GARMENTDREAMER_S3_ACCESS_KEY_ID: ${GARMENTDREAMER_S3_ACCESS_KEY_ID:-garmentdreamer}
  # no default secret: a well-known one would open every artifact to anyone who reaches the S3 port
  GARMENTDREAMER_S3_SECRET_ACCESS_KEY: ${GARMENTDREAMER_S3_SECRET_ACCESS_KEY:?set GARMENTDREAMER_S3_SECRET_ACCESS_KEY (the S3 server's secret for the service)}
  GARMENTDREAMER_API_KEYS: ${GARMENTDREAMER_API_KEYS:?set GARMENTDREAMER_API_KEYS (comma-separated Bearer keys)}
  GARMENTDREAMER_MAX_ACTIVE_JOBS_PER_KEY: ${GARMENTDREAMER_MAX_ACTIVE_JOBS_PER_KEY:-4}
  GARMENTDREAMER_RATE_LIMIT_PER_MINUTE: ${GARMENTDREAMER_RATE_LIMIT_PER_MINUTE:-600}
  GARMENTDREAMER_STAGE_SOFT_TIME_LIMIT_S: ${GARMENTDREAMER_STAGE_SOFT_TIME_LIMIT_S:-3600}
  GARMENTDREAMER_STAGE_HARD_TIME_LIMIT_S: ${GARMENTDREAMER_STAGE_HARD_TIME_LIMIT_S:-3660}
  GARMENTDREAMER_STAGE_LEASE_S: ${GARMENTDREAMER_STAGE_LEASE_S:-60}
  GARMENTDREAMER_BROKER_VISIBILITY_TIMEOUT_S: ${GARMENTDREAMER_BROKER_VISIBILITY_TIMEOUT_S:-7200}
  # retention: 0 keeps every job until it is deleted; e.g. 2592000 expires ended jobs after 30 days
  GARMENTDREAMER_JOB_RETENTION_S: ${GARMENTDREAMER_JOB_RETENTION_S:-0}
  # webhooks: JSON {"<API key>": "<signing secret>"}; empty: no key may name a callback_url
  GARMENTDREAMER_WEBHOOK_SECRETS: ${GARMENTDREAMER_WEBHOOK_SECRETS:-}
  GARMENTDREAMER_WEBHOOK_ALLOW_PRIVATE: ${GARMENTDREAMER_WEBHOOK_ALLOW_PRIVATE:-false}
  GARMENTDREAMER_WEBHOOK_MAX_ATTEMPTS: ${GARMENTDREAMER_WEBHOOK_MAX_ATTEMPTS:-6}
  GARMENTDREAMER_WEBHOOK_RETRY_S: ${GARMENTDREAMER_WEBHOOK_RETRY_S:-10}
  GARMENTDREAMER_WEBHOOK_TIMEOUT_S: ${GARMENTDREAMER_WEBHOOK_TIMEOUT_S:-5}

x-app-build: &app-build
  context: .
  args:
    TORCH_INDEX_URL: https://download.pytorch.org/whl/cpu
  dockerfile_inline: |
    FROM python:3.11.11-slim-bookworm
    ARG TORCH_INDEX_URL
    RUN apt-get update && apt-get install -y --no-install-recommends nodejs npm libgl1 libglib2.0-0 \
        && rm -rf /var/lib/apt/lists/*
    WORKDIR /app
    COPY package.json package-lock.json ./
    RUN npm ci --omit=dev --no-audit --no-fund || npm ci --no-audit --no-fund
    COPY pyproject.toml README.md ./
    COPY pipeline pipeline
    COPY worker worker
    COPY api api
    COPY sdk sdk
    COPY web web
    RUN pip install --no-cache-dir --index-url "$${TORCH_INDEX_URL}" torch==2.13.0 \
        && pip install --no-cache-dir -e . -e sdk
    ENV GARMENTDREAMER_WEB_DIR=/app/web GARMENTDREAMER_THREE_DIR=/app/node_modules/three
    RUN useradd --create-home garment && mkdir -p /var/lib/garmentdreamer && chown garment /var/lib/garmentdreamer
    USER garment

services:
  redis:
    image: redis:7.4.2-alpine
    restart: unless-stopped
    command: ["redis-server", "--appendonly", "yes"]
    volumes: [redis-data:/data]
    healthcheck:
      test: ["CMD", "redis-cli", "ping"]
      interval: 5s
      retries: 20

  postgres:
    image: postgres:16.6-alpine
    restart: unless-stopped
    environment:
      POSTGRES_USER: garmentdreamer
      POSTGRES_PASSWORD: ${POSTGRES_PASSWORD:-garmentdreamer}
      POSTGRES_DB: garmentdreamer
    volumes: [postgres-data:/var/lib/postgresql/data]
    healthcheck:
      test: ["CMD-SHELL", "pg_isready -U garmentdreamer"]
      interval: 5s
      retries: 20

  s3:
    image: chrislusf/seaweedfs:4.48  # the version the tests run (pip's seaweedfs binary)
    restart: unless-stopped
    command: ["server", "-dir=/data", "-s3", "-s3.port=8333", "-s3.config=/etc/seaweedfs/s3.json"]
    ports: ["${S3_PUBLISH_ADDRESS:-127.0.0.1}:8333:8333"]
    volumes:
      - s3-data:/data
    configs:
      - source: s3-identities
        target: /etc/seaweedfs/s3.json
    healthcheck:
      test: ["CMD-SHELL", "wget -q -O /dev/null http://localhost:8333/status || exit 1"]
      interval: 5s
      retries: 30

  api:
    build: *app-build
    image: garmentdreamer:local
    restart: unless-stopped
    environment: *service-env
    # migrations (and the bucket) first, then the API
    command: ["sh", "-c", "python -m worker.migrate && exec uvicorn --factory api.main:create_app --host 0.0.0.0 --port 8000 --workers 2 --proxy-headers"]
    ports: ["8000:8000"]
    depends_on:
      redis: {condition: service_healthy}
      postgres: {condition: service_healthy}
      s3: {condition: service_healthy}
    healthcheck:
      test: ["CMD", "python", "-c", "import urllib.request; urllib.request.urlopen('http://localhost:8000/readyz')"]
      interval: 10s
      retries: 10

  worker-cpu:
    image: garmentdreamer:local
    restart: unless-stopped
    environment: *service-env
    command: ["celery", "-A", "worker.celery_app:app", "worker", "-Q", "cpu", "-c", "${CPU_WORKER_CONCURRENCY:-2}",
              "-n", "cpu@%h", "-E", "-l", "INFO"]
    healthcheck: &worker-health
      # the worker answers a remote-control ping through the broker: its main process is alive and consuming
      test: ["CMD-SHELL", "celery -A worker.celery_app:app inspect ping -d cpu@$$HOSTNAME --timeout 10 > /dev/null"]
      interval: 30s
      timeout: 20s
      retries: 3
      start_period: 60s
    # SIGTERM starts Celery's warm shutdown: a stage that ends within the grace is kept, a longer one is re-queued
    # from its last finished stage once its lease runs out
    stop_signal: SIGTERM
    stop_grace_period: 2m
    depends_on:
      api: {condition: service_healthy}
    volumes: [work-cpu:/var/lib/garmentdreamer]

  worker-gpu:
    build:
      <<: *app-build
      args:
        TORCH_INDEX_URL: https://download.pytorch.org/whl/cu128
    image: garmentdreamer-gpu:local
    profiles: ["gpu"]  # `docker compose up` works on hosts without a GPU; `--profile gpu` adds this worker
    restart: unless-stopped
    environment: *service-env
    command: ["celery", "-A", "worker.celery_app:app", "worker", "-Q", "gpu", "-c", "1", "-n", "gpu@%h", "-E",
              "-l", "INFO"]
    healthcheck:
      <<: *worker-health
      test: ["CMD-SHELL", "celery -A worker.celery_app:app inspect ping -d gpu@$$HOSTNAME --timeout 10 > /dev/null"]
    stop_signal: SIGTERM
    stop_grace_period: 2m
    runtime: nvidia
    deploy:
      resources:
        reservations:
          devices:
            - driver: nvidia
              count: 1
              capabilities: [gpu]
    depends_on:
      api: {condition: service_healthy}
    volumes: [work-gpu:/var/lib/garmentdreamer]

  flower:
    image: mher/flower:2.0.1
    profiles: ["monitoring"]
    restart: unless-stopped
    environment:
      CELERY_BROKER_URL: redis://redis:6379/0
      FLOWER_PORT: "5555"
      FLOWER_BASIC_AUTH: ${FLOWER_BASIC_AUTH:-}
    # loopback only: Flower can revoke tasks and shut workers down, so it is never on a public port by default
    ports: ["127.0.0.1:5555:5555"]
    depends_on:
      redis: {condition: service_healthy}

configs:
  # The service's one S3 identity may do everything to its own bucket (python -m worker.migrate creates it and
  # writes its CORS rule) and nothing to any other; without a signature nobody reads anything (seaweedfs 4.48).
  s3-identities:
    content: |
      {"identities": [{"name": "garmentdreamer",
        "credentials": [{"accessKey": "${GARMENTDREAMER_S3_ACCESS_KEY_ID:-garmentdreamer}",
                         "secretKey": "${GARMENTDREAMER_S3_SECRET_ACCESS_KEY:?set GARMENTDREAMER_S3_SECRET_ACCESS_KEY}"}],
        "actions": ["Admin:${GARMENTDREAMER_S3_BUCKET:-garmentdreamer}", "Read:${GARMENTDREAMER_S3_BUCKET:-garmentdreamer}",
                    "Write:${GARMENTDREAMER_S3_BUCKET:-garmentdreamer}", "List:${GARMENTDREAMER_S3_BUCKET:-garmentdreamer}",
                    "Tagging:${GARMENTDREAMER_S3_BUCKET:-garmentdreamer}"]}]}

volumes:
  redis-data:
  postgres-data:
  s3-data:
  work-cpu:
  work-gpu:
