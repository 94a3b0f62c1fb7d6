# shellcheck shell=bash disable=SC2034,SC2153
# (Globals set here are the launchers'; WORK is theirs.)
# Shared by sitl/launch_ardupilot.sh and sitl/launch_px4.sh (sourced, not run):
# the fleet's layout from the mission, the fleet key, the swarm hub, one
# companion per drone, the monitor, and stopping exactly the processes the
# launcher started (by PID).

FLEET_SH_DIR="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
REPO_DIR="$(cd "$FLEET_SH_DIR/.." && pwd)"
PIDS=()
INT_PIDS=()

die() {
  echo "error: $*" >&2
  exit 1
}

# bad: a wrong argument (exit 2, as every firewatch command on bad input).
bad() {
  echo "error: $*" >&2
  exit 2
}

need() {
  command -v "$1" >/dev/null 2>&1 || die "$1 is not on PATH${2:+: $2}"
}

# The tools every launcher needs: firewatch (FIREWATCH, else the release
# build of this checkout), Python with pymavlink (PYTHON), ss.
fleet_tools() {
  FIREWATCH="${FIREWATCH:-$REPO_DIR/target/release/firewatch}"
  [ -x "$FIREWATCH" ] || die "no firewatch binary at $FIREWATCH (cargo build --release, or set FIREWATCH)"
  PYTHON="${PYTHON:-python3}"
  "$PYTHON" -c 'import pymavlink' 2>/dev/null ||
    die "$PYTHON has no pymavlink (pip install pymavlink, or set PYTHON, e.g. to target/test-venv/bin/python)"
  need ss "iproute2, to see when a vehicle listens"
}

# fleet_layout MISSION WORK: plan the mission and write WORK/layout.tsv
# (instance, system id, role, index, lat, lon, alt, east, north per line);
# sets LEADERS, FOLLOWERS, DRONES and ORIGIN_LAT, ORIGIN_LON, ORIGIN_ALT.
# The preflight too: before anything starts, a bad mission stops the
# launcher with plan's exit 2, an infeasible one with its exit 4 and its
# reason. WORK/plan is this launcher's own, replaced on every launch.
fleet_layout() {
  local mission=$1 work=$2
  local rc=0
  "$FIREWATCH" plan "$mission" --method centralized --out "$work/plan" --force >"$work/logs/plan.log" 2>&1 || rc=$?
  if [ "$rc" != 0 ]; then
    # Its error names the file, line and field of a bad mission (exit 2),
    # or the places even the optimum leaves empty and why (exit 4).
    cat "$work/logs/plan.log" >&2
    echo "error: firewatch plan $mission failed (exit $rc): nothing started" >&2
    exit "$rc"
  fi
  "$PYTHON" "$FLEET_SH_DIR/fleet_layout.py" "$mission" "$work/plan/plan.json" >"$work/layout.tsv" ||
    die "cannot lay out the fleet of $mission"
  LEADERS=$(awk -F'\t' '$3 == "leader"' "$work/layout.tsv" | wc -l)
  FOLLOWERS=$(awk -F'\t' '$3 == "follower"' "$work/layout.tsv" | wc -l)
  DRONES=$((LEADERS + FOLLOWERS))
  read -r ORIGIN_LAT ORIGIN_LON ORIGIN_ALT < <(awk -F'\t' 'NR == 1 { print $5, $6, $7 }' "$work/layout.tsv")
  echo "fleet: $LEADERS leaders, $FOLLOWERS followers (layout in $work/layout.tsv)"
}

# fleet_key KEY WORK: the fleet key file (made in WORK when KEY is empty);
# sets KEY_FILE.
fleet_key() {
  KEY_FILE=$1
  if [ -z "$KEY_FILE" ]; then
    KEY_FILE="$2/fleet.key"
    # A secret: mode 0600.
    [ -f "$KEY_FILE" ] || (umask 077 && "$PYTHON" -c 'import secrets; print(secrets.token_hex(32))' >"$KEY_FILE")
  fi
  [ -f "$KEY_FILE" ] || die "no key file $KEY_FILE"
}

# start NAME COMMAND...: run COMMAND in the background, output to
# WORK/logs/NAME.log; its PID is stopped (SIGTERM) at exit.
start() {
  local name=$1
  shift
  "$@" >"$WORK/logs/$name.log" 2>&1 </dev/null &
  PIDS+=($!)
}

# start_int: the same, stopped with SIGINT, on which sim_vehicle.py stops
# its SITL binaries. (A script's background jobs start with SIGINT ignored;
# env --default-signal gives it back.)
start_int() {
  local name=$1
  shift
  env --default-signal=INT "$@" >"$WORK/logs/$name.log" 2>&1 </dev/null &
  INT_PIDS+=($!)
}

# stop_all: SIGTERM (SIGINT) to every process started, SIGKILL to those
# still there 10 s later. Only these PIDs, never by name.
stop_all() {
  trap - EXIT INT TERM
  local pid t
  for pid in "${PIDS[@]}"; do kill "$pid" 2>/dev/null || true; done
  for pid in "${INT_PIDS[@]}"; do kill -INT "$pid" 2>/dev/null || true; done
  for ((t = 0; t < 20; t++)); do
    alive=0
    for pid in "${PIDS[@]}" "${INT_PIDS[@]}"; do kill -0 "$pid" 2>/dev/null && alive=1; done
    [ "$alive" = 1 ] || break
    sleep 0.5
  done
  for pid in "${PIDS[@]}" "${INT_PIDS[@]}"; do kill -KILL "$pid" 2>/dev/null || true; done
  wait 2>/dev/null || true
}

# alive NAME PID...: die (showing NAME's log) if a PID has already exited.
alive() {
  local name=$1 pid
  shift
  for pid in "$@"; do
    kill -0 "$pid" 2>/dev/null || {
      tail -n 5 "$WORK/logs/$name"*.log >&2
      die "$name exited (logs in $WORK/logs)"
    }
  done
}

# wait_listen PROTO PORT SECONDS: until something listens on loopback PORT
# (tcp) or has it bound (udp), without connecting to it.
wait_listen() {
  local proto=$1 port=$2 limit=$3 t=0 flag=-Hltn
  [ "$proto" = udp ] && flag=-Hlun
  until ss "$flag" "( sport = :$port )" | grep -q .; do
    t=$((t + 1))
    [ "$t" -le "$limit" ] || die "nothing listens on $proto port $port after $limit s (see $WORK/logs)"
    sleep 1
  done
}

# swarm_hub PORT GCS_PORT: the swarm link, sitl/swarm_hub.py: every
# companion sends to UDP PORT, the hub passes each frame on to every other
# companion and to the monitor's GCS_PORT.
swarm_hub() {
  local port=$1 gcs=$2
  start swarm-hub "$PYTHON" "$FLEET_SH_DIR/swarm_hub.py" --listen "127.0.0.1:$port" --out "127.0.0.1:$gcs"
  wait_listen udp "$port" 10
  echo "swarm: sitl/swarm_hub.py on UDP $port, a copy of every frame to $gcs"
}

# companions MISSION SPEEDUP SWARM_PORT ENDPOINT_FN: one `firewatch
# companion` per drone, --instance as the layout numbers it (the companion
# checks the role against the mission); ENDPOINT_FN INSTANCE prints its
# autopilot endpoint.
companions() {
  local mission=$1 speedup=$2 swarm=$3 endpoint_fn=$4 i sysid role rest first=${#PIDS[@]}
  while IFS=$'\t' read -r i sysid role rest; do
    start "companion-$sysid" "$FIREWATCH" companion \
      --autopilot "$("$endpoint_fn" "$i")" \
      --swarm "udpout:127.0.0.1:$swarm" \
      --instance "$i" --role "$role" \
      --mission "$mission" --key "$KEY_FILE" --speedup "$speedup"
  done <"$WORK/layout.tsv"
  sleep 2
  alive companion "${PIDS[@]:first}"
  echo "companions: $DRONES (logs in $WORK/logs/companion-*.log)"
}

# monitor DEVICE...: the live table (or, with NO_MONITOR, the command to
# run it) until Ctrl-C or SIGTERM; everything started stops then. With
# CHECK set, `monitor.py --check` instead: its verdict on the mission
# (MISSION, WORK/plan/plan.json) within CHECK_TIMEOUT seconds of wall time,
# and its exit status is the function's.
monitor() {
  local cmd=("$PYTHON" "$FLEET_SH_DIR/monitor.py" "$@" --key "$KEY_FILE")
  if [ -n "${CHECK:-}" ]; then
    echo "check: full coverage and a loiter lap per leader, within $CHECK_TIMEOUT s of wall time"
    "${cmd[@]}" --check "$WORK/plan/plan.json" --mission "$MISSION" --timeout "$CHECK_TIMEOUT" \
      --json "$WORK/check.json" 2>"$WORK/logs/monitor.log" &
    PIDS+=($!)
    local rc=0
    wait "$!" || rc=$?
    # A failed check said why on stdout; anything else went to the log.
    [ "$rc" = 0 ] || tail -n 5 "$WORK/logs/monitor.log" >&2
    return "$rc"
  elif [ -n "${NO_MONITOR:-}" ]; then
    printf 'monitor:'
    printf ' %q' "${cmd[@]}"
    printf '\nCtrl-C stops the fleet.\n'
    while :; do sleep 1; done
  else
    # In the background, so that the launcher's traps run while it draws.
    "${cmd[@]}" &
    PIDS+=($!)
    wait "$!" || true
  fi
}
