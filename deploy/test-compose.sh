#!/usr/bin/env bash
# Runs deploy/compose.yaml for real, from nothing, and measures the show it recorded.
#
# Needs root and apt (Debian bookworm). Installs docker.io, docker-compose and debootstrap if missing, starts a
# dockerd of its own (own data root, exec root and socket under a temporary folder; stopped and removed on exit),
# makes a base image without any image registry (debootstrap --variant=minbase bookworm + docker import, with this
# host's trusted CA certificates copied in so that pip inside the build trusts what the host's pip trusts), builds
# the project's image with `docker-compose build`, runs the show with `docker-compose up`, and checks with
# `hub metrics` that the recording holds a converged show.
#
# The show's containers sit on a local bridge of this dockerd with no NAT (--iptables=false --ip-masq=false): they
# can reach each other and nothing else. Only the build uses the host's network (pip and the Debian mirror); the
# router's port is published on 127.0.0.1 only.
#
# The debootstrapped rootfs (without the certificates) is kept in CACHE_DIR (default /var/cache/swarical-compose) and
# reused for 7 days: on a fresh machine the script does everything from nothing, a second run saves the debootstrap.
#
# usage: deploy/test-compose.sh   (env: FRESH=1 ignores the cached rootfs; KEEP=1 keeps the temporary folder;
#                                  TIMEOUT_S bounds the show, default 300)
set -euo pipefail
REPO=$(cd "$(dirname "$0")/.." && pwd)
PROJECT=swarical-test
TIMEOUT_S=${TIMEOUT_S:-300}
START=$(date +%s)
say() { echo "test-compose: [$(( $(date +%s) - START )) s] $*" >&2; }
fail() { say "FAILED: $*"; exit 1; }

[ "$(id -u)" = 0 ] || fail "needs root (its own dockerd, debootstrap)"
need=()
command -v dockerd >/dev/null || need+=(docker.io)
command -v docker-compose >/dev/null || need+=(docker-compose)
command -v debootstrap >/dev/null || need+=(debootstrap)
if [ ${#need[@]} -gt 0 ]; then
    say "installing ${need[*]} with apt-get"
    apt-get update -qq
    DEBIAN_FRONTEND=noninteractive apt-get install -y -qq "${need[@]}" >/dev/null
fi
# Debian's client goes with Debian's daemon (another docker client may come first on PATH)
DOCKER=/usr/bin/docker
[ -x "$DOCKER" ] || DOCKER=$(command -v docker)

WORK=$(mktemp -d /var/tmp/swarical-compose.XXXXXX)
export DOCKER_HOST="unix://$WORK/docker.sock"
DOCKERD_PID=
cleanup() {
    local rc=$?
    if [ -n "$DOCKERD_PID" ]; then
        if [ $rc -ne 0 ] && [ -e "$WORK/docker.sock" ]; then
            docker-compose -p "$PROJECT" -f "$REPO/deploy/compose.yaml" logs --no-color --tail 40 >&2 2>/dev/null || true
        fi
        docker-compose -p "$PROJECT" -f "$REPO/deploy/compose.yaml" down -v --timeout 10 >/dev/null 2>&1 || true
        kill "$DOCKERD_PID" 2>/dev/null || true
        for _ in $(seq 1 100); do kill -0 "$DOCKERD_PID" 2>/dev/null || break; sleep 0.2; done
        kill -9 "$DOCKERD_PID" 2>/dev/null || true
    fi
    # dockerd unmounts its overlays on a clean stop; anything left mounted under WORK is unmounted before removal
    grep -o " $WORK/[^ ]*" /proc/mounts | sort -r | while read -r m; do umount -l "$m" 2>/dev/null || true; done
    if [ "${KEEP:-0}" = 1 ]; then say "kept $WORK"; else rm -rf "$WORK"; fi
    exit $rc
}
trap cleanup EXIT
trap 'exit 130' INT TERM

say "starting dockerd (data root $WORK/data, socket $WORK/docker.sock)"
dockerd --data-root "$WORK/data" --exec-root "$WORK/exec" --pidfile "$WORK/dockerd.pid" \
    --host "$DOCKER_HOST" --storage-driver=overlay2 --bridge=none --iptables=false --ip-masq=false \
    >"$WORK/dockerd.log" 2>&1 &
DOCKERD_PID=$!
for _ in $(seq 1 150); do "$DOCKER" version >/dev/null 2>&1 && break; sleep 0.2; done
"$DOCKER" version >/dev/null 2>&1 || { tail -20 "$WORK/dockerd.log" >&2; fail "dockerd did not start"; }

# The mirror apt already uses (deb822 .sources or a one-line sources.list)
MIRROR=$(grep -hE '^URIs:' /etc/apt/sources.list.d/*.sources 2>/dev/null | awk '{print $2}' | grep -v security | head -1)
[ -n "$MIRROR" ] || MIRROR=$(grep -hE '^deb ' /etc/apt/sources.list 2>/dev/null | awk '{print $2}' | grep -v security | head -1)
[ -n "$MIRROR" ] || fail "no Debian mirror in apt's sources"
CACHE_DIR=${CACHE_DIR:-/var/cache/swarical-compose}
CACHED_ROOTFS="$CACHE_DIR/bookworm-python-rootfs.tar"
if [ "${FRESH:-0}" != 1 ] && [ -n "$(find "$CACHED_ROOTFS" -mtime -7 2>/dev/null)" ]; then
    say "base rootfs from $CACHED_ROOTFS (debootstrap of under 7 days ago; FRESH=1 makes a new one)"
    mkdir "$WORK/rootfs" && tar -C "$WORK/rootfs" -xf "$CACHED_ROOTFS"
else
    say "debootstrap --variant=minbase bookworm from $MIRROR"
    debootstrap --variant=minbase --include=python3,python3-venv,ca-certificates bookworm "$WORK/rootfs" "$MIRROR" \
        >"$WORK/debootstrap.log" 2>&1 || { tail -20 "$WORK/debootstrap.log" >&2; fail "debootstrap"; }
    rm -rf "$WORK/rootfs/var/cache/apt/archives/"*.deb "$WORK/rootfs/var/lib/apt/lists/"*
    mkdir -p "$CACHE_DIR" && tar -C "$WORK/rootfs" -cf "$CACHED_ROOTFS.tmp" . && mv "$CACHED_ROOTFS.tmp" "$CACHED_ROOTFS"
fi
# this host's trusted CA certificates (pip in the build must trust the same ones): copied at every run, never cached
# nor committed
cp /etc/ssl/certs/ca-certificates.crt "$WORK/rootfs/etc/ssl/certs/ca-certificates.crt"
tar -C "$WORK/rootfs" -c . | "$DOCKER" import --change 'ENV PIP_CERT=/etc/ssl/certs/ca-certificates.crt' \
    - local/bookworm-python >/dev/null
rm -rf "$WORK/rootfs"

export SWARICAL_BASE=local/bookworm-python SWARICAL_BUILD_NETWORK=host SWARICAL_PUBLISH=127.0.0.1
COMPOSE=(docker-compose -p "$PROJECT" -f "$REPO/deploy/compose.yaml")
say "docker-compose build (base $SWARICAL_BASE)"
"${COMPOSE[@]}" build >"$WORK/build.log" 2>&1 || { tail -30 "$WORK/build.log" >&2; fail "docker-compose build"; }
say "docker-compose up (the show)"
"${COMPOSE[@]}" up --no-build --detach >"$WORK/up.log" 2>&1 || { cat "$WORK/up.log" >&2; fail "docker-compose up"; }
port=$("$DOCKER" port "$("${COMPOSE[@]}" ps -q router)" 7447/tcp)
case "$port" in 127.0.0.1:*) ;; *) fail "the router's port is published on $port, not on 127.0.0.1 only";; esac
deadline=$(( $(date +%s) + TIMEOUT_S ))
while :; do
    running=$("$DOCKER" ps -q --filter "label=com.docker.compose.project=$PROJECT" \
        --filter "label=com.docker.compose.service=hub")
    [ -z "$running" ] && break
    [ "$(date +%s)" -lt "$deadline" ] || fail "the hub still runs after $TIMEOUT_S s"
    sleep 2
done
"${COMPOSE[@]}" logs --no-color >"$WORK/show.log" 2>&1 || true
for service in hub recorder agents-a agents-b; do
    cid=$("${COMPOSE[@]}" ps -q "$service")
    for _ in $(seq 1 30); do [ "$("$DOCKER" inspect -f '{{.State.Running}}' "$cid")" = false ] && break; sleep 1; done
    code=$("$DOCKER" inspect -f '{{.State.ExitCode}}' "$cid")
    [ "$code" = 0 ] || { grep -E "^$service" "$WORK/show.log" | tail -20 >&2; fail "$service exited $code"; }
done
# the hub's progress every 10 s, then its and the recorder's summaries
grep -E '^hub[_ -]' "$WORK/show.log" | grep -F ' s] joined' | awk 'NR % 10 == 1' | sed 's/^/  /' >&2 || true
grep -E '^(hub|recorder)[_ -]' "$WORK/show.log" | grep -E 'FLS\(s\) joined|recorded' | sed 's/^/  /' >&2 || true
say "hub metrics on the recording"
"${COMPOSE[@]}" run --rm --no-deps -T recorder hub metrics /runs/demo.mcap --json >"$WORK/metrics.json" \
    2>"$WORK/metrics.err" || { cat "$WORK/metrics.err" >&2; fail "hub metrics"; }
python3 - "$WORK/metrics.json" <<'EOF' || fail "the recorded show did not converge"
import json, sys
m = json.load(open(sys.argv[1]))
hd = [v for v in m["series"]["hd_mm"] if v is not None]
print(f"test-compose: HD {hd[0]:.1f} -> {hd[-1]:.2f} mm, convergence {m['convergence_s']} s, "
      f"{sum(m['messages'].values())} messages recorded, {m['malformed']} malformed", file=sys.stderr)
# converged: the HD settled (within 5 % of its final value) and came down by an order of magnitude at least (a
# real-time show on shared cores is not repeatable to the millimetre; tests/common/test_demo_show.py asks the same)
sys.exit(0 if m["convergence_s"] is not None and hd[-1] < hd[0] / 10 and m["malformed"] == 0 else 1)
EOF
say "passed"
