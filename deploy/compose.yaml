# One show on one Docker host: a Zenoh router, the hub, the recorder and two agent hosts of 200 FLSs each.
# docker compose -f deploy/compose.yaml up --build    (the recording lands in deploy/runs/)
# Everything talks through the router; only the router publishes a port (7447), for viewers and remote agent hosts.
# The plan: builtin:chess is planned by the hub on start; its size must cover the agents' id ranges (400 FLSs here:
# check with `hub plan builtin:chess -o chess.npz && hub inspect chess.npz`, or mount a plan file instead).
name: swarical

services:
  router:
    image: eclipse/zenoh:1.1.0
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
    command: ["hub", "serve", "builtin:chess", "--show", "demo", "--mode", "client", "--connect", "tcp/router:7447", "--duration", "60", "--expect", "400", "--join-timeout", "120"]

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
    command: ["agent", "--ids", "0-199", "--show", "demo", "--connect", "tcp/router:7447", "--wait", "120"]

  agents-b:
    image: swarical
    depends_on:
      - router
    command: ["agent", "--ids", "200-399", "--show", "demo", "--connect", "tcp/router:7447", "--wait", "120"]
