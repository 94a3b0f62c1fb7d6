#!/usr/bin/env bash
# Fly a Firewatch mission against ArduPilot SITL: one SITL binary per drone
# (ArduPlane leaders, ArduCopter followers) on the mission's pads, one
# `firewatch companion` per drone, sitl/swarm_hub.py as the swarm link, and
# sitl/monitor.py in the foreground. Ctrl-C stops everything it started.
#
#   sitl/launch_ardupilot.sh ARDUPILOT_DIR MISSION.toml [--speedup K] [--key FILE]
#       [--gcs-port P] [--swarm-port P] [--work DIR] [--leaders ArduPlane|ArduCopter]
#       [--sim-vehicle] [--check] [--timeout SECONDS] [--no-monitor]
#
# ARDUPILOT_DIR is an ArduPilot checkout with the SITL binaries built
# (./waf configure --board sitl && ./waf copter plane). Instance i (system id
# i + 1, leaders first) serves SERIAL0 on TCP 5760 + 10 i (the companion's)
# and SERIAL1 on 5762 + 10 i (the monitor's). By default each instance is
# build/sitl/bin/arducopter or arduplane started by this script in a
# directory of its own (WORK/ardupilot/instance_i), with -I, --sysid, --home,
# --model, --speedup and sim_vehicle.py's defaults files; SITL exits when the
# process that started it does, so the binaries end with this script.
#   --sim-vehicle  start them with Tools/autotest/sim_vehicle.py instead (two
#                  groups, --count, --auto-sysid, --swarm). Mind its clean-up:
#                  started with -I 0, and again when it exits, it kills SITL
#                  binaries (arducopter, arduplane, ardurover, ...) by process
#                  name, every one on the machine where psutil is missing.
#   --check        no live table: exit 0 once every place of the plan is held
#                  by an orbiting follower and every leader has loitered a full
#                  lap over its coalition centre, 1 when --timeout SECONDS of
#                  wall time (default 1200) pass first.
# See sitl/README.md.
set -euo pipefail
# shellcheck source=sitl/fleet.sh source-path=SCRIPTDIR/..
. "$(dirname "$0")/fleet.sh"

usage() { sed -n '2,28p' "$0" | sed 's/^# \{0,1\}//'; exit 2; }
[ $# -ge 2 ] || usage
ARDUPILOT=$(cd "$1" && pwd) || bad "no directory $1"
MISSION=$(cd "$(dirname "$2")" && pwd)/$(basename "$2")
shift 2
SPEEDUP=1
KEY=""
GCS_PORT=14550
SWARM_PORT=14600
WORK="$REPO_DIR/out/sitl-ardupilot"
LEADER_VEHICLE=ArduPlane
SIM_VEHICLE_MODE=""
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
    --leaders) LEADER_VEHICLE=$2; shift 2 ;;
    --sim-vehicle) SIM_VEHICLE_MODE=1; shift ;;
    --check) CHECK=1; shift ;;
    --timeout) CHECK_TIMEOUT=$2; shift 2 ;;
    --no-monitor) NO_MONITOR=1; shift ;;
    *) usage ;;
  esac
done
# The paths of the ArduPilot tree this launcher uses, all of them (relative
# to ARDUPILOT; tests/sitl_standins/layout.txt lists the real tree's).
# sim_vehicle.py's defaults for the default frames come from Tools/autotest/
# pysim/vehicleinfo.py: ArduCopter "+" and "quad" take default_params/
# copter.parm, ArduPlane "plane" models/plane.parm (there is no
# default_params/plane.parm, and SITL given a missing defaults file exits
# "Failed to load defaults").
COPTER_BIN=build/sitl/bin/arducopter
PLANE_BIN=build/sitl/bin/arduplane
SIM_VEHICLE_PY=Tools/autotest/sim_vehicle.py
COPTER_DEFAULTS=Tools/autotest/default_params/copter.parm
PLANE_DEFAULTS=Tools/autotest/models/plane.parm
[ -f "$MISSION" ] || bad "no mission file $MISSION"
case $LEADER_VEHICLE in ArduPlane | ArduCopter) ;; *) bad "--leaders ArduPlane or ArduCopter, got $LEADER_VEHICLE" ;; esac
case $CHECK_TIMEOUT in '' | *[!0-9]*) bad "--timeout takes whole seconds, got $CHECK_TIMEOUT" ;; esac
if [ -n "$SIM_VEHICLE_MODE" ]; then
  case $SPEEDUP in '' | *[!0-9]* | 0) bad "--speedup must be a whole number >= 1 for sim_vehicle.py, got $SPEEDUP" ;; esac
  SIM_VEHICLE="$ARDUPILOT/$SIM_VEHICLE_PY"
  [ -x "$SIM_VEHICLE" ] || die "no $SIM_VEHICLE: is $ARDUPILOT an ArduPilot checkout?"
else
  [[ $SPEEDUP =~ ^[0-9]+([.][0-9]+)?$ ]] && [[ ! $SPEEDUP =~ ^0+([.]0+)?$ ]] ||
    bad "--speedup must be a number > 0, got $SPEEDUP"
fi
for bin in "$COPTER_BIN" "$PLANE_BIN"; do
  [ -x "$ARDUPILOT/$bin" ] ||
    die "no $ARDUPILOT/$bin: build it first (cd $ARDUPILOT && ./waf configure --board sitl && ./waf copter plane)"
done
fleet_tools
mkdir -p "$WORK/logs"
WORK=$(cd "$WORK" && pwd)
fleet_layout "$MISSION" "$WORK"
fleet_key "$KEY" "$WORK"
trap stop_all EXIT
trap 'exit 130' INT TERM

# What sim_vehicle.py passes for the default frames (vehicleinfo.py:
# ArduCopter "quad" is model "+", ArduPlane "plane" model "plane", with the
# defaults files above).
vehicle_of() { if [ "$1" = leader ]; then echo "$LEADER_VEHICLE"; else echo ArduCopter; fi; }
binary_of() { case $1 in ArduPlane) echo "$PLANE_BIN" ;; *) echo "$COPTER_BIN" ;; esac; }
model_of() { case $1 in ArduPlane) echo plane ;; *) echo + ;; esac; }
defaults_of() { case $1 in ArduPlane) echo "$PLANE_DEFAULTS" ;; *) echo "$COPTER_DEFAULTS" ;; esac; }

# sitl_direct: one SITL binary per drone, in WORK/ardupilot/instance_I, its
# parent this script (the subshell execs it): it exits when this script
# does (libraries/AP_HAL_SITL/SITL_State.cpp checks its parent's PID).
# -w wipes the instance's stored parameters, so that every run starts from
# the defaults files as the first one did.
sitl_direct() {
  local i sysid role _index lat lon alt _rest vehicle defaults dir
  while IFS=$'\t' read -r i sysid role _index lat lon alt _rest; do
    vehicle=$(vehicle_of "$role")
    defaults="$ARDUPILOT/$(defaults_of "$vehicle")"
    [ -f "$defaults" ] || die "no $defaults: is $ARDUPILOT an ArduPilot checkout?"
    dir="$WORK/ardupilot/instance_$i"
    mkdir -p "$dir"
    start "sitl-$sysid" bash -c 'cd "$1" && shift && exec "$@"' sitl "$dir" \
      "$ARDUPILOT/$(binary_of "$vehicle")" -w \
      --model "$(model_of "$vehicle")" --speedup "$SPEEDUP" --defaults "$defaults" \
      -I "$i" --sysid "$sysid" --home "$lat,$lon,$alt,0"
  done <"$WORK/layout.tsv"
}

# sitl_sim_vehicle: the two sim_vehicle.py groups of sitl/README.md, leaders
# first (started with instance 0, sim_vehicle.py first kills the SITL
# binaries already running, by name).
sitl_sim_vehicle() {
  # sim_vehicle.py --swarm takes offsets in metres from --custom-location.
  "$PYTHON" "$FLEET_SH_DIR/fleet_layout.py" "$MISSION" "$WORK/plan/plan.json" --role leader --format swarm >"$WORK/leaders.swarm"
  "$PYTHON" "$FLEET_SH_DIR/fleet_layout.py" "$MISSION" "$WORK/plan/plan.json" --role follower --format swarm >"$WORK/followers.swarm"
  local home="--custom-location=$ORIGIN_LAT,$ORIGIN_LON,$ORIGIN_ALT,0" i
  start_int sitl-leaders "$SIM_VEHICLE" -v "$LEADER_VEHICLE" -N --no-mavproxy \
    -I 0 --count "$LEADERS" --auto-sysid --speedup "$SPEEDUP" \
    "$home" --swarm "$WORK/leaders.swarm" --use-dir "$WORK/ardupilot/leaders"
  for ((i = 0; i < LEADERS; i++)); do wait_listen tcp $((5760 + 10 * i)) 120; done
  start_int sitl-followers "$SIM_VEHICLE" -v ArduCopter -N --no-mavproxy \
    -I "$LEADERS" --count "$FOLLOWERS" --auto-sysid --speedup "$SPEEDUP" \
    "$home" --swarm "$WORK/followers.swarm" --use-dir "$WORK/ardupilot/followers"
}

if [ -n "$SIM_VEHICLE_MODE" ]; then sitl_sim_vehicle; else sitl_direct; fi
for ((i = 0; i < DRONES; i++)); do wait_listen tcp $((5760 + 10 * i)) 120; done
how=$([ -n "$SIM_VEHICLE_MODE" ] && echo "sim_vehicle.py" || echo "one SITL binary each")
echo "SITL ($how): $LEADERS x $LEADER_VEHICLE (instances 0..$((LEADERS - 1))), $FOLLOWERS x ArduCopter (instances $LEADERS..$((DRONES - 1))), ${SPEEDUP}x"

swarm_hub "$SWARM_PORT" "$GCS_PORT"
serial0() { echo "tcpout:127.0.0.1:$((5760 + 10 * $1))"; }
companions "$MISSION" "$SPEEDUP" "$SWARM_PORT" serial0

# The monitor hears the swarm through the hub and each vehicle on its
# SERIAL1 (open once the vehicle boots, after its companion connected),
# asking for its streams as a ground station does.
devices=("udpin:127.0.0.1:$GCS_PORT")
for ((i = 0; i < DRONES; i++)); do
  wait_listen tcp $((5762 + 10 * i)) 60
  devices+=("tcp:127.0.0.1:$((5762 + 10 * i))")
done
monitor "${devices[@]}" --request-streams 4
