#!/bin/sh
# One agent machine of a multi-host show: its first agent process is this machine's Zenoh router (local agents reach
# it on loopback, it links to the hub), further processes on the machine connect to it.
# usage: deploy/agent-host.sh HUB_HOST SHOW IDS [IDS ...]    e.g. deploy/agent-host.sh 10.0.0.1 demo 0-112 113-224
set -eu
HUB_HOST=${1:?hub address}; SHOW=${2:?show name}; shift 2
[ $# -ge 1 ] || { echo "usage: $0 HUB_HOST SHOW IDS [IDS ...]" >&2; exit 2; }
FIRST=$1; shift
agent --ids "$FIRST" --show "$SHOW" --mode router --listen tcp/127.0.0.1:7447 --connect "tcp/$HUB_HOST:7447" \
    --wait 120 &
PIDS=$!
for IDS in "$@"; do
    agent --ids "$IDS" --show "$SHOW" --connect tcp/127.0.0.1:7447 --wait 120 &
    PIDS="$PIDS $!"
done
trap 'kill $PIDS 2>/dev/null' INT TERM
STATUS=0
for PID in $PIDS; do wait "$PID" || STATUS=$?; done
exit $STATUS
