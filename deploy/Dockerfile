# One image for every swarical role: the router (`hub router`), the hub (`hub serve`), the recorder (`hub record`)
# and agent hosts (`agent --ids ...`).
# Build from the repository root:  docker build -f deploy/Dockerfile -t swarical .
# BASE is any Debian-like image with python3 (>= 3.11) and its venv module: python:3.11-slim by default, or a local
# image where no registry can be reached (deploy/test-compose.sh makes one with debootstrap). The package goes into a
# venv, so a distribution's python (which refuses a root `pip install`) works as well as the python image's.
ARG BASE=python:3.11-slim
FROM ${BASE}

ENV PYTHONDONTWRITEBYTECODE=1 PYTHONUNBUFFERED=1 PATH=/opt/venv/bin:$PATH
WORKDIR /opt/swarical
COPY pyproject.toml README.md ./
COPY swarical ./swarical
COPY planner ./planner
COPY sensing ./sensing
COPY agent ./agent
COPY orchestrator ./orchestrator
# The cores' compiled loops (numba) are compiled once here, into a cache the agents' user owns, so that no container
# compiles them at its first show (agent/core/pose_delivery.py `warm_up`).
ENV NUMBA_CACHE_DIR=/opt/numba-cache
RUN python3 -m venv /opt/venv && /opt/venv/bin/pip install --no-cache-dir . \
    && useradd --create-home --uid 1000 swarical \
    && mkdir /runs && chown swarical /runs \
    && cd / && /opt/venv/bin/python -c "from agent.core.pose_delivery import warm_up; warm_up()" \
    && chown -R swarical /opt/numba-cache
# /runs belongs to the recorder's user: a named volume mounted there starts with that owner (compose.yaml)
USER swarical
WORKDIR /home/swarical
# No default command: compose.yaml (or `docker run swarical hub ...`) says which role a container plays.
CMD ["hub", "--help"]
