# The show of compose.yaml with security on (docs/SECURITY.md): mutual TLS on every link, the router enforcing the
# access list of `hub secure init`, and every service holding only its own key (it mounts its own key, certificate and
# configuration and the CA's certificate, never the CA's key). First make the credentials, in a directory whose
# absolute path every container sees at the same path (the configs name their files absolutely):
#   export SWARICAL_SECURE=$PWD/deploy/secure
#   init: hub secure init $SWARICAL_SECURE --plan builtin:grid --show demo --host a=0-112 --host b=113-224 --listen tls/0.0.0.0:7447 --connect tls/router:7447
#   chown -R 1000 $SWARICAL_SECURE    (the image's user `swarical` must read its key; keys stay mode 0600)
#   docker-compose -p swarical-secure -f deploy/compose.secure.yaml build && docker-compose -p swarical-secure -f deploy/compose.secure.yaml up
# The router (`hub router`, the project's own image) runs with the hub's configuration (its certificate and the access list); the hub is a client of
# it with the same identity (hub-client.json5). Only the router publishes a port (7447, TLS only).
# tests/net/test_deploy_secure.py runs the init line above and checks every command and file against it.
services:
  router:
    image: swarical
    command: ["hub", "router", "--config", "${SWARICAL_SECURE}/hub.json5"]
    volumes:
      - "${SWARICAL_SECURE:?run hub secure init first}/hub.json5:${SWARICAL_SECURE}/hub.json5:ro"
      - "${SWARICAL_SECURE}/hub.key:${SWARICAL_SECURE}/hub.key:ro"
      - "${SWARICAL_SECURE}/hub.pem:${SWARICAL_SECURE}/hub.pem:ro"
      - "${SWARICAL_SECURE}/ca.pem:${SWARICAL_SECURE}/ca.pem:ro"
    ports:
      - "${SWARICAL_PUBLISH:-127.0.0.1}:7447:7447"

  hub:
    build:
      context: ..
      dockerfile: deploy/Dockerfile
    image: swarical
    depends_on:
      - router
      - recorder
    command: ["hub", "serve", "builtin:grid", "--show", "demo", "--mode", "client", "--config", "${SWARICAL_SECURE}/hub-client.json5", "--wait", "60", "--duration", "45", "--expect", "225", "--join-timeout", "120"]
    volumes:
      - "${SWARICAL_SECURE}/hub-client.json5:${SWARICAL_SECURE}/hub-client.json5:ro"
      - "${SWARICAL_SECURE}/hub.key:${SWARICAL_SECURE}/hub.key:ro"
      - "${SWARICAL_SECURE}/hub.pem:${SWARICAL_SECURE}/hub.pem:ro"
      - "${SWARICAL_SECURE}/ca.pem:${SWARICAL_SECURE}/ca.pem:ro"

  recorder:
    image: swarical
    depends_on:
      - router
    command: ["hub", "record", "-o", "/runs/demo.mcap", "--show", "demo", "--config", "${SWARICAL_SECURE}/recorder.json5", "--wait", "60"]
    volumes:
      - ./runs:/runs
      - "${SWARICAL_SECURE}/recorder.json5:${SWARICAL_SECURE}/recorder.json5:ro"
      - "${SWARICAL_SECURE}/recorder.key:${SWARICAL_SECURE}/recorder.key:ro"
      - "${SWARICAL_SECURE}/recorder.pem:${SWARICAL_SECURE}/recorder.pem:ro"
      - "${SWARICAL_SECURE}/ca.pem:${SWARICAL_SECURE}/ca.pem:ro"

  agents-a:
    image: swarical
    depends_on:
      - router
    command: ["agent", "--ids", "0-112", "--show", "demo", "--config", "${SWARICAL_SECURE}/a.json5", "--wait", "120"]
    volumes:
      - "${SWARICAL_SECURE}/a.json5:${SWARICAL_SECURE}/a.json5:ro"
      - "${SWARICAL_SECURE}/a.key:${SWARICAL_SECURE}/a.key:ro"
      - "${SWARICAL_SECURE}/a.pem:${SWARICAL_SECURE}/a.pem:ro"
      - "${SWARICAL_SECURE}/ca.pem:${SWARICAL_SECURE}/ca.pem:ro"

  agents-b:
    image: swarical
    depends_on:
      - router
    command: ["agent", "--ids", "113-224", "--show", "demo", "--config", "${SWARICAL_SECURE}/b.json5", "--wait", "120"]
    volumes:
      - "${SWARICAL_SECURE}/b.json5:${SWARICAL_SECURE}/b.json5:ro"
      - "${SWARICAL_SECURE}/b.key:${SWARICAL_SECURE}/b.key:ro"
      - "${SWARICAL_SECURE}/b.pem:${SWARICAL_SECURE}/b.pem:ro"
      - "${SWARICAL_SECURE}/ca.pem:${SWARICAL_SECURE}/ca.pem:ro"
