# One image for every swarical role: the hub (`hub serve`, `hub record`) and agent hosts (`agent --ids ...`).
# Build from the repository root:  docker build -f deploy/Dockerfile -t swarical .
FROM python:3.11-slim

ENV PYTHONDONTWRITEBYTECODE=1 PYTHONUNBUFFERED=1
WORKDIR /opt/swarical
COPY pyproject.toml README.md ./
COPY swarical ./swarical
COPY planner ./planner
COPY sensing ./sensing
COPY agent ./agent
COPY orchestrator ./orchestrator
RUN pip install --no-cache-dir . && useradd --create-home swarical
USER swarical
WORKDIR /home/swarical
# No default command: compose.yaml (or `docker run swarical hub ...`) says which role a container plays.
CMD ["hub", "--help"]
