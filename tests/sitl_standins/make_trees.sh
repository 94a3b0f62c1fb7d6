#!/usr/bin/env bash
# Make a fake ArduPilot checkout and a fake PX4 checkout with its SITL build
# in DIR, for the launchers to run without a simulator installed
# (tests/sitl_launchers.rs):
#
#   tests/sitl_standins/make_trees.sh DIR
#
# It creates DIR/ardupilot/... and DIR/px4/... with exactly the paths that
# tests/sitl_standins/layout.txt lists, the real trees' layout: the binaries
# and scripts linked to their stand-ins, the rest placeholder files (not
# read). The stand-ins run `firewatch emulate` ($FIREWATCH) with python3 from
# PATH, which needs pymavlink for sim_vehicle.py's --swarm offsets.
set -euo pipefail
[ $# -eq 1 ] || { sed -n '2,12p' "$0" | sed 's/^# \{0,1\}//'; exit 2; }
here="$(cd "$(dirname "$0")" && pwd)"
dir=$1
while read -r tree path standin; do
  case $tree in '' | '#'*) continue ;; esac
  target="$dir/$tree/$path"
  mkdir -p "$(dirname "$target")"
  if [ "$standin" = file ]; then
    echo "# stand-in for $path (not read)" >"$target"
  else
    ln -sf "$here/$standin" "$target"
  fi
done <"$here/layout.txt"
echo "$dir: ardupilot/ and px4/ stand-ins"
