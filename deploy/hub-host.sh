#!/bin/sh
# The hub machine of a multi-host show: the hub is the Zenoh router every agent host links to, and it records.
# usage: deploy/hub-host.sh PLAN SHOW EXPECT [DURATION_S]     e.g. deploy/hub-host.sh builtin:grid demo 225 60
set -eu
PLAN=${1:?plan file or builtin:NAME}; SHOW=${2:?show name}; EXPECT=${3:?number of FLSs}; DURATION=${4:-60}
mkdir -p runs
exec hub serve "$PLAN" --show "$SHOW" --expect "$EXPECT" --duration "$DURATION" --join-timeout 120 \
    --listen tcp/0.0.0.0:7447 --record "runs/$SHOW.mcap"
