#!/usr/bin/env bash
# Fly a Firewatch mission against PX4 multi-vehicle SITL (SIH, no external
# simulator): one px4 instance per drone on its mission pad, as PX4's
# Tools/simulation/sitl_multiple_run.sh starts them, one `firewatch
# companion` per drone, sitl/swarm_hub.py as the swarm link, and
# sitl/monitor.py in the foreground. Ctrl-C stops everything it started.
#
#   sitl/launch_px4.sh PX4_DIR MISSION.toml [--speedup K] [--key FILE]
#       [--gcs-port P] [--swarm-port P] [--work DIR] [--build-target px4_sitl_default]
#       [--model sihsim_quadx] [--leader-model sihsim_quadx] [--check]
#       [--timeout SECONDS] [--no-monitor]
#
# PX4_DIR is a PX4-Autopilot checkout with the SITL target built (make
# px4_sitl_default, or make px4_sitl_sih for --build-target px4_sitl_sih).
# Instance i has system id i + 1 (leaders first); its API link sends to UDP
# 14540 + i (the companion's), its GCS link to 14550 (the monitor's, fixed by
# PX4's startup script); --gcs-port sends the swarm hub's copy elsewhere
# (default 14550 too). PX4's startup script points instances 10 and up at
# 14549 together, so this launcher takes at most 10 drones.
#   --check  no live table: exit 0 once every place of the plan is held by an
#            orbiting follower and every leader has loitered a full lap over
#            its coalition centre, 1 when --timeout SECONDS of wall time
#            (default 1200) pass first.
# See sitl/README.md.
set -euo pipefail
# shellcheck source=sitl/fleet.sh source-path=SCRIPTDIR/..
. "$(dirname "$0")/fleet.sh"

usage() { sed -n '2,24p' "$0" | sed 's/^# \{0,1\}//'; exit 2; }
[ $# -ge 2 ] || usage
PX4=$(cd "$1" && pwd) || bad "no directory $1"
MISSION=$(cd "$(dirname "$2")" && pwd)/$(basename "$2")
shift 2
SPEEDUP=1
KEY=""
GCS_PORT=14550
SWARM_PORT=14600
WORK="$REPO_DIR/out/sitl-px4"
TARGET=px4_sitl_default
MODEL=sihsim_quadx
LEADER_MODEL=""
CHECK=""
CHECK_TIMEOUT=1200
NO_MONITOR=""
while [ $# -gt 0 ]; do
  case $1 in
    --speedup) SPEEDUP=$2; shift 2 ;;
    --key) KEY=$2; shift 2 ;;
    --gcs-port) GCS_PORT=$2; shift 2 ;;
    --swarm-port) SWARM_PORT=$2; shift 2 ;;
    --work) WORK=$2; shift 2 ;;
    --build-target) TARGET=$2; shift 2 ;;
    --model) MODEL=$2; shift 2 ;;
    --leader-model) LEADER_MODEL=$2; shift 2 ;;
    --check) CHECK=1; shift ;;
    --timeout) CHECK_TIMEOUT=$2; shift 2 ;;
    --no-monitor) NO_MONITOR=1; shift ;;
    *) usage ;;
  esac
done
LEADER_MODEL=${LEADER_MODEL:-$MODEL}
[ -f "$MISSION" ] || bad "no mission file $MISSION"
case $CHECK_TIMEOUT in '' | *[!0-9]*) bad "--timeout takes whole seconds, got $CHECK_TIMEOUT" ;; esac
[[ $SPEEDUP =~ ^[0-9]+([.][0-9]+)?$ ]] && [[ ! $SPEEDUP =~ ^0+([.]0+)?$ ]] ||
  bad "--speedup must be a number > 0, got $SPEEDUP"
# The paths of the PX4 tree this launcher uses, all of them (relative to
# PX4; tests/sitl_standins/layout.txt lists the real build's): the build
# directory of TARGET, its px4 binary and the ROMFS it copies to etc/, where
# px4 runs etc/init.d-posix/rcS (platforms/posix/src/px4/common/main.cpp).
PX4_BUILD=build/$TARGET
PX4_BIN=bin/px4
PX4_ROOTFS=etc
BUILD="$PX4/$PX4_BUILD"
[ -x "$BUILD/$PX4_BIN" ] || die "no $BUILD/$PX4_BIN: build it first (cd $PX4 && make $TARGET)"
fleet_tools
mkdir -p "$WORK/logs"
WORK=$(cd "$WORK" && pwd)
fleet_layout "$MISSION" "$WORK"
[ "$DRONES" -le 10 ] ||
  die "$DRONES drones: PX4's px4-rc.mavlink sends the API link of instances 10 and up to UDP 14549 together; fly at most 10 here"
fleet_key "$KEY" "$WORK"
trap stop_all EXIT
trap 'exit 130' INT TERM

# The hub first; the GCS links of every instance send to 14550, where the
# monitor listens (PX4's rcS: udp_gcs_port_remote=14550).
PX4_GCS_PORT=14550
swarm_hub "$SWARM_PORT" "$GCS_PORT"

# As sitl_multiple_run.sh does, without its `pkill -x px4`: each instance
# in its own working directory, home on its pad (SIH reads PX4_HOME_*).
while IFS=$'\t' read -r i sysid role _index lat lon alt _rest; do
  dir="$WORK/px4/instance_$i"
  mkdir -p "$dir"
  model=$MODEL
  [ "$role" = leader ] && model=$LEADER_MODEL
  (
    cd "$dir"
    export PX4_SIM_MODEL=$model PX4_HOME_LAT=$lat PX4_HOME_LON=$lon PX4_HOME_ALT=$alt
    export PX4_SIM_SPEED_FACTOR=$SPEEDUP
    exec "$BUILD/$PX4_BIN" -i "$i" -d "$BUILD/$PX4_ROOTFS"
  ) >"$WORK/logs/px4-$sysid.log" 2>&1 </dev/null &
  PIDS+=($!)
done <"$WORK/layout.tsv"
for ((i = 0; i < DRONES; i++)); do wait_listen udp $((14580 + i)) 60; done
echo "SITL: $DRONES PX4 instances ($LEADER_MODEL leaders, $MODEL followers), ${SPEEDUP}x"

api_link() { echo "udpin:127.0.0.1:$((14540 + $1))"; }
companions "$MISSION" "$SPEEDUP" "$SWARM_PORT" api_link

# PX4's GCS links stream to the monitor's port already; the hub sends it
# the swarm (on the same port unless --gcs-port says otherwise).
devices=("udpin:127.0.0.1:$PX4_GCS_PORT")
[ "$GCS_PORT" = "$PX4_GCS_PORT" ] || devices+=("udpin:127.0.0.1:$GCS_PORT")
monitor "${devices[@]}"
