# One show on one Docker host: a Zenoh router, the hub, the recorder and two agent hosts (225 FLSs in all).
# docker compose -f deploy/compose.yaml up --build    (the recording lands in deploy/runs/)
# Everything talks through the router; only the router publishes a port (7447), for viewers and remote agent hosts.
# The plan: builtin:grid is planned by the hub on start (225 FLSs; the agents' id ranges must cover exactly those,
# tests/net/test_deploy.py checks it: for another shape see `hub plan SHAPE -o x.npz && hub inspect x.npz`).
name: swarical

services:
  router:
    image: eclipse/zenoh:1.10.2
    command: ["--config", "/etc/zenoh/router.json5"]
    volumes:
      - ./zenoh/router.json5:/etc/zenoh/router.json5:ro
    ports:
      - "7447:7447"

  hub:
    build:
      context: ..
      dockerfile: deploy/Dockerfile
    image: swarical
    depends_on:
      - router
      - recorder
    command: ["hub", "serve", "builtin:grid", "--show", "demo", "--mode", "client", "--connect", "tcp/router:7447", "--duration", "60", "--expect", "225", "--join-timeout", "120"]

  recorder:
    image: swarical
    depends_on:
      - router
    command: ["hub", "record", "-o", "/runs/demo.mcap", "--show", "demo", "--connect", "tcp/router:7447"]
    volumes:
      - ./runs:/runs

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
