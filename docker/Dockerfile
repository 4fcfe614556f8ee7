# One image for every DUPLEX process: the API (default CMD), the arq worker (`duplex worker`)
# and the one-shot migration (`duplex migrate`). Build from the repository root:
#   docker build -f docker/Dockerfile -t duplex:local .
# The planner comes with the Python dependencies: the up-fast-downward wheel ships a compiled
# Fast Downward. Its only Linux wheel is manylinux x86_64, so the image is linux/amd64 (on an
# arm64 host, build and run it with --platform linux/amd64).

# ---- build: a virtual environment with the project installed -------------------------------
FROM python:3.11-slim AS build

ENV PIP_NO_CACHE_DIR=1 \
    PIP_DISABLE_PIP_VERSION_CHECK=1
RUN python -m venv /opt/venv
ENV PATH=/opt/venv/bin:$PATH
WORKDIR /src

# Dependencies first, exactly the locked set that ./run installs (pinned with hashes, see
# tools/lock.py): a change to the code then reuses this layer instead of downloading the
# planner wheel again, and the image's versions do not depend on the day it is built.
COPY requirements/service.lock ./requirements/service.lock
RUN pip install --require-hashes --no-deps -r requirements/service.lock

COPY pyproject.toml ./
COPY app ./app
COPY workers ./workers
# Built with the locked setuptools from the layer above, not a fresh download.
RUN pip install --no-deps --no-build-isolation .

# ---- runtime ------------------------------------------------------------------------------
FROM python:3.11-slim

# The package is installed (not editable), so the data folders it reads are named here:
# without DUPLEX_DOMAINS_DIR it would look for domains/ next to site-packages/app, and without
# DUPLEX_MIGRATIONS_DIR `duplex migrate` would look for ./migrations.
ENV PATH=/opt/venv/bin:$PATH \
    PYTHONDONTWRITEBYTECODE=1 \
    PYTHONUNBUFFERED=1 \
    DUPLEX_DOMAINS_DIR=/app/domains \
    DUPLEX_MIGRATIONS_DIR=/app/migrations

# A fixed uid, so volume permissions do not depend on the build. Its home /data is the only
# writable folder of the image: the working directory, where the embedded SQLite default
# (./duplex.db) lands when no DATABASE_URL is given.
RUN useradd --system --uid 10001 --user-group --create-home --home-dir /data \
        --shell /usr/sbin/nologin duplex

COPY --from=build /opt/venv /opt/venv
# Owned by root and read-only for the service user: the code and data cannot be rewritten by
# the process that serves requests.
COPY domains /app/domains
COPY migrations /app/migrations
# For the alembic CLI (`alembic -c /app/alembic.ini history`); the service migrates in code.
COPY alembic.ini /app/alembic.ini

WORKDIR /data
USER duplex

# Fail the build, not the first request: import the API and the worker (a dependency missing
# from pyproject.toml shows here), and, as the service user, solve and validate every built-in
# domain's worked example with the real Fast Downward (a few seconds).
RUN python -c "import app.main, workers.main; from app.config import Settings; from app.planning.domains.library import load_library; from app.planning.downward.solve import planner_paths; print(planner_paths().search_binary); print(len(load_library(Settings().domains_dir, validate=True)), 'domains solve')"

EXPOSE 8000
# No curl in the slim image: the standard library makes the request. urlopen raises on a
# non-2xx answer or no answer, so the exit status is non-zero exactly when the API is unhealthy.
HEALTHCHECK --interval=30s --timeout=5s --start-period=20s --retries=3 \
    CMD ["python", "-c", "import urllib.request; urllib.request.urlopen('http://127.0.0.1:8000/healthz', timeout=4)"]

# Binding 0.0.0.0 needs at least one API key in the database (see docker/README.md).
CMD ["duplex", "serve", "--host", "0.0.0.0", "--port", "8000"]
