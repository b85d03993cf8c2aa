# One show on one Docker host: a Zenoh router, the hub, the recorder and two agent hosts (225 FLSs in all), every one
# of them the project's own image (deploy/Dockerfile). Valid for docker-compose 1.29 and docker compose v2; name the
# project with -p (compose 1.29 rejects a top-level `name:`):
#   docker-compose -p swarical -f deploy/compose.yaml build     (1.29 tries to pull before it builds: build first)
#   docker-compose -p swarical -f deploy/compose.yaml up
# The recording lands in the named volume `runs` (/runs/demo.mcap in the recorder). Everything talks through the
# router; only the router publishes a port (7447), on 127.0.0.1 unless SWARICAL_PUBLISH says otherwise (0.0.0.0 for
# remote agent hosts). SWARICAL_BASE: the image to build on (default python:3.11-slim); SWARICAL_BUILD_NETWORK: the
# build's network (default: docker's default). deploy/test-compose.sh runs this file for real.
# The plan: builtin:grid is planned by the hub on start (225 FLSs; the agents' id ranges must cover exactly those,
# tests/net/test_deploy.py checks it: for another shape see `hub plan SHAPE -o x.npz && hub inspect x.npz`).

services:
  router:
    build:
      context: ..
      dockerfile: deploy/Dockerfile
      network: "${SWARICAL_BUILD_NETWORK:-default}"
      args:
        BASE: "${SWARICAL_BASE:-python:3.11-slim}"
    image: swarical
    command: ["hub", "router", "--config", "/etc/swarical/router.json5"]
    volumes:
      - ./zenoh/router.json5:/etc/swarical/router.json5:ro
    ports:
      - "${SWARICAL_PUBLISH:-127.0.0.1}:7447:7447"

  hub:
    image: swarical
    depends_on:
      - router
      - recorder
    command: ["hub", "serve", "builtin:grid", "--show", "demo", "--mode", "client", "--connect", "tcp/router:7447", "--wait", "60", "--duration", "45", "--expect", "225", "--join-timeout", "120"]

  recorder:
    image: swarical
    depends_on:
      - router
    command: ["hub", "record", "-o", "/runs/demo.mcap", "--show", "demo", "--connect", "tcp/router:7447", "--wait", "60"]
    volumes:
      - runs:/runs

  agents-a:
    image: swarical
    depends_on:
      - router
    command: ["agent", "--ids", "0-112", "--show", "demo", "--connect", "tcp/router:7447", "--wait", "120"]

  agents-b:
    image: swarical
    depends_on:
      - router
    command: ["agent", "--ids", "113-224", "--show", "demo", "--connect", "tcp/router:7447", "--wait", "120"]

volumes:
  runs:
    driver: local
